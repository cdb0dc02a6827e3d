"""µs per tile-coded learner step at 20 seeds (the 20 runs of Curran et al. 2016), both backends side by side.

    PYTHONPATH=. python3 scripts/bench/learner_step.py --out learner_step.json \\
        [--cases mc3d,mc4d,swimmer3,swimmer6] [--algos q,idrrl,drrl] [--scaling 1,4,...,16384]

For each case (an env's figure config, ``configs/idrrl_*.yaml``) and algorithm (its Q-learning,
IDRRL and DRRL variants) builds the Trainer with ``backend: xla`` and, where the fused kernel
covers the config, ``backend: fused``, jits one vmapped update of ``--steps`` env steps per seed
with evaluations off (the engine's program less the NaN check), lowers it (``lower_s``), compiles
it (``compile_s``), runs it once and times ``--repeats`` more calls (median and best). Every
program is lowered first and compiled in ``--workers`` host threads at once (the swimmers' first,
so that their long compiles overlap the other rows' timing; ``compile_s`` is then the wall time
of a compile that shared the host's cores); the timed calls run one after another, in the
order of the rows (``compiles_in_flight``: compiles, and a preparation, still running meanwhile on host threads;
programs are prepared, lowered, in one thread beside the timing, the swimmers' first).
Both backends run in this process on this card. DRRL/IDRRL variants use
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
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor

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


def prepare(v, backend: str, seeds: int, steps: int, repeats: int, name: str, env_over=None, **over):
    """``(row, job)``: the row's labels and the update lowered from the carry's shapes (nothing is
    allocated; ``job`` None where the fused kernel does not cover the config). ``build_s``: the
    Trainer's construction (IDRRL: its demonstrations and PCA); ``lower_s``: tracing + lowering.
    ``name`` names the jitted function, so that its XLA module (and PTX) can be found in a dump."""
    env, params = _env(v, **(env_over or {}))
    static = _static(v, backend, steps, repeats, **over)
    row = {"env": v.env_name, "algo": v.algo, "variant": v.name, "backend": backend, "seeds": seeds, "steps": steps}
    row.update(over, **(env_over or {}))
    t0 = time.perf_counter()
    try:
        trainer = get_algorithm(v.algo).make_trainer(static, env)
    except ConfigError as err:  # the fused kernel does not cover this config
        return dict(row, unavailable=str(err)), None
    build_s = time.perf_counter() - t0
    hp = {k: jnp.float32(x) for k, x in v.hparams.items()}
    keys = jax.random.split(jax.random.PRNGKey(0), seeds)
    init = jax.jit(jax.vmap(lambda k: trainer.init(k, hp, params)))

    def step(c):
        return jax.vmap(lambda x: trainer.update(x, hp, params))(c)

    step.__name__ = step.__qualname__ = name
    t0 = time.perf_counter()
    # donated, as the engine's chunks are: else every call copies the table and logs it aliases
    lowered = jax.jit(step, donate_argnums=0).lower(jax.eval_shape(init, keys))
    row.update(module=f"jit_{name}", build_s=round(build_s, 2), lower_s=round(time.perf_counter() - t0, 2))
    return row, {"lowered": lowered, "init": init, "keys": keys}


def compile_job(job: dict) -> dict:
    """Compiles ``job["lowered"]`` (in a worker thread: XLA compiles outside the GIL)."""
    t0 = time.perf_counter()
    job["update"] = job.pop("lowered").compile()
    job["compile_s"] = time.perf_counter() - t0
    return job


def measure(row: dict, job: dict, repeats: int, stages=("first",), in_flight: int = 0) -> list[dict]:
    """Rows (one per IDRRL start stage in ``stages``) of a compiled job: µs per step at the
    row's seeds (median and best of ``repeats`` calls after a first one); ``in_flight``: other
    compiles still running in this process while it was timed (host threads, not the card)."""
    init, keys, update, steps, seeds = job["init"], job["keys"], job["update"], row["steps"], row["seeds"]
    rows = []
    for stage in stages:
        carry = init(keys) if stage == "first" else _last_stage(init(keys))
        t0 = time.perf_counter()
        carry = jax.block_until_ready(update(carry))
        first_s = time.perf_counter() - t0
        times, carry = _time(update, carry, repeats)
        n_ep, mean_ret = _returns(carry)
        del carry
        med = float(np.median(times))
        r = dict(row, stage=stage) if len(stages) > 1 else dict(row)
        rows.append(
            dict(
                r,
                compile_s=round(job["compile_s"], 2),
                compiles_in_flight=in_flight,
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


def _safe(fn, *args, **kw):
    try:
        return fn(*args, **kw)
    except Exception as err:  # one failing row keeps the others
        return {"error": f"{type(err).__name__}: {err}"}


def _plan(a) -> list[tuple]:
    """``(section, case, row labels, job, stages)`` in the order the rows are written:
    the figure cases' rows, the MC3D scaling rows, the Swimmer6 ablation."""
    plan = []
    backends = a.backends.split(",")
    for case in a.cases.split(","):
        for algo in a.algos.split(","):
            v = _variant(case, algo)
            stages = ("first", "last") if algo == "idrrl" else ("first",)
            for b in backends if v is not None else ():
                plan.append(("results", case, (v, b, a.seeds, a.steps, a.repeats, f"{case}_{algo}_{b}"), {}, stages))
    for n in [int(x) for x in a.scaling.split(",") if x]:
        for b in backends:
            args = (_variant("mc3d", "q"), b, n, a.scaling_steps, a.repeats, f"scaling_{n}_{b}")
            plan.append(("scaling", "mc3d", args, {"table_size": 4096}, ("first",)))
    if a.ablate:  # what a Swimmer6 step's time is made of
        for i, (env_over, over) in enumerate((({"n_substeps": 1}, {}), ({}, {"n_tilings": 8}))):
            args = (_variant("swimmer6", "q"), "fused", a.seeds, a.steps, a.repeats, f"ablate{i}_swimmer6")
            plan.append(("ablation", "swimmer6", args, dict(over, env_over=env_over), ("first",)))
    return plan


