"""A trained group of the suite read back from its sweep folder: finished or not, final carries.

One static group (``regimes.by_group``) trains as one ``run_experiment`` sweep into
``OUT/train/<group>/``; these helpers tell whether that sweep finished with exactly the
group's config and read its learners' final PPO carries (policies, snapshots) back from the
sweep's checkpoints, in batch order (regime-major, then seed).
"""

from __future__ import annotations

from pathlib import Path

import jax
import numpy as np
import yaml

import envs_mjx
from jaxrl_hrc.algos import ppo
from jaxrl_hrc.engine.grid import build_batch, grid_points, take
from jaxrl_hrc.engine.store.checkpoint import load_checkpoint
from jaxrl_hrc.engine.sweep import resolved_config


def make_env(exp):
    """(env, its params with the sweep's env overrides, the variant) of a group's sweep config."""
    v = exp.variants[0]
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    return env, params.replace(**v.env_params), v


def group_batch(exp, params, hparams):
    """The sweep's flattened batch (grid point x seed) of a group."""
    seeds = np.arange(exp.seed_offset, exp.seed_offset + exp.seeds)
    return build_batch(grid_points(exp.axes, exp.mode), seeds, hparams, params)


def training_finished(exp, train_dir: Path) -> bool:
    """True when ``train_dir`` holds the finished sweep of exactly ``exp``."""
    cfg_path, summary = train_dir / "config.yaml", train_dir / "summary.json"
    if not (cfg_path.exists() and summary.exists()):
        return False
    # compare through a YAML round trip, the way run_experiment wrote it
    want = yaml.safe_load(yaml.safe_dump(resolved_config(exp), sort_keys=False))
    return yaml.safe_load(cfg_path.read_text()) == want


def final_carries(exp, train_dir: Path):
    """The final PPO carries of a finished sweep, batched [B] in batch order, with the env,
    its default params and the sweep's batch (``batch.env_params``: each learner's).

    Read from the sweep's checkpoints (each memory group's whole carry after its last
    chunk); a group's file may be padded to the device count, so its size is read from
    the file and the padding dropped.
    """
    env, params, v = make_env(exp)
    trainer = ppo.make_trainer(v.static, env)
    batch = group_batch(exp, params, v.hparams)
    one = jax.eval_shape(trainer.init, batch.keys[0], take(batch.hparams, 0), take(batch.env_params, 0))
    parts = []
    for path in (train_dir / "checkpoints").glob(f"{v.name}__g*.npz"):
        with np.load(path) as z:  # leaf_0's leading axis is the (padded) group size
            n = int(z["leaf_0"].shape[0])
        like = jax.tree_util.tree_map(lambda s: jax.ShapeDtypeStruct((n,) + s.shape, s.dtype), one)
        carry, meta = load_checkpoint(path, like)
        if int(meta["updates_done"]) != trainer.n_updates:
            raise RuntimeError(f"{path}: training unfinished ({meta['updates_done']}/{trainer.n_updates} updates)")
        start, stop = meta["group"]
        parts.append((start, jax.tree_util.tree_map(lambda x: x[: stop - start], carry)))
    parts.sort(key=lambda p: p[0])
    if sum(jax.tree_util.tree_leaves(p[1])[0].shape[0] for p in parts) != batch.size:
        raise RuntimeError(f"{train_dir}: checkpoints do not cover the batch of {batch.size}")
    carry = jax.tree_util.tree_map(lambda *xs: np.concatenate(xs), *[p[1] for p in parts])
    return carry, env, params, batch, v.static


def abstract_carry(exp):
    """Shapes and dtypes [B, ...] of a group's final carries (as ``final_carries`` reads them),
    known before training: what the evaluation programs are compiled for."""
    env, params, v = make_env(exp)
    trainer = ppo.make_trainer(v.static, env)
    batch = group_batch(exp, params, v.hparams)
    one = jax.eval_shape(trainer.init, batch.keys[0], take(batch.hparams, 0), take(batch.env_params, 0))
    # no weak types: the carries read from checkpoints are plain numpy arrays
    return jax.tree_util.tree_map(lambda s: jax.ShapeDtypeStruct((batch.size,) + s.shape, s.dtype), one), batch


def final_policies(exp, train_dir: Path):
    """The trained ``PolicyParams`` of a finished sweep, batched [B] in batch order."""
    carry, env, params, _, static = final_carries(exp, train_dir)
    return ppo.policy_from_carry(carry, ppo.net_config(static, env)), env, params
