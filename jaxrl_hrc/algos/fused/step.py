"""One fused Q-learning step for a block of seeds, written once in plain JAX.

``block_step`` is the body of both programs: the Pallas kernel of
``jaxrl_hrc.algos.fused.mountain_car`` (table reads and adds through Triton loads and atomic
adds) and ``reference_run`` here, the kernel's specification (a ``lax.fori_loop`` over the
same step with the table as an array). ``init_carry`` builds the carry both start from.
``block_step`` takes the env params either from the spec (constants) or as a traced vector
(``env_vector``), and can report finished episodes to a ``record`` callback: the fused Trainer
(``fused.trainer``) uses both.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.fused.spec import (
    STREAM_EXPLORE,
    STREAM_RANDOM_ACTION,
    STREAM_RESET,
    STREAM_TIE,
    FusedCarry,
    FusedSpec,
    hash_uniform,
)


def active_tiles(spec: FusedSpec, obs):
    """Active tiles int32[B, T] of obs (tuple of n_dims float32[B]), as TileCoder.active_tiles."""
    return spec.coder().group_tiles(list(obs))


def row_index(spec: FusedSpec, seed, tiles):
    """Flat indices int32[B, T, A_pad] of every action of every tile, and the valid mask."""
    A, Ap = spec.n_actions, spec.padded_actions
    a = jax.lax.broadcasted_iota(jnp.int32, tiles.shape + (Ap,), 2)
    base = (seed[:, None] * spec.n_features + tiles) * A
    return base[:, :, None] + jnp.minimum(a, A - 1), a < A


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
)  # MountainCarParams fields in FusedSpec.env order (the env vector of ``env_vector``)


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


def greedy(spec, q, key, counter, valid):
    """argmax over the valid actions of q [B, A_pad], ties broken by hashed noise."""
    Ap = spec.padded_actions
    q = jnp.where(valid, q, -jnp.inf)
    a_idx = jax.lax.broadcasted_iota(jnp.int32, q.shape, 1)
    noise = jnp.zeros(q.shape, jnp.float32)
    for a in range(Ap):  # one stream per action
        noise = jnp.where(a_idx == a, hash_uniform(key, counter, STREAM_TIE + a)[:, None], noise)
    best = jnp.max(q, axis=1, keepdims=True)
    score = jnp.where((q == best) & valid, noise, -1.0)
    top = jnp.max(score, axis=1, keepdims=True)
    return jnp.min(jnp.where(score == top, a_idx, Ap), axis=1)  # first index of the maximum


class Block(NamedTuple):
    """A block of seeds' state inside one program: ``FusedCarry`` less the table and the counter."""

    position: tuple
    velocity: tuple
    time: jax.Array
    q: jax.Array
    tiles: jax.Array
    key: jax.Array
    ep_return: jax.Array
    n_episodes: jax.Array
    return_sum: jax.Array


