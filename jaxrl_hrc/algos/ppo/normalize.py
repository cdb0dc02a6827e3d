"""Running observation and reward normalisation (baselines ``RunningMeanStd`` / ``VecNormalize``).

Batched Welford: Chan et al.'s parallel update merges a batch's mean and variance into
the running ones. Like baselines, the statistics start at mean 0, var 1 with a
pseudo-count of 1e-4, and normalised observations are clipped to [-10, 10].

Rewards as ``VecNormalize(ret=True)`` scales them: each env keeps a running discounted
return ``ret = gamma * ret + r`` (reset to 0 where an episode ends), the running variance
of those returns is updated with the batch of ``ret`` every vector step, and the reward
the learner sees is ``clip(r / sqrt(var + 1e-8), -10, 10)`` (no mean is subtracted).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

CLIP = 10.0
EPS = 1e-8


@struct.dataclass
class ObsNorm:
    count: jax.Array  # float scalar
    mean: jax.Array  # [obs_dim]
    var: jax.Array  # [obs_dim], population variance


def obs_norm_init(obs_dim: int, dtype=None) -> ObsNorm:
    dtype = dtype or jnp.zeros(()).dtype
    return ObsNorm(jnp.asarray(1e-4, dtype), jnp.zeros((obs_dim,), dtype), jnp.ones((obs_dim,), dtype))


def obs_norm_update(norm: ObsNorm, x) -> ObsNorm:
    """Merge a batch ``x`` [B, obs_dim] into the running statistics."""
    x = x.astype(norm.mean.dtype)
    b_count = jnp.asarray(x.shape[0], norm.count.dtype)
    b_mean, b_var = jnp.mean(x, axis=0), jnp.var(x, axis=0)
    total = norm.count + b_count
    delta = b_mean - norm.mean
    mean = norm.mean + delta * b_count / total
    m2 = norm.var * norm.count + b_var * b_count + delta**2 * norm.count * b_count / total
    return ObsNorm(total, mean, m2 / total)


def normalize(norm: ObsNorm, x):
    """``clip((x - mean) / sqrt(var + 1e-8), -10, 10)``."""
    return jnp.clip((x - norm.mean) / jnp.sqrt(norm.var + EPS), -CLIP, CLIP)


@struct.dataclass
class RetNorm:
    ret: jax.Array  # [num_envs] running discounted return of each env's episode
    stats: ObsNorm  # scalar running statistics of ``ret``


def ret_norm_init(num_envs: int, dtype=None) -> RetNorm:
    dtype = dtype or jnp.zeros(()).dtype
    stats = ObsNorm(jnp.asarray(1e-4, dtype), jnp.zeros((), dtype), jnp.ones((), dtype))
    return RetNorm(jnp.zeros((num_envs,), dtype), stats)


def ret_norm_step(rn: RetNorm, reward, done, gamma) -> tuple[RetNorm, jax.Array]:
    """One vector step: ``reward``, ``done`` [N] -> (new state, scaled reward [N])."""
    ret = rn.ret * gamma + reward.astype(rn.ret.dtype)
    stats = obs_norm_update(rn.stats, ret)
    scaled = jnp.clip(reward / jnp.sqrt(stats.var + EPS), -CLIP, CLIP)
    return RetNorm(jnp.where(done, jnp.zeros_like(ret), ret), stats), scaled
