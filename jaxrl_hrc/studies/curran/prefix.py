"""Tables of a run stopped part way (a time limit): the metrics of its last checkpoint.

A ``jaxrl-hrc run`` writes ``metrics.parquet`` only when every update is done. The runs of the
Curran et al. figures at the authors' length take longer than one GPU job, so a job ends with a
checkpoint (``checkpoints/<variant>__g<k>.npz``, the whole batched carry) and is continued with
``--resume``. ``write_prefix_tables`` reads those checkpoints, rebuilds the carry's structure
from the run's resolved ``config.yaml`` (the trainer is built, so demonstrations come from the
cache; no training runs), applies the trainer's ``metrics`` and writes the same tables a finished
run writes (``metrics.parquet``, ``eval.parquet``) plus ``prefix.json``: per variant, the updates
done of the total and the training episodes every seed had finished.

    python -m jaxrl_hrc.studies.curran.prefix RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import jax
import numpy as np
import pyarrow as pa
import yaml

import envs_mjx
from jaxrl_hrc.algos import get_algorithm
from jaxrl_hrc.engine.config import parse_config
from jaxrl_hrc.engine.grid import build_batch, grid_points, take
from jaxrl_hrc.engine.store import results
from jaxrl_hrc.engine.store.atomic import atomic_write_json
from jaxrl_hrc.engine.store.checkpoint import fit_leaves, read_checkpoint


def _variant_metrics(cfg, v, run_dir: Path):
    """(metrics over the batch, nan_flag, updates done, trainer, batch, points) of variant ``v``'s
    checkpoints, or None when it has none."""
    paths = sorted((run_dir / "checkpoints").glob(f"{v.name}__g*.npz"), key=lambda p: int(p.stem.rsplit("g", 1)[1]))
    if not paths:
        return None
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    params = params.replace(**v.env_params)
    trainer = get_algorithm(v.algo).make_trainer(v.static, env)
    points = grid_points(cfg.axes, cfg.mode)
    batch = build_batch(points, np.arange(cfg.seed_offset, cfg.seed_offset + cfg.seeds), v.hparams, params)
    parts, flags, done = [], [], []
    for path in paths:
        leaves, meta = read_checkpoint(path)
        start, stop = meta["group"]
        saved = len(meta["nan_flag"])
        inputs = take((batch.keys, batch.hparams, batch.env_params), np.full(saved, start))  # shapes only
        like = jax.eval_shape(jax.vmap(trainer.init), *inputs)
        carry = fit_leaves(path, leaves, like)
        metrics = jax.jit(jax.vmap(trainer.metrics))(carry)
        parts.append({k: np.asarray(a)[: stop - start] for k, a in metrics.items()})
        flags.append(np.asarray(meta["nan_flag"], bool)[: stop - start])
        done.append(int(meta["updates_done"]))
    metrics = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return metrics, np.concatenate(flags), min(done), trainer, batch, points


def _loadable(raw: dict) -> dict:
    """A resolved ``config.yaml`` (each variant names its env) in the loader's form (one env)."""
    names = {v["env"]["name"] for v in raw["variants"]}
    if len(names) != 1:
        raise ValueError(f"prefix tables need one env per run folder, got {sorted(names)}")
    out = dict(raw, env={"name": names.pop()})
    out["variants"] = [dict(v, env={k: e for k, e in v["env"].items() if k != "name"}) for v in raw["variants"]]
    return out


def write_prefix_tables(run_dir) -> dict:
    """Write ``metrics.parquet``, ``eval.parquet`` and ``prefix.json`` of a stopped run; returns
    the prefix summary ``{variant: {updates_done, n_updates, env_steps_done, episodes_min, ...}}``."""
    run_dir = Path(run_dir)
    raw = yaml.safe_load((run_dir / "config.yaml").read_text())
    cfg = parse_config(_loadable(raw))
    ep_tables, ev_tables, summary = [], [], {}
    for v in cfg.variants:
        got = _variant_metrics(cfg, v, run_dir)
        if got is None:
            summary[v.name] = {"updates_done": 0, "n_updates": None}
            continue
        metrics, nan_flag, done, trainer, batch, points = got
        ep_tables.append(
            results.episode_table(v.name, v.env_name, batch.seeds, batch.point_index, points, metrics, nan_flag)
        )
        ev = results.eval_table(v.name, v.env_name, batch.seeds, batch.point_index, points, metrics)
        ev_tables += [ev] if ev is not None else []
        n_ep = np.asarray(metrics["n_episodes"])
        summary[v.name] = {
            "updates_done": done,
            "n_updates": trainer.n_updates,
            "env_steps_done": done * trainer.env_steps_per_update,
            "env_steps_total": trainer.n_updates * trainer.env_steps_per_update,
            "episodes_min": int(n_ep.min()),
            "episodes_mean": float(n_ep.mean()),
            "episode_budget": int(v.static.get("episode_budget", 0)),
            "nan_runs": int(nan_flag.sum()),
        }
    if ep_tables:
        results.write_parquet(run_dir / "metrics.parquet", pa.concat_tables(ep_tables, promote_options="default"))
    if ev_tables:
        results.write_parquet(run_dir / "eval.parquet", pa.concat_tables(ev_tables, promote_options="default"))
    atomic_write_json(run_dir / "prefix.json", summary)
    return summary


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(arg, json.dumps(write_prefix_tables(arg)))
