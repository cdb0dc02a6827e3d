"""The fused kernel on masked configs (``episode_budget``, shared hashed tables), beside XLA.

    PYTHONPATH=. python3 scripts/bench/fused_masked_check.py configs/quick/authors/curran_mc3d_fig2.yaml \\
        [--variants q,drrl_d1] [--seeds 4] --out masked_check.json

For each variant: the whole training run (``core.trainer.train_from_trainer``, vmapped over
``--seeds``) with ``backend: fused`` and with ``backend: xla`` on this device, its compile + run
wall time, each seed's episode count and the mean training return (the two backends draw other
random numbers, so the returns agree statistically, not bit for bit; an episode budget makes
the counts equal). For Q-learning variants also the compiled kernel against its plain-JAX
reference (``impl="reference"``) from the same keys: episode counts and steps equal, the
largest weight difference. Rows are written as they finish.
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
from jaxrl_hrc.core.trainer import train_from_trainer
from jaxrl_hrc.engine.config import load_config
from jaxrl_hrc.engine.store.run_info import versions


def _run(trainer, v, params, seeds: int):
    hp = {k: jnp.float32(x) for k, x in v.hparams.items()}
    train = train_from_trainer(trainer)
    keys = jax.random.split(jax.random.PRNGKey(0), seeds)
    t0 = time.perf_counter()
    carry, metrics = jax.block_until_ready(jax.jit(jax.vmap(lambda k: train(k, hp, params)))(keys))
    wall = time.perf_counter() - t0
    n = np.asarray(metrics["n_episodes"]).reshape(seeds, -1)[:, -1]
    ret = np.asarray(metrics["episode_return"]).reshape(seeds, -1)
    cap = ret.shape[1]
    vals = np.concatenate([ret[i, : min(int(n[i]), cap)] for i in range(seeds)])
    return carry, {
        "wall_s": round(wall, 2),
        "n_episodes": n.tolist(),
        "mean_return": float(vals.mean()) if vals.size else None,
    }


def check_variant(v, seeds: int) -> dict:
    """Both backends' runs of variant ``v`` and, for Q-learning, kernel vs reference."""
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    params = params.replace(**v.env_params) if v.env_params else params
    row = {"variant": v.name, "algo": v.algo, "seeds": seeds, "device": jax.devices()[0].device_kind}
    algo = get_algorithm(v.algo)
    for backend in ("fused", "xla"):
        try:
            _, row[backend] = _run(algo.make_trainer(dict(v.static, backend=backend), env), v, params, seeds)
        except Exception as err:  # a failed compile is the finding
            row[backend] = {"error": f"{type(err).__name__}: {str(err)[:2000]}"}
    if v.algo == "qlearning" and "error" not in row["fused"]:
        from jaxrl_hrc.algos import qlearning as ql
        from jaxrl_hrc.algos.fused.trainer import make_fused_trainer

        cfg = ql.resolve_static(dict(v.static, backend="fused"))
        impl = "kernel" if jax.default_backend() == "gpu" else "interpret"
        (ck, mk), (cr, mr) = (_run(make_fused_trainer(cfg, env, impl=i), v, params, seeds) for i in (impl, "reference"))
        wk, wr = np.asarray(ck.weights), np.asarray(cr.weights)
        row["kernel_vs_reference"] = {
            "n_episodes_equal": mk["n_episodes"] == mr["n_episodes"],
            "steps_equal": bool(np.array_equal(np.asarray(ck.steps), np.asarray(cr.steps))),
            "max_abs_weight_diff": float(np.abs(wk - wr).max()),
            "max_abs_weight": float(np.abs(wr).max()),
        }
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--variants", default="", help="comma-separated names (default: every variant)")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    cfg = load_config(a.config)
    names = [x for x in a.variants.split(",") if x] or [v.name for v in cfg.variants]
    doc = {
        "command": f"scripts/bench/fused_masked_check.py {a.config} --variants {','.join(names)} --seeds {a.seeds}",
        "date": datetime.date.today().isoformat(),
        "versions": versions(),
        "rows": [],
    }
    for v in (v for v in cfg.variants if v.name in names):
        t0 = time.time()
        row = check_variant(v, a.seeds)
        row["total_s"] = round(time.time() - t0, 1)
        print(json.dumps(row), flush=True)
        doc["rows"].append(row)
        with open(a.out, "w") as f:
            json.dump(doc, f, indent=1)


if __name__ == "__main__":
    main()
