"""Per-env-step cost of a config's variants at a small seed count (the seed-000 setting).

    PYTHONPATH=. python3 scripts/bench/step_latency.py configs/idrrl_swimmer3.yaml q,idrrl --steps 20000

Builds each variant (demonstrations come from ``$JAXRL_HRC_CACHE`` or are collected), jits
one vmapped update of ``--steps`` env steps with evaluations off, runs it twice and times
the second call. Prints µs per (batched) env step and a checksum of the final carry, so
two runs under different XLA flags can be compared for speed *and* equality.
"""
from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

import envs_mjx
from jaxrl_hrc.algorithms import get_algorithm
from jaxrl_hrc.config import load_config


def measure(v, seeds: int, steps: int) -> dict:
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    params = params.replace(**v.env_params) if v.env_params else params
    static = dict(v.static, steps_per_update=steps, total_steps=2 * steps, n_eval_episodes=0)
    t0 = time.perf_counter()
    trainer = get_algorithm(v.algo).make_trainer(static, env)
    build_s = time.perf_counter() - t0
    hp = {k: jnp.float32(x) for k, x in v.hparams.items()}
    keys = jax.random.split(jax.random.PRNGKey(0), seeds)
    carry = jax.jit(jax.vmap(lambda k: trainer.init(k, hp, params)))(keys)
    update = jax.jit(jax.vmap(lambda c: trainer.update(c, hp, params)))
    t0 = time.perf_counter()
    carry = jax.block_until_ready(update(carry))
    first_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    carry = jax.block_until_ready(update(carry))
    dt = time.perf_counter() - t0
    leaves = [np.asarray(x, np.float64) for x in jax.tree_util.tree_leaves(carry) if jnp.issubdtype(x.dtype, jnp.floating)]
    return {"variant": v.name, "env": v.env_name, "seeds": seeds, "steps": steps, "build_s": round(build_s, 2),
            "compile_plus_first_s": round(first_s, 2), "us_per_step": round(dt / steps * 1e6, 2),
            "checksum": float(sum(np.abs(x).sum() for x in leaves)), "device": jax.devices()[0].device_kind}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("variants", help="comma-separated variant names")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=20000)
    a = ap.parse_args()
    cfg = load_config(a.config)
    names = a.variants.split(",")
    unknown = set(names) - {v.name for v in cfg.variants}
    if unknown:
        raise SystemExit(f"step_latency: unknown variants {sorted(unknown)}; allowed: {[v.name for v in cfg.variants]}")
    for v in cfg.variants:
        if v.name in names:
            print(json.dumps(measure(v, a.seeds, a.steps)), flush=True)


if __name__ == "__main__":
    main()
