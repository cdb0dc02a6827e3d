"""Static layout, carry and random numbers of fused Q-learning (``jaxrl_hrc.algos.fused.mountain_car``).

``FusedSpec`` (built and validated by ``make_spec``) fixes every shape of a fused run;
``FusedCarry`` is the per-seed state between calls; ``hash_uniform`` is the counter-based
RNG that replaces threefry, which has no in-kernel form; ``bytes_per_step`` estimates the
kernel's HBM traffic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.approx.tile_coding import TileCoder

# stream numbers of hash_uniform (the tie noise uses STREAM_TIE + action)
STREAM_EXPLORE, STREAM_RANDOM_ACTION, STREAM_RESET, STREAM_TIE = 1, 2, 3, 16


def lowbias32(x):
    """Chris Wellons' "lowbias32" 32-bit integer finaliser (uint32 -> uint32)."""
    x = x ^ (x >> jnp.uint32(16))
    x = x * jnp.uint32(0x7FEB352D)
    x = x ^ (x >> jnp.uint32(15))
    x = x * jnp.uint32(0x846CA68B)
    return x ^ (x >> jnp.uint32(16))


def hash_uniform(key, counter, stream):
    """U[0, 1) float32 from uint32 ``key`` [B], uint32 ``counter`` (the step) and ``stream``.

    Two rounds of lowbias32 over key, counter and stream (each mixed in by a different
    odd constant); 24 high bits become the mantissa.
    """
    h = lowbias32(key ^ (jnp.uint32(stream) * jnp.uint32(0x9E3779B9)))
    h = lowbias32(h ^ (counter * jnp.uint32(0x85EBCA6B)))
    return (h >> jnp.uint32(8)).astype(jnp.float32) * jnp.float32(1.0 / (1 << 24))


ENV_FIELDS = (
    "max_steps",
    "step_reward",
    "goal_reward",
    "start_mode",
    "goal_velocity",
    "force",
    "gravity",
    "min_position",
    "max_position",
    "max_speed",
    "goal_position",
)  # MountainCarParams fields in FusedSpec.env order (the env vector of ``step.env_vector``)


@dataclass(frozen=True)
class FusedSpec:
    """Static layout of a fused run (hashable: a static argument)."""

    n_seeds: int
    n_axes: int  # Mountain Car position axes: 1 (2D), 2 (3D), 3 (4D)
    n_tilings: int
    tiles_per_dim: int
    table_size: int  # hashed slots per tiling; 0 = dense
    steps: int  # env steps per call
    block: int  # seeds per kernel program
    num_warps: int
    env: tuple  # MountainCarParams fields as (name, value) pairs

    @property
    def n_actions(self) -> int:
        return 1 + 2 * self.n_axes if self.n_axes > 1 else 3

    @property
    def padded_actions(self) -> int:
        return 1 << (self.n_actions - 1).bit_length()

    @property
    def n_dims(self) -> int:
        return 2 * self.n_axes

    def coder(self) -> TileCoder:
        p = dict(self.env)
        k = self.n_axes
        low = [p["min_position"]] * k + [-p["max_speed"]] * k
        high = [p["max_position"]] * k + [p["max_speed"]] * k
        return TileCoder(low, high, self.tiles_per_dim, self.n_tilings, self.table_size or None)

    @property
    def n_features(self) -> int:
        return self.coder().n_features


class FusedCarry(NamedTuple):
    """Per-seed state between calls (leading axis: seeds)."""

    weights: jax.Array  # float32[S, F, A]
    position: tuple  # n_axes x float32[S]
    velocity: tuple  # n_axes x float32[S]
    time: jax.Array  # int32[S], steps into the current episode
    q: jax.Array  # float32[S, A_pad], Q(s, ·) of the current state (padding: 0)
    tiles: jax.Array  # int32[S, T], the current state's tiles
    key: jax.Array  # uint32[S]
    ep_return: jax.Array  # float32[S], return of the running episode
    n_episodes: jax.Array  # int32[S], completed episodes
    return_sum: jax.Array  # float32[S], sum of the completed episodes' returns
    counter: jax.Array  # uint32[] steps taken (the RNG counter, shared by all seeds)


def make_spec(
    env, params=None, *, n_seeds, n_tilings=16, tiles_per_dim=10, table_size=4096, steps=1000, block=1, num_warps=1
) -> FusedSpec:
    """Validated ``FusedSpec`` for ``env`` (an ``envs_mjx.MountainCar``); ``params``: its
    (static here) env params, default ``env.default_params()``.

    ``block`` (seeds per kernel program) and ``num_warps`` default to 1 x 1, the fastest of
    13 configurations measured on an H100 at 4,096 seeds (9.9e8 agent-steps/s vs 4.6e8 at
    8 x 2 and 3.0e8 at 8 x 4; ``docs/results/raw/qlearning_fused.json``)."""
    from envs_mjx.mountain_car import MountainCar

    if not isinstance(env, MountainCar):
        raise ValueError(f"fused Q-learning runs MountainCar only, got {env!r}")
    for name, v in (("n_tilings", n_tilings), ("block", block), ("num_warps", num_warps)):
        if v < 1 or v & (v - 1):
            raise ValueError(f"{name}: must be a power of two (Triton tensor shapes), got {v}")
    if n_seeds % block:
        raise ValueError(f"n_seeds: must be a multiple of block={block}, got {n_seeds}")
    params = env.default_params() if params is None else params
    fields = tuple((f, float(getattr(params, f))) for f in ENV_FIELDS)
    spec = FusedSpec(
        int(n_seeds),
        env.n_axes,
        int(n_tilings),
        int(tiles_per_dim),
        int(table_size),
        int(steps),
        int(block),
        int(num_warps),
        fields,
    )
    total = spec.n_seeds * spec.n_features * spec.n_actions
    if total >= 2**31:
        raise ValueError(
            f"n_seeds x features x actions = {total} must be < 2^31 (int32 offsets); "
            "use fewer seeds per call or a smaller table_size"
        )
    return spec


def bytes_per_step(spec: FusedSpec) -> dict:
    """HBM traffic per agent-step of the fused kernel (estimate): one gather of T rows of
    n_actions floats and T scalar atomic adds (the reset gathers are rare)."""
    row = spec.n_actions * 4
    sector = 32
    sectors_per_row = np.mean([math.ceil(((r * row) % sector + row) / sector) for r in range(sector)])
    return {"logical": spec.n_tilings * (row + 4), "sector": float(spec.n_tilings * (sectors_per_row + 1) * sector)}
