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


def longest_streak(converged) -> int:
    """Longest run of consecutive True values in a 1-d boolean sequence."""
    best = cur = 0
    for c in np.asarray(converged, bool):
        cur = cur + 1 if c else 0
        best = max(best, cur)
    return best


def stage_record(metrics: dict, static: dict) -> dict | None:
    """Per seed (lists over the batch): the stage reached, the episode each later stage began at
    (-1: not reached), the median unchanged fraction of the last 100 episodes, the share of
    episodes the transfer rule counts as converged and the longest streak of them (the rule needs
    ``patience`` in a row). None for a learner without stages (Q-learning, DRRL)."""
    if "episode_stage" not in metrics:
        return None
    threshold, strict = static.get("unchanged_threshold", 0.95), static.get("strict_threshold", False)
    out = {"threshold": threshold, "strict": strict, "patience": static.get("patience", 1)}
    rows = {
        "final_stage": [],
        "switch_episode": [],
        "unchanged_median_last100": [],
        "converged_share": [],
        "longest_streak": [],
    }
    count = np.minimum(np.asarray(metrics["n_episodes"]), metrics["episode_unchanged"].shape[1])
    for b in range(len(count)):
        f = np.asarray(metrics["episode_unchanged"][b, : count[b]], np.float64)
        conv = f > threshold if strict else f >= threshold
        rows["final_stage"].append(int(np.asarray(metrics["stage"])[b]))
        rows["switch_episode"].append(np.asarray(metrics["stage_switch_episode"])[b].astype(int).tolist())
        rows["unchanged_median_last100"].append(float(np.median(f[-100:])) if f.size else None)
        rows["converged_share"].append(float(conv.mean()) if f.size else None)
        rows["longest_streak"].append(longest_streak(conv))
    return dict(out, **rows)


def stage_table(variant: str, seeds, metrics: dict) -> pa.Table:
    """One row per recorded episode: variant, seed, episode, stage, unchanged fraction."""
    count = np.minimum(np.asarray(metrics["n_episodes"]), metrics["episode_stage"].shape[1])
    b_idx = np.repeat(np.arange(len(count)), count)
    e_idx = np.concatenate([np.arange(c) for c in count]) if len(count) else np.zeros(0, int)
    return pa.table(
        {
            "variant": pa.array([variant] * len(b_idx)),
            "seed": pa.array(np.asarray(seeds)[b_idx].astype(np.int64)),
            "episode": pa.array(e_idx.astype(np.int64)),
            "stage": pa.array(np.asarray(metrics["episode_stage"])[b_idx, e_idx].astype(np.int64)),
            "unchanged": pa.array(np.asarray(metrics["episode_unchanged"])[b_idx, e_idx].astype(np.float64)),
        }
    )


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
    ep_tables, ev_tables, st_tables, summary = [], [], [], {}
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
        stages = stage_record(metrics, v.static)
        if stages is not None:
            summary[v.name]["stages"] = stages
            st_tables.append(stage_table(v.name, batch.seeds, metrics))
    if ep_tables:
        results.write_parquet(run_dir / "metrics.parquet", pa.concat_tables(ep_tables, promote_options="default"))
    if ev_tables:
        results.write_parquet(run_dir / "eval.parquet", pa.concat_tables(ev_tables, promote_options="default"))
    if st_tables:
        results.write_parquet(run_dir / "stages.parquet", pa.concat_tables(st_tables))
    atomic_write_json(run_dir / "prefix.json", summary)
    return summary


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(arg, json.dumps(write_prefix_tables(arg)))
