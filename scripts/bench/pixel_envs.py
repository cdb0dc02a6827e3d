"""Rendered pixel-env steps per second at 1, 4, 16, ..., 16,384 parallel envs.

    PYTHONPATH=. python3 scripts/bench/pixel_envs.py --out pixel_envs.json
    PYTHONPATH=. python3 scripts/bench/pixel_envs.py --envs MobileRobot2D --batches 1,4 --steps 20   # CPU dry run

Each step is a full ``envs_mjx.AutoReset`` step of an ``envs_mjx.pixel`` env with a uniformly
random action, including the ray-cast RGB observation (``--image-size`` pixels square, uint8)
and, on a step that ends an episode, a reset with its own render. One jitted ``lax.scan`` of
``--steps`` steps over a vmapped batch; every observation is summed into the carry so the
renderer cannot be dropped as dead code. The first call compiles; the fastest of
``--repeats`` later calls (fresh keys) is reported (``scripts/bench/timing.sweep_batches``,
which shortens the scan at large batches so that one call stays under ``--max-call-s``).
``--full-batches-for`` names the envs timed at every batch; the others only at the largest.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

import envs_mjx
from jaxrl_hrc.engine.store.run_info import versions
from scripts.bench.timing import device_kind, sweep_batches, write_json

NAMES = ("MobileRobot1D", "MobileRobot2D", "MobileRobot2DTwoTargets", "MobileRobot2DLine")


def make_program(name: str, image_size: int):
    """``make(batch, steps) -> run(key)``: ``steps`` auto-reset steps of ``batch`` envs."""
    env, params = envs_mjx.make(name, image_size=image_size)
    wrapped = envs_mjx.AutoReset(env)
    n_actions = env.action_space(params).n

    def make(batch: int, steps: int):
        def one_env(key):
            k0, k_run = jax.random.split(key)
            _, state = wrapped.reset(k0, params)

            def body(carry, k):
                s, checksum = carry
                k_act, k_step = jax.random.split(k)
                action = jax.random.randint(k_act, (), 0, n_actions)
                obs, s, reward, *_ = wrapped.step(k_step, s, action, params)
                return (s, checksum + jnp.sum(obs, dtype=jnp.uint32)), reward

            (_, checksum), rewards = jax.lax.scan(body, (state, jnp.uint32(0)), jax.random.split(k_run, steps))
            return checksum, rewards.sum()

        @jax.jit
        def run(key):
            checksum, reward = jax.vmap(one_env)(jax.random.split(key, batch))
            return checksum.sum(), reward.sum()

        return run

    return make


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default=",".join(NAMES))
    ap.add_argument("--full-batches-for", default="MobileRobot2D", help="envs timed at every batch")
    ap.add_argument("--batches", default=",".join(str(4**i) for i in range(8)))
    ap.add_argument("--steps", type=int, default=100, help="steps per env per call (fewer at large batches)")
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-call-s", type=float, default=2.0)
    ap.add_argument("--out", default="pixel_envs.json")
    args = ap.parse_args(argv)
    batches = [int(b) for b in args.batches.split(",")]
    full = set(args.full_batches_for.split(","))
    doc = {"benchmark": "pixel_envs", "device": device_kind(), "versions": versions(), "results": []}
    for name in args.envs.split(","):
        todo = batches if name in full else batches[-1:]
        extra = {"env": name, "image_size": args.image_size}
        sweep_batches(
            doc,
            args.out,
            name,
            make_program(name, args.image_size),
            todo,
            args.steps,
            args.max_call_s,
            extra,
            args.repeats,
        )
    write_json(args.out, doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
