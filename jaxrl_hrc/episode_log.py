"""Fixed-size per-episode metrics buffer, written inside ``lax.scan``.

Episodes beyond ``capacity`` are counted in ``count`` but not stored (``count`` may
exceed ``capacity``); readers use ``min(count, capacity)`` entries.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class EpisodeLog:
    returns: jax.Array  # float[capacity]
    lengths: jax.Array  # int32[capacity]
    end_step: jax.Array  # int32[capacity], env steps done when the episode ended
    count: jax.Array  # int32, finished episodes so far
    running_return: jax.Array  # float, return of the episode in progress
    running_length: jax.Array  # int32
    steps: jax.Array  # int32, env steps so far


def episode_log_init(capacity: int, dtype=None) -> EpisodeLog:
    """An empty log for ``capacity`` episodes."""
    dtype = dtype or jnp.zeros(()).dtype
    return EpisodeLog(
        returns=jnp.zeros((capacity,), dtype),
        lengths=jnp.zeros((capacity,), jnp.int32),
        end_step=jnp.zeros((capacity,), jnp.int32),
        count=jnp.zeros((), jnp.int32),
        running_return=jnp.zeros((), dtype),
        running_length=jnp.zeros((), jnp.int32),
        steps=jnp.zeros((), jnp.int32),
    )


def episode_log_step(log: EpisodeLog, reward, done) -> EpisodeLog:
    """Add one env step's ``reward``; when ``done`` store the finished episode."""
    ret = log.running_return + reward
    length = log.running_length + 1
    steps = log.steps + 1
    capacity = log.returns.shape[0]
    # out-of-range index with mode="drop" writes nothing: no branch needed
    idx = jnp.where(done, log.count, capacity)
    return EpisodeLog(
        returns=log.returns.at[idx].set(ret, mode="drop"),
        lengths=log.lengths.at[idx].set(length, mode="drop"),
        end_step=log.end_step.at[idx].set(steps, mode="drop"),
        count=log.count + done.astype(jnp.int32),
        running_return=jnp.where(done, jnp.zeros_like(ret), ret),
        running_length=jnp.where(done, 0, length),
        steps=steps,
    )
