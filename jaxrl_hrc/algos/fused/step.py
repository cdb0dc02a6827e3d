"""Mountain Car for the fused kernels, on [block] vectors: reset, env step and tile indices.

``env_step`` and ``start_state`` are ``envs_mjx.MountainCar``'s step and reset written per axis
(each position and velocity axis its own [B] vector, the RNG ``fused.spec.hash_uniform``);
``fused.envs.MountainCarLanes`` runs them inside the generic fused learner. The env params come
either from a ``FusedSpec`` (constants) or as a traced vector (``env_vector``, ``ENV_FIELDS``
order). ``init_carry`` builds the carry of ``fused.mountain_car``'s API.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.fused.spec import (
    ENV_FIELDS,
    STREAM_RESET,
    FusedCarry,
    FusedSpec,
    hash_uniform,
)


def active_tiles(spec: FusedSpec, obs):
    """Active tiles int32[B, T] of obs (tuple of n_dims float32[B]), as TileCoder.active_tiles."""
    return spec.coder().group_tiles(list(obs))


def env_constants(spec: FusedSpec, envp=None) -> dict:
    """The env params as float32 scalars: ``spec.env`` (static constants) or ``envp``, a
    float32[len(ENV_FIELDS)] vector (``env_vector``; traced, e.g. a sweep's env params)."""
    if envp is None:
        return {k: np.float32(v) for k, v in spec.env}
    return {k: envp[i] for i, k in enumerate(ENV_FIELDS)}


def env_vector(params):
    """float32[len(ENV_FIELDS)] of a ``MountainCarParams`` (leaves may be traced)."""
    return jnp.stack([jnp.asarray(getattr(params, f), jnp.float32) for f in ENV_FIELDS])


def start_state(spec: FusedSpec, key, counter, p=None):
    """Reset: positions and velocities [n_axes] x float32[B] (MountainCar.reset_env).

    ``p``: ``env_constants`` (default: the spec's); ``start_mode`` 1 = uniform over the box,
    else Gymnasium's start (x ~ U[-0.6, -0.4], v = 0)."""
    p = env_constants(spec) if p is None else p
    k = spec.n_axes
    u = [hash_uniform(key, counter, STREAM_RESET * 8 + j) for j in range(2 * k)]
    uniform = p["start_mode"] == 1
    g_lo, g_hi = np.float32(-0.6), np.float32(-0.4)
    lo, hi = p["min_position"], p["max_position"]
    pos = tuple(jnp.where(uniform, lo + (hi - lo) * u[j], g_lo + (g_hi - g_lo) * u[j]) for j in range(k))
    vel = tuple(jnp.where(uniform, p["max_speed"] * (2 * u[k + j] - 1), np.float32(0.0)) for j in range(k))
    return pos, vel


def env_step(spec: FusedSpec, pos, vel, action, p=None):
    """MountainCar.step_env on [B] arrays: (pos, vel, reward, terminated); ``p``: ``env_constants``."""
    p = env_constants(spec) if p is None else p
    f32 = np.float32
    new_pos, new_vel = [], []
    for i, (x, v) in enumerate(zip(pos, vel)):
        if spec.n_axes == 1:
            push = (action - 1).astype(jnp.float32)
        else:
            push = jnp.where(action == 2 + 2 * i, f32(1.0), jnp.where(action == 1 + 2 * i, f32(-1.0), f32(0.0)))
        v = v + (push * p["force"] + jnp.cos(3 * x) * -p["gravity"])
        v = jnp.clip(v, -p["max_speed"], p["max_speed"])
        x = jnp.clip(x + v, p["min_position"], p["max_position"])
        new_pos.append(x)
        if getattr(spec, "walls", "stop") == "clip":  # MountainCar(walls="clip"): the velocity is kept
            new_vel.append(v)
            continue
        stop = (x == p["min_position"]) & (v < 0)
        if spec.n_axes > 1:
            stop = stop | ((x == p["max_position"]) & (v > 0))
        new_vel.append(jnp.where(stop, f32(0.0), v))
    term = jnp.ones(action.shape, bool)
    for x, v in zip(new_pos, new_vel):
        term = term & (x >= p["goal_position"]) & (v >= p["goal_velocity"])
    reward = jnp.where(term, p["goal_reward"], p["step_reward"])
    return tuple(new_pos), tuple(new_vel), reward, term


def hparams_f32(hparams):
    return (
        jnp.asarray(hparams["alpha"], jnp.float32),
        jnp.asarray(hparams["gamma"], jnp.float32),
        jnp.asarray(hparams["epsilon"], jnp.float32),
    )


def init_carry(spec: FusedSpec, keys) -> FusedCarry:
    """Zero weights and a start state per seed; ``keys``: uint32[S] (one per seed)."""
    S, _T, Ap = spec.n_seeds, spec.n_tilings, spec.padded_actions
    keys = jnp.asarray(keys, jnp.uint32)
    if keys.shape != (S,):
        raise ValueError(f"keys: expected shape ({S},), got {keys.shape}")
    pos, vel = start_state(spec, keys, jnp.uint32(0xFFFFFFFF))
    return FusedCarry(
        weights=jnp.zeros((S, spec.n_features, spec.n_actions), jnp.float32),
        position=pos,
        velocity=vel,
        time=jnp.zeros((S,), jnp.int32),
        q=jnp.zeros((S, Ap), jnp.float32),
        tiles=active_tiles(spec, pos + vel),
        key=keys,
        ep_return=jnp.zeros((S,), jnp.float32),
        n_episodes=jnp.zeros((S,), jnp.int32),
        return_sum=jnp.zeros((S,), jnp.float32),
        counter=jnp.zeros((), jnp.uint32),
    )