def block_step(spec: FusedSpec, seed, b: Block, counter, gather, add, alpha, gamma, epsilon, envp=None, record=None):
    """One ε-greedy Q-learning step with auto-reset for a block of seeds.

    ``gather(idx, mask)`` reads the table at flat indices (0 where masked off);
    ``add(idx, values)`` adds to it. ``envp``: the env params as ``env_vector`` (default: the
    spec's constants). ``record(done, episode_return, episode_length)``, if given, is called
    with the finished episodes of this step (``done`` [B] bool masks the others). Returns the
    next ``Block``.
    """
    A, T = spec.n_actions, spec.n_tilings
    f32 = np.float32
    p = env_constants(spec, envp)
    act_iota = jax.lax.broadcasted_iota(jnp.int32, (seed.shape[0], spec.padded_actions), 1)
    valid_a = act_iota < A
    # act: epsilon-greedy on the carried Q(s)
    explore = hash_uniform(b.key, counter, STREAM_EXPLORE) < epsilon
    rand_a = jnp.minimum((hash_uniform(b.key, counter, STREAM_RANDOM_ACTION) * f32(A)).astype(jnp.int32), A - 1)
    action = jnp.where(explore, rand_a, greedy(spec, b.q, b.key, counter, valid_a))
    is_a = act_iota == action[:, None]
    # env step
    pos, vel, reward, term = env_step(spec, b.position, b.velocity, action, p)
    time = b.time + 1
    trunc = (time.astype(jnp.float32) >= p["max_steps"]) & ~term  # exact: max_steps < 2^24
    done = term | trunc
    # bootstrap on s' = the final observation (through truncation)
    tiles2 = active_tiles(spec, pos + vel)
    idx2, valid = row_index(spec, seed, tiles2)
    q2 = jnp.sum(gather(idx2, valid), axis=1)  # [B, A_pad]
    q2_max = jnp.max(jnp.where(valid_a, q2, -jnp.inf), axis=1)
    q_sa = jnp.sum(jnp.where(is_a, b.q, 0.0), axis=1)
    delta = reward + gamma * jnp.where(term, f32(0.0), q2_max) - q_sa
    inc = (alpha * f32(1.0 / T)) * delta
    # Curran et al. 2016 eq. 2 on the T active tiles of (s, a)
    add(
        (seed[:, None] * spec.n_features + b.tiles) * A + action[:, None], jnp.broadcast_to(inc[:, None], b.tiles.shape)
    )
    shared = jnp.sum((tiles2 == b.tiles).astype(jnp.float32), axis=1)  # tilings where s' and s share a tile
    q_next = q2 + jnp.where(is_a, (inc * shared)[:, None], 0.0)
    # auto-reset: the start state's tiles and Q (gathered only for the seeds that reset)
    start_pos, start_vel = start_state(spec, b.key, counter, p)
    pos = tuple(jnp.where(done, s, x) for s, x in zip(start_pos, pos))
    vel = tuple(jnp.where(done, s, v) for s, v in zip(start_vel, vel))
    tiles_r = active_tiles(spec, pos + vel)
    idx_r, _ = row_index(spec, seed, tiles_r)
    q_r = jnp.sum(gather(idx_r, valid & done[:, None, None]), axis=1)
    ep_return = b.ep_return + reward
    if record is not None:
        record(done, ep_return, time)
    return Block(
        position=pos,
        velocity=vel,
        time=jnp.where(done, 0, time),
        q=jnp.where(done[:, None], q_r, q_next),
        tiles=jnp.where(done[:, None], tiles_r, tiles2),
        key=b.key,
        ep_return=jnp.where(done, f32(0.0), ep_return),
        n_episodes=b.n_episodes + done.astype(jnp.int32),
        return_sum=b.return_sum + jnp.where(done, ep_return, f32(0.0)),
    )


def hparams_f32(hparams):
    return (
        jnp.asarray(hparams["alpha"], jnp.float32),
        jnp.asarray(hparams["gamma"], jnp.float32),
        jnp.asarray(hparams["epsilon"], jnp.float32),
    )


def block_of(carry: FusedCarry) -> Block:
    return Block(
        carry.position,
        carry.velocity,
        carry.time,
        carry.q,
        carry.tiles,
        carry.key,
        carry.ep_return,
        carry.n_episodes,
        carry.return_sum,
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


def reference_run(spec: FusedSpec, carry: FusedCarry, hparams) -> FusedCarry:
    """``spec.steps`` steps of every seed in plain JAX (the kernel's specification)."""
    alpha, gamma, epsilon = hparams_f32(hparams)
    seed = jnp.arange(spec.n_seeds, dtype=jnp.int32)

    def body(i, c):
        w, b = c
        box = [w]
        gather = lambda idx, m: jnp.where(m, box[0][idx], 0.0)

        def add(idx, v):
            box[0] = box[0].at[idx].add(v)

        b = block_step(spec, seed, b, carry.counter + i.astype(jnp.uint32), gather, add, alpha, gamma, epsilon)
        return box[0], b

    w, b = jax.lax.fori_loop(0, spec.steps, body, (carry.weights.reshape(-1), block_of(carry)))
    return FusedCarry(w.reshape(carry.weights.shape), *b, counter=carry.counter + jnp.uint32(spec.steps))
