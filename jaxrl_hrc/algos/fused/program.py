"""One fused learner step for a block of seeds, generic over the env and the learner.

``Program`` fixes a fused run: the env's lanes (``fused.envs``), the stages (one tile coder
each, over the observation or over its projection P·(x − μ)/σ onto a PCA hyperplane), the
table layout and the episode log. Q-learning is one stage over the observation; DRRL one
stage over a projection; IDRRL (Curran et al. 2016 §3.1-3.2) stages d = 1 … n-1 and the full
state, with Q(s, a) = Σ_{k<c} [Q_k(χ_k(s), a) + shift] + Q_c(χ_c(s), a) for the current stage c
(``jaxrl_hrc.algos.drrl.idrrl.staged_q``'s sum) and the transfer rule of
``idrrl.transfer_step`` on per-seed counters.

``block_step`` is the body of both programs of ``fused.launch``: the Pallas kernel (table
reads and adds as masked Triton loads and atomic adds, log rows as masked stores) and the
plain-JAX reference (the same step on arrays), which the kernel equals in interpret mode.
It differs from ``idrrl.reuse_step`` in its random numbers (``fused.spec.hash_uniform``) and in
carrying Q(s, ·) instead of re-reading it: Q(s_{t+1}, ·) is the Q(s', ·) read at step t plus the
update's effect (inc × tilings where s' and s share a tile, on a_t; only the current stage
learns), re-read after a reset (the start state, and the stage that may have just moved on: a
stage only ends with an episode).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.fused.choice import first_argmax, policy, rule_step
from jaxrl_hrc.approx.tile_coding import TileCoder

f32 = np.float32


@dataclass(frozen=True)
class Stage:
    """One stage's tile coder, its first row in the flat table and its projection
    (``components``: d rows of n floats; None: the observation itself)."""

    coder: TileCoder
    offset: int
    components: tuple | None = None


@dataclass(frozen=True)
class Program:
    """Static layout of a fused run (hashable). ``rule``: the transfer rule's
    (threshold, patience, min_episodes, max_episodes, strict); ``staged``: IDRRL/DRRL's counters
    and log columns (stage, unchanged fraction) and the stage switch records;
    ``terminal_bootstrap``: bootstrap through ``terminated`` too (qlearning's static option)."""

    env: Any  # a lanes adapter of fused.envs
    stages: tuple
    n_features: int
    steps: int  # env steps per launch
    cap: int  # rows of the episode log per seed
    staged: bool = False
    rule: tuple = (1.0, 1, 1, 0, False)
    terminal_bootstrap: bool = False
    budget: int = 0  # qlearning's episode_budget: a seed stops after this many episodes (0: never)
    shaping: float = 0.0  # idrrl's reuse_shaping (0: off)
    mean: tuple = ()  # the PCA's μ and σ (n floats each) where a stage projects
    scale: tuple = ()
    n_seeds: int = 1
    block: int = 1
    num_warps: int = 1
    # work in branches (``lax.cond``): the reset's reads only when a seed of the block ended
    # (``_reset_when_done``), a stage's tile indices and reads only when a seed of the block is at or
    # past it (``read_stages``); JAXRL_HRC_FUSED_BRANCHES=0 computes them at every step, masked
    # (the same results)
    branches: bool = field(default_factory=lambda: os.environ.get("JAXRL_HRC_FUSED_BRANCHES", "1") != "0")

    @property
    def n_actions(self) -> int:
        return self.env.n_actions

    @property
    def padded_actions(self) -> int:
        return 1 << (self.n_actions - 1).bit_length()

    @property
    def n_tilings(self) -> int:
        return self.stages[0].coder.n_tilings

    @property
    def tile_width(self) -> int:
        """Lanes of the tiling axis: T padded to a power of two (Triton shapes; lanes >= T masked)."""
        return 1 << (self.n_tilings - 1).bit_length()

    @property
    def n_stages(self) -> int:
        return len(self.stages)

    @property
    def n_logs(self) -> int:
        """Log arrays: return, length, end step (+ stage, unchanged fraction; + the switch
        step and episode of each stage change when there are several stages)."""
        return 3 + (2 if self.staged else 0) + (2 if self.staged and self.n_stages > 1 else 0)


N_RULE = 5  # stage, stage_episodes, streak, ep_updates, ep_unchanged (idrrl._TRANSFER_FIELDS)


class Lanes(NamedTuple):
    """A block of seeds' state: [B] vectors, Q(s, ·) [B, A_pad] and the current stage's tiles [B, T]."""

    env: tuple
    time: jax.Array
    key: jax.Array
    ep_return: jax.Array
    n_episodes: jax.Array
    return_sum: jax.Array
    rule: tuple  # N_RULE int32 vectors when staged (+ the frozen stages' majority action with shaping), else ()
    q: jax.Array
    tiles: jax.Array

    def vectors(self) -> list:
        return [*self.env, self.time, self.key, self.ep_return, self.n_episodes, self.return_sum, *self.rule]


def n_vectors(prog: Program) -> int:
    return prog.env.n_state + 5 + (N_RULE + bool(prog.shaping) if prog.staged else 0)


def lanes_of(prog: Program, v, q, tiles) -> Lanes:
    """``Lanes`` from its ``vectors()`` list and q, tiles."""
    n = prog.env.n_state
    return Lanes(tuple(v[:n]), *v[n : n + 5], tuple(v[n + 5 :]), q, tiles)


class Memory(NamedTuple):
    """The table and the logs: ``gather(idx, mask)``, ``add(idx, values, mask)`` (mask None: all),
    ``put(i, idx, values, mask)``."""

    gather: Any
    add: Any
    put: Any


def stage_rows(prog: Program, cols) -> list:
    """Every stage's active rows int32[B, T] (flat-table rows) of the observation ``cols``."""
    z = _standardized(prog, cols)
    return [_rows_of(prog, st, cols, z) for st in prog.stages]


def _standardized(prog: Program, cols):
    """(x − μ)/σ, shared by the projected stages (None when no stage projects)."""
    if all(st.components is None for st in prog.stages):
        return None
    return [(c - f32(m)) / f32(s) for c, m, s in zip(cols, prog.mean, prog.scale)]


def _rows_of(prog: Program, st: Stage, cols, z):
    """One stage's active rows int32[B, T] of ``cols`` (``z``: the standardized observation)."""
    x = cols if st.components is None else [_dot(z, row) for row in st.components]
    rows = st.coder.group_tiles(x, width=prog.tile_width) + np.int32(st.offset)
    real = tile_lanes(prog, rows.shape)
    return rows if real is None else jnp.where(real, rows, np.int32(st.offset))  # padding: in range


def tile_lanes(prog: Program, shape):
    """bool[shape] (tiling axis last): the lanes that are tilings, or None when all are."""
    if prog.tile_width == prog.n_tilings:
        return None
    return jax.lax.broadcasted_iota(jnp.int32, shape, len(shape) - 1) < prog.n_tilings


def _dot(z, row):
    """Σ_j z_j w_j, left to right (a [B] vector; ``row``: n floats)."""
    acc = z[0] * f32(row[0])
    for zj, w in zip(z[1:], row[1:]):
        acc = acc + zj * f32(w)
    return acc


def row_index(prog: Program, seed, rows):
    """Flat indices int32[B, T, A_pad] of every action of ``rows`` and the valid-action mask."""
    A, Ap = prog.n_actions, prog.padded_actions
    a = jax.lax.broadcasted_iota(jnp.int32, rows.shape + (Ap,), 2)
    base = (seed[:, None] * prog.n_features + rows) * A
    valid = a < A
    real = tile_lanes(prog, rows.shape)
    return base[:, :, None] + jnp.minimum(a, A - 1), valid if real is None else valid & real[:, :, None]


def staged_values(prog: Program, seed, rows, stage, shift, gather, only=None):
    """Q(s, ·) [B, A_pad]: Σ_{k<stage} (Q_k + shift) + Q_stage (one stage: Q_0); the rows of
    stages after ``stage`` (and of the seeds outside ``only``) are not read. Also the frozen
    stages' majority greedy action (``idrrl.majority_action``: each k < stage votes for its
    first-index argmax, ties to the lowest action) where ``prog.shaping``, else None."""
    terms = [_stage_term(prog, k, seed, r, stage, shift, gather, only) for k, r in enumerate(rows)]
    return _combine(prog, terms)


def _stage_term(prog: Program, k: int, seed, r, stage, shift, gather, only):
    """Stage ``k``'s term of ``staged_values``: (its Q [B, A_pad], + shift where frozen; its
    majority vote int32[B, A_pad] or None)."""
    idx, m = row_index(prog, seed, r)
    if prog.n_stages > 1:
        m = m & (k <= stage)[:, None, None]
    if only is not None:
        m = m & only[:, None, None]
    qk = jnp.sum(gather(idx, m), axis=1)
    vote = None
    if prog.shaping and k < prog.n_stages - 1:  # the last stage is never frozen
        a_iota = jax.lax.broadcasted_iota(jnp.int32, qk.shape, 1)
        valid = a_iota < prog.n_actions  # (a slice of m has no Triton lowering)
        vote = ((a_iota == first_argmax(qk, valid)[:, None]) & (k < stage)[:, None]).astype(jnp.int32)
    if prog.n_stages > 1:
        qk = jnp.where((k < stage)[:, None], qk + shift, qk)
    return qk, vote


def _combine(prog: Program, terms):
    """The stages' terms summed in stage order, and the majority of their votes."""
    total, votes = None, None
    for qk, vote in terms:
        total = qk if total is None else total + qk
        if vote is not None:
            votes = vote if votes is None else votes + vote
    if votes is None:
        return total, None
    a_iota = jax.lax.broadcasted_iota(jnp.int32, votes.shape, 1)
    return total, first_argmax(votes, a_iota < prog.n_actions)


def read_stages(prog: Program, seed, cols, stage, shift, gather, only=None):
    """``(rows, q, majority)`` of the observation ``cols``: ``stage_rows`` and ``staged_values``.
    With ``prog.branches`` a stage past every seed's current stage in the block is skipped in a
    branch (its rows the stage's first row, its terms zero) instead of computed and masked: the
    same values, since such a stage's rows are never read or selected and its terms are zero."""
    if not prog.branches or prog.n_stages == 1:
        rows = stage_rows(prog, cols)
        return (rows, *staged_values(prog, seed, rows, stage, shift, gather, only))
    z, hi = _standardized(prog, cols), jnp.max(stage)
    B, Ap = seed.shape[0], prog.padded_actions
    rows, terms = [], []
    for k, st in enumerate(prog.stages):

        def compute(k=k, st=st):
            r = _rows_of(prog, st, cols, z)
            return (r, *_stage_term(prog, k, seed, r, stage, shift, gather, only))

        def skip(k=k, st=st):
            vote = jnp.zeros((B, Ap), jnp.int32) if prog.shaping and k < prog.n_stages - 1 else None
            return jnp.full((B, prog.tile_width), np.int32(st.offset)), jnp.zeros((B, Ap), jnp.float32), vote

        r, qk, vote = compute() if k == 0 else jax.lax.cond(k <= hi, compute, skip)
        rows.append(r)
        terms.append((qk, vote))
    return (rows, *_combine(prog, terms))


def current_rows(rows, stage):
    """The rows of each seed's current stage: int32[B, T]."""
    out = rows[0]
    for k in range(1, len(rows)):
        out = jnp.where((stage == k)[:, None], rows[k], out)
    return out


def _shared_tiles(prog: Program, rows2, rows):
    """How many of the updated rows ``rows`` [B, T] are rows of s' (``rows2``): per tiling when
    each tiling has its own block (a tiling's tiles never meet another's), else every pair
    (``table_layout: shared``: tiles of different tilings may hash to one slot)."""
    real = tile_lanes(prog, rows.shape)
    if not any(st.coder.shared for st in prog.stages):
        same = rows2 == rows
        return jnp.sum((same if real is None else same & real).astype(jnp.float32), axis=1)
    same = rows2[:, :, None] == rows[:, None, :]
    if real is not None:
        same = same & real[:, :, None] & real[:, None, :]
    return jnp.sum(same.astype(jnp.float32), axis=(1, 2))


def _record(prog: Program, mem: Memory, seed, n_episodes, done, values) -> None:
    """Finished episodes' rows into the per-seed logs (rows past ``cap`` are counted, not stored)."""
    cap = prog.cap
    m = done & (n_episodes < cap)
    idx = seed * cap + jnp.minimum(n_episodes, cap - 1)
    for i, v in enumerate(values):
        mem.put(i, idx, v, m)


def _reset(prog: Program, seed, b: Lanes, state, done, counter, rule, shift, mem: Memory, p):
    """Auto-reset: the start state of the seeds that finished, and its rows and Q (read only for
    those seeds, with the stage that may have just moved on)."""
    start = prog.env.start(b.key, counter, p)
    state = tuple(jnp.where(done, s, x) for s, x in zip(start, state))
    stage = rule[0] if prog.staged else None
    rows, q, majority = read_stages(prog, seed, prog.env.obs(state), stage, shift, mem.gather, only=done)
    tiles = current_rows(rows, stage) if prog.n_stages > 1 else rows[0]
    return state, q, tiles, majority


def _reset_when_done(prog: Program, seed, b: Lanes, state, done, counter, rule, shift, mem: Memory, p):
    """``_reset``, in a branch (``lax.cond``: Triton's scf.if) taken only when a seed of the block
    ended (``prog.branches``): a swimmer episode ends once in 1,000 steps, so most steps skip
    the start state's tile indices (every stage's) and reads. The other branch returns what
    ``block_step`` then discards (only the done seeds take the reset's q, tiles and majority)."""
    if not prog.branches:
        return _reset(prog, seed, b, state, done, counter, rule, shift, mem, p)

    def skip():
        maj = jnp.zeros_like(b.rule[N_RULE]) if prog.shaping else None
        return tuple(state), jnp.zeros_like(b.q), b.tiles, maj

    def reset():
        out = _reset(prog, seed, b, state, done, counter, rule, shift, mem, p)
        return (tuple(out[0]),) + tuple(out[1:])

    any_done = jnp.max(done.astype(jnp.int32)) > 0  # (a max: reductions Triton lowers)
    return jax.lax.cond(any_done, reset, skip)


def _staged(prog: Program, mem: Memory, seed, b: Lanes, is_a, valid_a, inc, done, values, majority):
    """The transfer rule on the greedy action at s before and after the update
    (``idrrl.reuse_step``'s q_after), the log columns and the switch records."""
    K, stage = prog.n_stages, b.rule[0]
    q_after = b.q + jnp.where(is_a, (f32(prog.n_tilings) * inc)[:, None], 0.0)
    unchanged = first_argmax(b.q, valid_a) == first_argmax(q_after, valid_a)
    rule, fraction, advance = rule_step(prog, b.rule[:N_RULE], unchanged, done)
    values += [stage, fraction]
    if K > 1:  # the step and the episode count at which stage+1 began
        at = seed * (K - 1) + jnp.minimum(stage, K - 2)
        mem.put(5, at, values[2], advance)
        mem.put(6, at, b.n_episodes + 1, advance)
    return rule + ((majority,) if prog.shaping else ())


def block_step(prog: Program, seed, b: Lanes, counter, mem: Memory, hp, p) -> Lanes:
    """One ε-greedy step with the TD update, the transfer rule (staged), the episode log and
    auto-reset for a block of seeds ``seed`` int32[B]. ``hp``: (α, γ, ε, reuse shift);
    ``p``: the env params by name (``fused.envs.env_dict``). Returns the next ``Lanes``; a
    seed past ``prog.budget`` episodes keeps its lanes and table (qlearning's episode_budget)."""
    alpha, gamma, epsilon, shift = hp
    A, T, K = prog.n_actions, prog.n_tilings, prog.n_stages
    act_iota = jax.lax.broadcasted_iota(jnp.int32, (seed.shape[0], prog.padded_actions), 1)
    valid_a = act_iota < A
    active = b.n_episodes < prog.budget if prog.budget else None
    action = policy(prog, b.q, b.key, counter, epsilon, valid_a)
    is_a = act_iota == action[:, None]
    state, reward, term = prog.env.step(b.env, action, p)
    time = b.time + 1
    trunc = time.astype(jnp.float32) >= p["max_steps"]  # exact: max_steps < 2^24
    done = trunc if term is None else term | (trunc & ~term)
    done = done if active is None else done & active  # a frozen seed ends nothing
    stage = b.rule[0] if prog.staged else None
    # bootstrap on s' = the final observation (through truncation)
    rows2, q2, majority = read_stages(prog, seed, prog.env.obs(state), stage, shift, mem.gather)
    q2_max = jnp.max(jnp.where(valid_a, q2, -jnp.inf), axis=1)
    q_sa = jnp.sum(jnp.where(is_a, b.q, 0.0), axis=1)
    boot = q2_max if term is None or prog.terminal_bootstrap else jnp.where(term, f32(0.0), q2_max)
    target_r = reward
    if prog.shaping:  # idrrl's reuse_shaping: acting as the frozen stages' majority at s
        target_r = reward + jnp.where((action == b.rule[N_RULE]) & (stage > 0), f32(prog.shaping), f32(0.0))
    inc = (alpha * f32(1.0 / T)) * (target_r + gamma * boot - q_sa)
    # Curran et al. 2016 eq. 2 on the T active tiles of (s, a) of the current stage
    idx = (seed[:, None] * prog.n_features + b.tiles) * A + action[:, None]
    m = tile_lanes(prog, b.tiles.shape)
    m = m if active is None else (active[:, None] if m is None else m & active[:, None])
    mem.add(idx, jnp.broadcast_to(inc[:, None], b.tiles.shape), m)
    tiles2 = current_rows(rows2, stage) if K > 1 else rows2[0]
    q_next = q2 + jnp.where(is_a, (inc * _shared_tiles(prog, tiles2, b.tiles))[:, None], 0.0)
    ep_return = b.ep_return + reward
    end = jnp.broadcast_to((counter + jnp.uint32(1)).astype(jnp.int32), time.shape)
    values, rule = [ep_return, time, end], b.rule
    if prog.staged:
        rule = _staged(prog, mem, seed, b, is_a, valid_a, inc, done, values, majority)
    _record(prog, mem, seed, b.n_episodes, done, values)
    state, q_r, tiles_r, majority_r = _reset_when_done(prog, seed, b, state, done, counter, rule, shift, mem, p)
    if prog.shaping:
        rule = rule[:N_RULE] + (jnp.where(done, majority_r, majority),)
    new = Lanes(
        env=state,
        time=jnp.where(done, 0, time),
        key=b.key,
        ep_return=jnp.where(done, f32(0.0), ep_return),
        n_episodes=b.n_episodes + done.astype(jnp.int32),
        return_sum=b.return_sum + jnp.where(done, ep_return, f32(0.0)),
        rule=rule,
        q=jnp.where(done[:, None], q_r, q_next),
        tiles=jnp.where(done[:, None], tiles_r, tiles2),
    )
    if active is None:
        return new
    return jax.tree_util.tree_map(
        lambda n, o: jnp.where(active.reshape(active.shape + (1,) * (n.ndim - 1)), n, o), new, b
    )
