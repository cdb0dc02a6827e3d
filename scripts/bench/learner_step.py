"""µs per tile-coded learner step at 20 seeds (the 20 runs of Curran et al. 2016), both backends side by side.

    PYTHONPATH=. python3 scripts/bench/learner_step.py --out learner_step.json \\
        [--cases mc3d,mc4d,swimmer3,swimmer6] [--algos q,idrrl,drrl] [--scaling 1,4,...,16384]

For each case (an env's figure config, ``configs/idrrl_*.yaml``) and algorithm (its Q-learning,
IDRRL and DRRL variants) builds the Trainer with ``backend: xla`` and, where the fused kernel
covers the config, ``backend: fused``, jits one vmapped update of ``--steps`` env steps per seed
with evaluations off (the engine's program less the NaN check), compiles it (``compile_s``:
lowering + compilation), runs it once and times ``--repeats`` more calls (median and best).
Both backends run in this process on this card, one after the other. DRRL/IDRRL variants use
random demonstrations (10,000 states, seed 0) whatever their config says: a step's cost does
not depend on the PCA's numbers, and the demonstrations are then drawn in a second instead of
trained. IDRRL is timed twice: from the start (stage 0, where the fused kernel reads only the
current stage's rows) and with every learner put in its last stage (``stage: last``: the
frozen stages' rows are all read, the most work a step does).

``--scaling``: agent-steps/s of the MC3D Q-learner at each number of seeds (``--scaling-steps``
per call; table_size 4096, so 16,384 tables fit one card), both backends.

Also records, per row, the mean return of the training episodes finished in the timed calls: the
fused kernel draws other random numbers than the XLA program, so the two agree statistically,
not bit for bit (a sanity check here; the statistical tests are in ``tests/algos/``).
"""

from __future__ import annotations

import argparse
import datetime
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

import envs_mjx
from jaxrl_hrc.algos import get_algorithm
from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.engine.config import load_config
from jaxrl_hrc.engine.store.run_info import versions

CASES = {  # name -> (config, {algo: variant})
    "mc3d": ("configs/idrrl_mountain_car3d.yaml", {"q": "q", "idrrl": "idrrl_random", "drrl": "drrl_d2"}),
    "mc4d": ("configs/idrrl_mountain_car4d.yaml", {"q": "q", "idrrl": "idrrl_random"}),
    "swimmer3": ("configs/idrrl_swimmer3.yaml", {"q": "q", "idrrl": "idrrl"}),
    "swimmer6": ("configs/idrrl_swimmer6.yaml", {"q": "q", "idrrl": "idrrl"}),
}
RANDOM_DEMOS = {"kind": "random", "n_states": 10000, "seed": 0}


def _returns(carry) -> tuple[int, float]:
    log = carry.log
    n = np.minimum(np.asarray(log.count), log.returns.shape[-1])
    r = np.asarray(log.returns)
    vals = np.concatenate([r[i, : n[i]] for i in range(len(n))])
    return int(vals.size), float(vals.mean()) if vals.size else float("nan")


def _env(v, **env_over):
    env, params = envs_mjx.make(v.env_name, **dict(v.env_static, **env_over))
    return env, (params.replace(**v.env_params) if v.env_params else params)


def _static(v, backend: str, steps: int, repeats: int, **over) -> dict:
    static = dict(v.static, steps_per_update=steps, total_steps=(repeats + 1) * steps, n_eval_episodes=0)
    static["backend"] = backend
    static["max_episodes"] = max(static.get("max_episodes", 4096), 4096)
    if "demos" in static:
        static["demos"] = RANDOM_DEMOS
    return dict(static, **over)


def _last_stage(carry):
    """The carry with every learner in its last stage (IDRRL, either backend)."""
    if hasattr(carry, "transfer"):  # XLA: the counters vector, stage first
        n = carry.switch.shape[-2] + 1
        return carry.replace(transfer=carry.transfer.replace(counts=carry.transfer.counts.at[..., 0].set(n - 1)))
    lanes = carry.fused.lanes
    n = carry.logs[5].shape[-1] + 1
    rule = (jnp.full_like(lanes.rule[0], n - 1),) + lanes.rule[1:]
    return carry.replace(fused=carry.fused._replace(lanes=lanes._replace(rule=rule)))


