"""The SRL study's config (``kind: srl``): one table of Ren et al. 2021 per file.

::

    kind: srl
    experiment: srl_table4
    table: dimension            # network (Table 3) | dimension (Table 4) | sample_quality (Table 5)
    values: [1, 2, 3, 4, 10]    # conv configs 1-3 | embedded dims | random, ppo_1e3 ... ppo_1e6
    tasks: [MobileRobot1D, MobileRobot2D]
    image_size: 64
    srl: {...}                  # jaxrl_hrc.srl.spec (the table's axis overrides its field)
    srl_seeds: 1                # SRL models per value (the paper: one; RL seeds share them)
    dataset: {n_envs: 16, n_samples: 20000, ppo_steps: [1000, 10000, 100000, 1000000], ppo: {...}}
    rl: {algos: [ppo, dqn], inputs: [srl, ground_truth, pixels], seeds: 5, total_steps: 1000000,
         final_episodes: 100, ppo: {static: {...}, hparams: {...}}, dqn: {static: {...}, hparams: {...}}}
    metrics: {knn_k: 5, max_samples: 20000}

Every error is a one-line ``ConfigError`` naming the dotted key, raised before anything compiles.
"""

from __future__ import annotations

from dataclasses import dataclass

from jaxrl_hrc.algos import algorithm_names, get_algorithm
from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.srl.encoders import CONV_CONFIGS
from jaxrl_hrc.srl.spec import SRLSpec, parse_spec

TABLES = ("network", "dimension", "sample_quality")
TASKS = ("MobileRobot1D", "MobileRobot2D", "MobileRobot2DTwoTargets", "MobileRobot2DLine")
INPUTS = ("srl", "ground_truth", "pixels")
SAMPLINGS = ("random", "ppo_1e3", "ppo_1e4", "ppo_1e5", "ppo_1e6")
PPO_STEPS = {"ppo_1e3": 1_000, "ppo_1e4": 10_000, "ppo_1e5": 100_000, "ppo_1e6": 1_000_000}
# Ren et al. 2021 Appendix A.3 (PPO) with a 4 x 128-step rollout: minibatches of 32 x 4 = 128
PAPER_PPO = {
    "static": {"num_envs": 4, "num_steps": 128, "num_epochs": 4, "num_minibatches": 4, "hidden": [64, 64]},
    "hparams": {"lr": 2.5e-4, "gamma": 0.99, "vf_coef": 0.5, "ent_coef": 0.01, "clip_eps": 0.2},
}

TOP_SCHEMA = {
    "kind": Field(str, "srl", choices=("srl",), doc="config kind (jaxrl_hrc.engine.runner)"),
    "experiment": Field(str, "srl"),
    "description": Field(str, ""),
    "table": Field(str, choices=TABLES),
    "values": Field(list, doc="the table's axis: conv configs, embedded dims or sampling methods"),
    "tasks": Field(list, ["MobileRobot1D", "MobileRobot2D"], item_type=str),
    "image_size": Field(int, 64, min=8, max=256),
    "srl": Field(dict, {}),
    "srl_seeds": Field(int, 1, min=1, max=64),
    "dataset": Field(dict, {}),
    "rl": Field(dict, {}),
    "metrics": Field(dict, {}),
    "plots": Field(bool, True),
}
DATASET_SCHEMA = {
    "n_envs": Field(int, 16, min=1, doc="parallel collectors"),
    "n_samples": Field(int, 20_000, min=16, doc="§5: 20,000 (random), §5.4: 10,000 per dataset"),
    "seed": Field(int, 0, min=0),
    "ppo_steps": Field(dict, dict(PPO_STEPS), doc="sampling name -> PPO env steps before collecting"),
    "ppo": Field(dict, PAPER_PPO, doc="the behaviour PPO (trained on the ground-truth state)"),
}
RL_SCHEMA = {
    "algos": Field(list, ["ppo"], item_type=str),
    "inputs": Field(list, ["srl"], item_type=str),
    "seeds": Field(int, 5, min=1, max=1000, doc="§3: five trials"),
    "seed_offset": Field(int, 0, min=0),
    "total_steps": Field(int, 1_000_000, min=1, doc="env steps per learner (Tables 3-5: 1e6)"),
    "final_episodes": Field(int, 100, min=1, doc="the mean reward of the last 100 episodes"),
    "ppo": Field(dict, PAPER_PPO),
    "dqn": Field(dict, {}),
}
METRICS_SCHEMA = {
    "knn_k": Field(int, 5, min=1, doc="neighbours of KNN-MSE (eq. 13)"),
    "max_samples": Field(int, 20_000, min=2, doc="dataset images the metrics use (the first N)"),
}


