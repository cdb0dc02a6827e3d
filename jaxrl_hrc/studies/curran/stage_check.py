"""Where IDRRL's stages stand after a short run: a check of the transfer rule on a few seeds.

Curran et al.'s IDRRL leaves a stage after ``patience`` consecutive episodes whose fraction of
updates that kept the greedy action is above ``unchanged_threshold`` (their code: > 0.95 in 50
episodes in a row). ``check`` builds a config variant's trainer, runs it for its
``total_steps`` on ``seeds`` seeds (one jitted vmap, no run folder) and returns
``prefix.stage_record`` of the result: the stage each seed reached, the episodes at which later
stages began, the unchanged fraction of the last 100 episodes, the share of converged episodes
and the longest streak of them, plus the mean training return per stage.

    python -m jaxrl_hrc.studies.curran.stage_check configs/authors/curran_mc3d_fig3.yaml idrrl_good \
        --seeds 4 --set static.total_steps=3000000 --set static.max_episodes=8000 \
        --set static.episode_budget=8000 --set static.n_eval_episodes=0 --set static.backend=xla
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import numpy as np

import envs_mjx
from jaxrl_hrc.algos import get_algorithm
from jaxrl_hrc.engine.config import load_config, select_variants
from jaxrl_hrc.engine.grid import build_batch, grid_points
from jaxrl_hrc.studies.curran.prefix import stage_record


def run_metrics(path, variant: str, seeds: int, overrides=()) -> tuple[dict, dict]:
    """(metrics as numpy arrays over the seeds, the variant's static config) after the whole run."""
    cfg = select_variants(load_config(path, list(overrides)), [variant])
    v = cfg.variants[0]
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    params = params.replace(**v.env_params)
    trainer = get_algorithm(v.algo).make_trainer(v.static, env)
    batch = build_batch(grid_points(cfg.axes, cfg.mode), np.arange(seeds), v.hparams, params)
    carry = jax.jit(jax.vmap(trainer.init))(batch.keys, batch.hparams, batch.env_params)
    update = jax.jit(jax.vmap(trainer.update))
    for _ in range(trainer.n_updates):
        carry = update(carry, batch.hparams, batch.env_params)
    metrics = jax.jit(jax.vmap(trainer.metrics))(carry)
    return {k: np.asarray(x) for k, x in metrics.items()}, dict(v.static)


def check(path, variant: str, seeds: int = 4, overrides=()) -> dict:
    """The stage record (``prefix.stage_record``) of a short run, with episodes and return per stage."""
    t0 = time.perf_counter()
    metrics, static = run_metrics(path, variant, seeds, overrides)
    record = stage_record(metrics, static)
    if record is None:
        raise ValueError(f"{variant}: not a staged learner (no episode_stage metric); give an IDRRL variant")
    count = np.minimum(metrics["n_episodes"], metrics["episode_return"].shape[1])
    ret, stage = metrics["episode_return"], metrics["episode_stage"]
    record["episodes"] = count.tolist()
    record["return_per_stage"] = [
        {int(k): float(ret[b, : count[b]][stage[b, : count[b]] == k].mean()) for k in np.unique(stage[b, : count[b]])}
        for b in range(len(count))
    ]
    record.update(config=str(path), variant=variant, seeds=seeds, overrides=list(overrides))
    record["wall_s"] = round(time.perf_counter() - t0, 1)
    record["device"] = jax.devices()[0].device_kind
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m jaxrl_hrc.studies.curran.stage_check", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("config")
    ap.add_argument("variant")
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="config override (as jaxrl-hrc run)"
    )
    args = ap.parse_args(argv)
    print(json.dumps(check(args.config, args.variant, args.seeds, args.set)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