def _time(update, carry, repeats: int) -> tuple[list, object]:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        carry = jax.block_until_ready(update(carry))
        times.append(time.perf_counter() - t0)
    return times, carry


def measure(v, backend: str, seeds: int, steps: int, repeats: int, stages=("first",), env_over=None, **over):
    """Rows (one per IDRRL start stage in ``stages``): the vmapped update's compile time (once)
    and µs per step at ``seeds`` learners; ``env_over``/``over``: env static / static overrides."""
    env, params = _env(v, **(env_over or {}))
    static = _static(v, backend, steps, repeats, **over)
    row = {"env": v.env_name, "algo": v.algo, "variant": v.name, "backend": backend, "seeds": seeds, "steps": steps}
    row.update(over, **(env_over or {}))
    try:
        trainer = get_algorithm(v.algo).make_trainer(static, env)
    except ConfigError as err:  # the fused kernel does not cover this config
        return [dict(row, unavailable=str(err))]
    hp = {k: jnp.float32(x) for k, x in v.hparams.items()}
    keys = jax.random.split(jax.random.PRNGKey(0), seeds)
    init = jax.jit(jax.vmap(lambda k: trainer.init(k, hp, params)))
    carry = init(keys)
    t0 = time.perf_counter()
    # donated, as the engine's chunks are: else every call copies the table and logs it aliases
    update = jax.jit(jax.vmap(lambda c: trainer.update(c, hp, params)), donate_argnums=0).lower(carry).compile()
    compile_s = time.perf_counter() - t0
    rows = []
    for stage in stages:
        carry = init(keys) if stage == "first" else _last_stage(init(keys))
        t0 = time.perf_counter()
        carry = jax.block_until_ready(update(carry))
        first_s = time.perf_counter() - t0
        times, carry = _time(update, carry, repeats)
        n_ep, mean_ret = _returns(carry)
        med = float(np.median(times))
        r = dict(row, stage=stage) if len(stages) > 1 else dict(row)
        rows.append(
            dict(
                r,
                compile_s=round(compile_s, 2),
                first_call_s=round(first_s, 3),
                us_per_step=round(med / steps * 1e6, 3),
                us_per_step_best=round(min(times) / steps * 1e6, 3),
                us_per_step_each=[round(t / steps * 1e6, 3) for t in times],
                agent_steps_per_s=round(seeds * steps / med, 1),
                n_episodes=n_ep,
                mean_episode_return=mean_ret,
            )
        )
    return rows


def check(v, seeds: int = 4, steps: int = 500) -> dict:
    """The compiled kernel against its plain-JAX reference (``impl="reference"``) on this
    device: ``steps`` steps of ``seeds`` Q-learners from the same carry (floats may round
    differently on a GPU; a differing float near a decision then changes the trajectory)."""
    from jaxrl_hrc.algos import qlearning as ql
    from jaxrl_hrc.algos.fused.trainer import make_fused_trainer

    env, params = _env(v)
    static = dict(v.static, steps_per_update=steps, total_steps=steps, n_eval_episodes=0, backend="fused")
    cfg = ql.resolve_static(static)
    hp = {k: jnp.float32(x) for k, x in v.hparams.items()}
    keys = jax.random.split(jax.random.PRNGKey(1), seeds)
    out = {}
    for impl in ("kernel", "reference"):
        impl_here = impl if impl == "reference" or jax.default_backend() == "gpu" else "interpret"  # CPU dry runs
        tr = make_fused_trainer(cfg, env, impl=impl_here)
        c = jax.jit(jax.vmap(lambda k: tr.init(k, hp, params)))(keys)
        out[impl] = jax.jit(jax.vmap(lambda c: tr.update(c, hp, params)))(c)
    a, b = out["kernel"].fused.lanes, out["reference"].fused.lanes
    same = lambda x, y: bool(np.array_equal(np.asarray(x), np.asarray(y)))
    wa, wb = np.asarray(out["kernel"].weights), np.asarray(out["reference"].weights)
    return {
        "env": v.env_name,
        "seeds": seeds,
        "steps": steps,
        "n_episodes_equal": same(a.n_episodes, b.n_episodes),
        "time_equal": same(a.time, b.time),
        "tiles_equal": same(a.tiles, b.tiles),
        "max_abs_weight_diff": float(np.abs(wa - wb).max()),
        "max_abs_weight": float(np.abs(wb).max()),
    }


