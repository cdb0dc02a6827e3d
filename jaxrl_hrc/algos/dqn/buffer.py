"""A uniform replay buffer held in the jitted learner state (fixed-size arrays, a ring).

Each slot stores one transition ``(obs, action, reward, next_obs, terminated)``; ``next_obs``
is the observation the step produced before any auto-reset (``info["final_obs"]``), so a
truncated episode's last transition bootstraps from its true next state while
``terminated`` alone stops bootstrapping.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Replay:
    data: dict  # name -> [capacity, ...]
    ptr: jax.Array  # int32, next slot to write
    size: jax.Array  # int32, filled slots (<= capacity)


def replay_init(capacity: int, example: dict) -> Replay:
    """Empty buffer with slots shaped like ``example`` (one transition, unbatched)."""
    data = jax.tree_util.tree_map(lambda x: jnp.zeros((capacity,) + jnp.shape(x), jnp.asarray(x).dtype), example)
    return Replay(data=data, ptr=jnp.zeros((), jnp.int32), size=jnp.zeros((), jnp.int32))


def replay_add(buf: Replay, batch: dict) -> Replay:
    """Write ``batch`` (leading axis [N], N <= capacity) at the ring's pointer."""
    capacity = jax.tree_util.tree_leaves(buf.data)[0].shape[0]
    n = jax.tree_util.tree_leaves(batch)[0].shape[0]
    idx = (buf.ptr + jnp.arange(n)) % capacity
    data = jax.tree_util.tree_map(lambda d, x: d.at[idx].set(x.astype(d.dtype)), buf.data, batch)
    return Replay(data=data, ptr=(buf.ptr + n) % capacity, size=jnp.minimum(buf.size + n, capacity))


def replay_sample(buf: Replay, key, batch_size: int) -> dict:
    """``batch_size`` transitions drawn uniformly (with replacement) from the filled slots."""
    idx = jax.random.randint(key, (batch_size,), 0, jnp.maximum(buf.size, 1))
    return jax.tree_util.tree_map(lambda d: d[idx], buf.data)
