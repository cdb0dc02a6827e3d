"""The suite config (its own small YAML schema) and the per-group sweep configs it implies.

::

    experiment: hrc_suite
    seeds: 5                       # learners per (regime, DOF); keys PRNGKey(seed)
    dofs: [2, 3, 4, 5, 6]          # for none/one/good/all/bad; robot_robot, more_info: 5
    regimes: [none, one, good, all, bad, robot_robot, more_info]
    ppo: {static: {...}, hparams: {...}}     # jaxrl_hrc.algos.ppo STATIC_SCHEMA / HPARAM_SCHEMA
    env: {robot: fetch}            # BallTable(robot=...): "fetch" (Fetch arms) or "mocap"
    eval: {n_p: 10, n_d: 10, trials: 10, v: 1.0, seed: 0,    # §5.1 grid
           v_extra: [-1.5, 1.5], curve_starts: 10}           # §4.3.1 speeds, Fig. 5.4 curves
    run: {chunks: 10, max_batch_per_group: 0, plots: true, precompile: auto}

Every error is a one-line ``ConfigError`` naming the dotted key.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import yaml

from envs_mjx.ball_table.env import ROBOTS
from jaxrl_hrc.algos import ppo
from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.engine.config import parse_config
from jaxrl_hrc.studies.hrc.regimes import DOFS, REGIMES, Regime

TOP_SCHEMA = {
    "kind": Field(str, "hrc_suite", choices=("hrc_suite",), doc="config kind (jaxrl_hrc.engine.runner)"),
    "experiment": Field(str, "hrc_suite"),
    "description": Field(str, ""),
    "seeds": Field(int, 5, min=1, max=100_000),
    "seed_offset": Field(int, 0, min=0, max=2**31 - 1),
    "dofs": Field(list, list(DOFS), item_type=int, min=2, max=6),
    "regimes": Field(list, list(REGIMES), item_type=str),
    "ppo": Field(dict, {}),
    "env": Field(dict, {}),
    "eval": Field(dict, {}),
    "run": Field(dict, {}),
}
PPO_SCHEMA = {"static": Field(dict, {}), "hparams": Field(dict, {})}
ENV_SCHEMA = {"robot": Field(str, "fetch", choices=ROBOTS, doc="BallTable(robot=...) of every stage")}
EVAL_SCHEMA = {
    "n_p": Field(int, 10, min=1, doc="P values, linspace(0.1, 1.25) (§5.1)"),
    "n_d": Field(int, 10, min=1, doc="D values, linspace(0.1, 1.1)"),
    "trials": Field(int, 10, min=1, doc="episodes per cell, same starts in every cell"),
    "v": Field(float, 1.0, doc="goal angular speed during evaluation, rad/s"),
    "seed": Field(int, 0, min=0, doc="PRNGKey of the start positions"),
    "deterministic": Field(bool, True, doc="policies act with their mean action; false: sampled actions"),
    "v_extra": Field(
        list, [-1.5, 1.5], item_type=float, doc="more grid speeds (rad/s) for regimes trained over a v range"
    ),
    "v_extra_trials": Field(int, 0, min=0, doc="trials per cell at v_extra; 0: the same as trials"),
    "curve_starts": Field(int, 10, min=1, doc="standard starts per point of the evaluation curves"),
    "curve_seed": Field(int, 0, min=0, doc="PRNGKey of the curves' standard starts"),
}
RUN_SCHEMA = {
    "chunks": Field(int, 10, min=1, doc="checkpointed chunks per training run"),
    "max_batch_per_group": Field(int, 0, min=0, doc="sweep memory groups; 0: automatic"),
    "plots": Field(bool, True),
    "final_window": Field(int, 10, min=1),
    "precompile": Field(
        str,
        "auto",
        choices=("auto", "on", "off"),
        doc="compile a group's evaluation programs while it trains; auto: unless the backend is the CPU",
    ),
}
PARAM_KEYS = ("P_lo", "P_hi", "D_lo", "D_hi", "v_lo", "v_hi")


@dataclass(frozen=True)
class SuiteConfig:
    experiment: str
    description: str
    seeds: int
    seed_offset: int
    dofs: tuple
    regimes: tuple
    ppo_static: dict
    ppo_hparams: dict
    env: dict
    eval: dict
    run: dict

    def resolved(self) -> dict:
        """The config with every default filled in (written next to hrc.json)."""
        return {
            "experiment": self.experiment,
            "description": self.description,
            "seeds": self.seeds,
            "seed_offset": self.seed_offset,
            "dofs": list(self.dofs),
            "regimes": list(self.regimes),
            "ppo": {"static": self.ppo_static, "hparams": self.ppo_hparams},
            "env": self.env,
            "eval": self.eval,
            "run": self.run,
        }


def _unique(path, values, allowed=None):
    if not values:
        raise ConfigError(f"{path}: expected a non-empty list")
    for v in values:
        if allowed is not None and v not in allowed:
            raise ConfigError(f"{path}: expected items among {', '.join(map(str, allowed))}, got {v!r}")
    if len(set(values)) != len(values):
        raise ConfigError(f"{path}: duplicate entries in {values!r}")
    return tuple(values)


def parse_suite(raw) -> SuiteConfig:
    """Validate a raw mapping into a ``SuiteConfig``."""
    top = validate("", raw, TOP_SCHEMA)
    p = validate("ppo", top["ppo"], PPO_SCHEMA)
    static = validate("ppo.static", p["static"], ppo.STATIC_SCHEMA)
    hparams = validate("ppo.hparams", p["hparams"], ppo.HPARAM_SCHEMA)
    batch = static["num_envs"] * static["num_steps"]
    if batch % static["num_minibatches"]:
        raise ConfigError(f"ppo.static.num_minibatches: must divide num_envs*num_steps={batch}")
    if static["total_steps"] < batch:
        raise ConfigError(f"ppo.static.total_steps: must be >= num_envs*num_steps={batch}")
    return SuiteConfig(
        experiment=top["experiment"],
        description=top["description"],
        seeds=top["seeds"],
        seed_offset=top["seed_offset"],
        dofs=_unique("dofs", top["dofs"], DOFS),
        regimes=_unique("regimes", top["regimes"], REGIMES),
        ppo_static=static,
        ppo_hparams=hparams,
        env=validate("env", top["env"], ENV_SCHEMA),
        eval=validate("eval", top["eval"], EVAL_SCHEMA),
        run=validate("run", top["run"], RUN_SCHEMA),
    )


def load_suite(path) -> SuiteConfig:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config: no such file {str(path)!r}")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError:
        raise ConfigError(f"config: cannot parse YAML in {str(path)!r}") from None
    if not isinstance(raw, dict):
        raise ConfigError(f"config: expected a mapping at the top level in {str(path)!r}")
    return parse_suite(raw)


def group_experiment(cfg: SuiteConfig, group: str, regimes: list[Regime]):
    """The sweep ``ExperimentConfig`` training every regime of one static group in one jit.

    The regimes are the zipped grid points of traced env params (P/D/v ranges); batch
    element b is (regime b // seeds, seed b % seeds), as in ``jaxrl_hrc.engine.grid``.
    """
    static_env = regimes[0].env_static
    if any(r.env_static != static_env for r in regimes):
        raise ValueError(f"group {group}: regimes with different env static options")
    raw = {
        "experiment": f"{cfg.experiment}_{group}",
        "description": "regimes " + ", ".join(r.name for r in regimes),
        "env": {"name": "BallTable", "static": dict(static_env, robot=cfg.env["robot"]), "params": {}},
        "variants": [
            {"name": "ppo", "algo": "ppo", "static": copy.deepcopy(cfg.ppo_static), "hparams": dict(cfg.ppo_hparams)}
        ],
        "sweep": {
            "seeds": cfg.seeds,
            "seed_offset": cfg.seed_offset,
            "mode": "zip",
            "axes": {f"env.{k}": [r.env_params[k] for r in regimes] for k in PARAM_KEYS},
        },
        "run": {
            "chunks": cfg.run["chunks"],
            "checkpoint": True,
            "plots": False,
            "final_window": cfg.run["final_window"],
            "max_batch_per_group": cfg.run["max_batch_per_group"],
        },
    }
    return parse_config(raw)
