"""The fused step's choices on [block] vectors: ε-greedy with hashed tie-breaks, the first-index
argmax, and IDRRL's transfer rule (``jaxrl_hrc.algos.fused.program.block_step`` calls them).

The same rules as the XLA program's (``qlearning.epsilon_greedy``, ``idrrl.transfer_step``) with
the counter-based random numbers of ``fused.spec.hash_uniform``; ``prog`` is a
``fused.program.Program`` (its action count and transfer rule).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.fused.spec import STREAM_EXPLORE, STREAM_RANDOM_ACTION, STREAM_TIE, hash_uniform, lowbias32

f32 = np.float32


def hash_uniform_v(key, counter, stream):
    """``hash_uniform`` with an array of stream numbers (uint32, broadcast against ``key``)."""
    h = lowbias32(key ^ (stream * jnp.uint32(0x9E3779B9)))
    h = lowbias32(h ^ (counter * jnp.uint32(0x85EBCA6B)))
    return (h >> jnp.uint32(8)).astype(jnp.float32) * jnp.float32(1.0 / (1 << 24))


def first_argmax(q, valid):
    """argmax over the valid actions, ties to the first index (jnp.argmax): int32[B]."""
    q = jnp.where(valid, q, -jnp.inf)
    a_idx = jax.lax.broadcasted_iota(jnp.int32, q.shape, 1)
    best = jnp.max(q, axis=1, keepdims=True)
    return jnp.min(jnp.where(q == best, a_idx, q.shape[1]), axis=1)


def policy(prog, q, key, counter, epsilon, valid):
    """ε-greedy on ``q`` [B, A_pad]: a uniform action with probability ε, else the argmax over
    the valid actions with ties broken by hashed noise (one stream per action)."""
    A, Ap = prog.n_actions, prog.padded_actions
    a_idx = jax.lax.broadcasted_iota(jnp.int32, q.shape, 1)
    noise = hash_uniform_v(key[:, None], counter, (a_idx + STREAM_TIE).astype(jnp.uint32))
    qv = jnp.where(valid, q, -jnp.inf)
    score = jnp.where((qv == jnp.max(qv, axis=1, keepdims=True)) & valid, noise, -1.0)
    top = jnp.max(score, axis=1, keepdims=True)
    greedy = jnp.min(jnp.where(score == top, a_idx, Ap), axis=1)
    explore = hash_uniform(key, counter, STREAM_EXPLORE) < epsilon
    rand_a = jnp.minimum((hash_uniform(key, counter, STREAM_RANDOM_ACTION) * f32(A)).astype(jnp.int32), A - 1)
    return jnp.where(explore, rand_a, greedy)


def rule_step(prog, rule: tuple, unchanged, done):
    """``idrrl.transfer_step`` on [B] counters: returns (counters, unchanged fraction, advanced)."""
    threshold, patience, min_episodes, max_episodes, strict = prog.rule
    stage, episodes, streak, updates, kept = rule
    updates = updates + 1
    kept = kept + unchanged.astype(jnp.int32)
    fraction = kept.astype(jnp.float32) / updates.astype(jnp.float32)
    converged = fraction > f32(threshold) if strict else fraction >= f32(threshold)
    streak = jnp.where(done, jnp.where(converged, streak + 1, 0), streak)
    episodes = episodes + done.astype(jnp.int32)
    ready = (streak >= patience) & (episodes >= min_episodes)
    if max_episodes:
        ready = ready | (episodes >= max_episodes)
    advance = done & ready & (stage < prog.n_stages - 1)
    zero = jnp.zeros_like(stage)
    new = (
        stage + advance.astype(jnp.int32),
        jnp.where(advance, zero, episodes),
        jnp.where(advance, zero, streak),
        jnp.where(done, zero, updates),
        jnp.where(done, zero, kept),
    )
    return new, fraction, advance
