"""How many device-loop iterations one update of each variant of an experiment config runs.

A GPU runs every iteration of an XLA ``while`` as a host round trip, so a learner step that
holds loops of its own (e.g. physics substeps not unrolled) pays for each. This compiles one
update of one seed on this machine's backend, at ``--steps`` env steps per update (the loop
structure does not depend on it), and counts with ``jaxrl_hrc.bench.loop_iterations`` (the
CPU's jax.random loops, one kernel on a GPU, left out). One loop iteration per env step plus
the evaluation's ``eval_max_steps`` means the step itself runs no loop.

  PYTHONPATH=. python3 scripts/bench/config_loop_iterations.py configs/idrrl_swimmer6.yaml
"""
from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

import envs_mjx
from jaxrl_hrc.algorithms import get_algorithm
from jaxrl_hrc.bench import CPU_ONLY_LOOPS, loop_iterations
from jaxrl_hrc.config import load_config


def variant_loops(variant, steps: int) -> dict:
    """``loop_iterations`` of one update of ``variant`` at ``steps`` env steps per update."""
    env, params = envs_mjx.make(variant.env_name, **variant.env_static)
    params = params.replace(**variant.env_params)
    static = dict(variant.static, total_steps=steps, steps_per_update=steps)
    trainer = get_algorithm(variant.algo).make_trainer(static, env)
    hp = {k: jnp.asarray(v) for k, v in variant.hparams.items()}
    carry = jax.eval_shape(lambda k: trainer.init(k, hp, params), jax.random.PRNGKey(0))
    text = jax.jit(lambda c: trainer.update(c, hp, params)).lower(carry).compile().as_text()
    return loop_iterations(text, skip_op_names=CPU_ONLY_LOOPS)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--steps", type=int, default=100, help="env steps per compiled update")
    ap.add_argument("--variants", nargs="*", help="only these variants (default: all)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    for v in cfg.variants:
        if args.variants and v.name not in args.variants:
            continue
        out = variant_loops(v, args.steps)
        print(f"{v.name}: {out['total']} loop iterations per update of {args.steps} steps; "
              + "; ".join(f"{n} = {nesting}" for nesting, n in out["loops"]), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
