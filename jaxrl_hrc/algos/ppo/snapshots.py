"""Policy snapshots kept in the PPO carry for evaluation during training (Haslum 2019 Figs. 5.2, 5.4).

The thesis plots the return of the policy evaluated periodically during training. Running
those evaluation episodes inside the training scan would add hundreds of sequential env
steps per point, so instead the carry keeps a fixed buffer of ``K`` policies (network and
observation statistics): slot 0 the initial policy, slot k the policy after
``k * snapshot_every`` updates. The buffer is evaluated after training, all learners and
snapshots in one batch (``jaxrl_hrc.studies.hrc.curves``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxrl_hrc.algos.ppo.normalize import ObsNorm


def n_snapshots(snapshot_every: int, n_updates: int) -> int:
    """Slots of the buffer: the initial policy plus one every ``snapshot_every`` updates (0: none)."""
    return 0 if snapshot_every <= 0 else 1 + n_updates // snapshot_every


def snapshot_steps(snapshot_every: int, n_updates: int, steps_per_update: int) -> list[int]:
    """Env steps per learner at which each slot was taken, [K]."""
    return [k * snapshot_every * steps_per_update for k in range(n_snapshots(snapshot_every, n_updates))]


def snapshots_init(policy_net, obs_norm: ObsNorm, k: int):
    """A buffer of ``k`` copies of the initial policy (``None`` when ``k == 0``)."""
    if k == 0:
        return None
    tile = lambda x: jnp.broadcast_to(x, (k,) + jnp.shape(x))
    return {"net": jax.tree_util.tree_map(tile, policy_net), "obs_norm": jax.tree_util.tree_map(tile, obs_norm)}


def snapshots_record(buf, policy_net, obs_norm: ObsNorm, updates_done, snapshot_every: int):
    """Write the policy into slot ``updates_done // snapshot_every`` when that divides exactly;
    otherwise the buffer is unchanged (the write goes out of range and is dropped)."""
    if buf is None:
        return None
    k = jax.tree_util.tree_leaves(buf)[0].shape[0]
    slot = jnp.where(updates_done % snapshot_every == 0, updates_done // snapshot_every, k)
    new = {"net": policy_net, "obs_norm": obs_norm}
    return jax.tree_util.tree_map(lambda b, x: b.at[slot].set(x, mode="drop"), buf, new)