def _emit(a, doc: dict, section: str, case: str, rows: list, t0: float) -> None:
    for r in rows:
        r.update(case=case, wall_s=round(time.time() - t0, 1))
        print(json.dumps(r, default=str), flush=True)
    doc.setdefault(section, []).extend(rows)
    write(a, doc)


def run_plan(a, doc: dict, plan: list, workers: int, t_start: float) -> None:
    """Prepares the plan's programs in one thread (the swimmers' first: their compiles are the
    longest, so they overlap the other rows' timing), compiles them on ``workers`` threads and
    times them in the plan's order, each row written as it finishes."""
    order = sorted(range(len(plan)), key=lambda i: -{"swimmer6": 2, "swimmer3": 1}.get(plan[i][1], 0))
    sys.setswitchinterval(1e-4)  # the preparing thread then delays a timed call's dispatch by <= 0.1 ms
    compiles = []

    def prep(i):  # in the one preparing thread, in ``order``; its compile goes to the pool
        section, case, args, over, _ = plan[i]
        over = dict(over)
        env_over = over.pop("env_over", None)
        out = _safe(prepare, *args, env_over=env_over, **over)
        if isinstance(out, dict) or out[1] is None:
            return out if isinstance(out, dict) else (out[0], None)
        compiles.append(pool.submit(compile_job, out[1]))
        return out[0], compiles[-1]

    with ThreadPoolExecutor(workers) as pool, ThreadPoolExecutor(1) as preparer:
        futures = {i: preparer.submit(prep, i) for i in order}
        for i, (section, case, args, _, stages) in enumerate(plan):
            got = futures.pop(i).result()
            if isinstance(got, dict):  # prepare failed
                _emit(a, doc, section, case, [dict(got, args=[str(x) for x in args[1:]])], t_start)
                continue
            row, fut = got
            job = fut and _safe(fut.result)
            if job is None or "error" in job:  # unavailable, or the compile failed
                _emit(a, doc, section, case, [dict(row, **(job or {}))], t_start)
                continue
            in_flight = sum(1 for f in compiles if not f.done()) + sum(1 for f in futures.values() if f.running())
            rows = _safe(measure, row, job, a.repeats, stages, in_flight)
            _emit(a, doc, section, case, rows if isinstance(rows, list) else [dict(row, **rows)], t_start)
            del job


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
    ap.add_argument("--check-cases", default="", help="the cases --check runs (default: --cases)")
    ap.add_argument("--ablate", action="store_true", help="Swimmer6 Q fused with 1 Euler substep or 8 tilings")
    ap.add_argument("--workers", type=int, default=0, help="compile threads (0: half the host's cores)")
    a = ap.parse_args()
    doc, t_start = {"results": [], "scaling": [], "fused_check": []}, time.time()
    run_plan(a, doc, _plan(a), a.workers or max(1, (os.cpu_count() or 2) // 2), t_start)
    for case in (
        (a.check_cases or a.cases).split(",") if a.check else ()
    ):  # after every timing: a slow check cannot cost one
        out = _safe(check, _variant(case, "q"))
        _emit(a, doc, "fused_check", case, [out], t_start)


if __name__ == "__main__":
    main()