@dataclass(frozen=True)
class SRLStudyConfig:
    experiment: str
    description: str
    table: str
    values: tuple
    tasks: tuple
    image_size: int
    srl: SRLSpec
    srl_seeds: int
    dataset: dict
    rl: dict
    metrics: dict
    plots: bool

    def spec_for(self, value) -> SRLSpec:
        """The SRL spec of one value of the table's axis."""
        from dataclasses import replace

        if self.table == "network":
            return replace(self.srl, conv_config=int(value))
        if self.table == "dimension":
            return replace(self.srl, state_dim=int(value), split=())
        return self.srl

    def sampling_for(self, value) -> str:
        return str(value) if self.table == "sample_quality" else "random"

    def resolved(self) -> dict:
        return {
            "kind": "srl",
            "experiment": self.experiment,
            "description": self.description,
            "table": self.table,
            "values": list(self.values),
            "tasks": list(self.tasks),
            "image_size": self.image_size,
            "srl": self.srl.resolved(),
            "srl_seeds": self.srl_seeds,
            "dataset": self.dataset,
            "rl": self.rl,
            "metrics": self.metrics,
            "plots": self.plots,
        }


def _values(table: str, values: list) -> tuple:
    allowed = {"network": tuple(CONV_CONFIGS), "sample_quality": SAMPLINGS}.get(table)
    if not values or len(set(map(str, values))) != len(values):
        raise ConfigError("values: expected a non-empty list without duplicates")
    for v in values:
        if table == "dimension":
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4096:
                raise ConfigError(f"values: {v!r} is not an embedded dimension; allowed: int in [1, 4096]")
        elif v not in allowed:
            raise ConfigError(
                f"values: {v!r} is not allowed for table {table!r}; allowed: {', '.join(map(str, allowed))}"
            )
    return tuple(values)


def _algo_section(path: str, raw, algo: str) -> dict:
    module = get_algorithm(algo)
    sec = validate(path, raw, {"static": Field(dict, {}), "hparams": Field(dict, {})})
    static = {k: v for k, v in sec["static"].items() if k != "total_steps"}
    validate(f"{path}.static", static, module.STATIC_SCHEMA, owner=f"algorithm {algo!r}")
    validate(f"{path}.hparams", sec["hparams"], module.HPARAM_SCHEMA, owner=f"algorithm {algo!r}")
    return {"static": static, "hparams": dict(sec["hparams"])}


def _rl(raw) -> dict:
    rl = validate("rl", raw, RL_SCHEMA)
    for a in rl["algos"]:
        if a not in ("ppo", "dqn") or a not in algorithm_names():
            allowed = [x for x in ("ppo", "dqn") if x in algorithm_names()]
            raise ConfigError(f"rl.algos: {a!r} is not allowed; allowed: {', '.join(allowed)}")
    for i in rl["inputs"]:
        if i not in INPUTS:
            raise ConfigError(f"rl.inputs: {i!r} is not allowed; allowed: {', '.join(INPUTS)}")
    if not rl["algos"] or not rl["inputs"]:
        raise ConfigError("rl: algos and inputs must be non-empty lists")
    for a in ("ppo", "dqn"):
        rl[a] = _algo_section(f"rl.{a}", rl[a], a) if a in rl["algos"] else rl[a]
    return rl


def parse_srl_study(raw) -> SRLStudyConfig:
    """Validate a raw mapping into an ``SRLStudyConfig``."""
    top = validate("", raw, TOP_SCHEMA)
    for t in top["tasks"]:
        if t not in TASKS:
            raise ConfigError(f"tasks: {t!r} is not allowed; allowed: {', '.join(TASKS)}")
    if not top["tasks"] or len(set(top["tasks"])) != len(top["tasks"]):
        raise ConfigError("tasks: expected a non-empty list without duplicates")
    values = _values(top["table"], top["values"])
    spec = parse_spec(top["srl"])
    ds = validate("dataset", top["dataset"], DATASET_SCHEMA)
    for name, steps in ds["ppo_steps"].items():
        if name not in PPO_STEPS or isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise ConfigError(
                f"dataset.ppo_steps.{name}: expected a positive step count of one of {', '.join(PPO_STEPS)}"
            )
    ds["ppo"] = _algo_section("dataset.ppo", ds["ppo"], "ppo")
    return SRLStudyConfig(
        experiment=top["experiment"],
        description=top["description"],
        table=top["table"],
        values=values,
        tasks=tuple(top["tasks"]),
        image_size=top["image_size"],
        srl=spec,
        srl_seeds=top["srl_seeds"],
        dataset=ds,
        rl=_rl(top["rl"]),
        metrics=validate("metrics", top["metrics"], METRICS_SCHEMA),
        plots=top["plots"],
    )