def write(a, doc: dict) -> None:
    """The raw file, rewritten after each row (a timeout keeps the rows done)."""
    head = {
        "device": jax.devices()[0].device_kind,
        "date": datetime.date.today().isoformat(),
        "versions": versions(),
        "command": "scripts/bench/learner_step.py "
        + f"--cases {a.cases} --algos {a.algos} --seeds {a.seeds} --steps {a.steps} --repeats {a.repeats}"
        + (f" --scaling {a.scaling} --scaling-steps {a.scaling_steps}" if a.scaling else "")
        + (" --check" if a.check else "")
        + (" --ablate" if a.ablate else ""),
    }
    with open(a.out, "w") as f:
        json.dump(dict(head, **doc), f, indent=1)


def _variant(case: str, algo: str):
    path, names = CASES[case]
    name = names.get(algo)
    if name is None:
        return None
    return next(x for x in load_config(path).variants if x.name == name)


def _rows(fn, *args, **kw) -> list[dict]:
    t0 = time.time()
    try:
        rows = fn(*args, **kw)
        rows = rows if isinstance(rows, list) else [rows]
    except Exception as err:  # one failing row keeps the others
        rows = [{"args": [str(x) for x in args[1:]], **kw, "error": f"{type(err).__name__}: {err}"}]
    for r in rows:
        r["wall_s"] = round(time.time() - t0, 1)
        print(json.dumps(r), flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--algos", default="q,idrrl,drrl")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--backends", default="fused,xla")
    ap.add_argument("--scaling", default="", help="comma-separated seed counts for MC3D Q agent-steps/s")
    ap.add_argument("--scaling-steps", type=int, default=2000)
    ap.add_argument("--check", action="store_true", help="also compare the kernel with its reference per case")
    ap.add_argument("--ablate", action="store_true", help="Swimmer6 Q fused with 1 Euler substep and/or 8 tilings")
    a = ap.parse_args()
    doc = {"results": [], "scaling": [], "fused_check": []}
    for case in a.cases.split(","):
        for algo in a.algos.split(","):
            v = _variant(case, algo)
            stages = ("first", "last") if algo == "idrrl" else ("first",)
            for backend in a.backends.split(",") if v is not None else ():
                rows = _rows(measure, v, backend, a.seeds, a.steps, a.repeats, stages=stages)
                doc["results"] += [dict(r, case=case) for r in rows]
                write(a, doc)
    v = _variant("mc3d", "q")
    for n in [int(x) for x in a.scaling.split(",") if x]:
        for backend in a.backends.split(","):
            doc["scaling"] += _rows(measure, v, backend, n, a.scaling_steps, a.repeats, table_size=4096)
            write(a, doc)
    for env_over, over in (
        (({"n_substeps": 1}, {}), ({}, {"n_tilings": 8}), ({"n_substeps": 1}, {"n_tilings": 8})) if a.ablate else ()
    ):  # what a Swimmer6 step's time is made of
        doc["ablation"] = doc.get("ablation", [])
        doc["ablation"] += _rows(measure, _variant("swimmer6", "q"), "fused", a.seeds, a.steps, a.repeats,
                                 env_over=env_over, **over)  # fmt: skip
        write(a, doc)
    for case in a.cases.split(",") if a.check else ():  # after every timing: a slow check cannot cost one
        doc["fused_check"] += [dict(r, case=case) for r in _rows(check, _variant(case, "q"))]
        write(a, doc)


if __name__ == "__main__":
    main()
