"""Keepers that learn independently, one server cycle at a time, vmapped over games (García et al. §7.1).

A ``Learner`` is the keepaway framework's ``SMDPAgent`` (``startEpisode`` / ``step`` /
``endEpisode``) written as pure functions over the stacked parameters of all N keepers of a
game (leading axis N: keeper i of the game learns only in row i):

- ``act(params, k, key, obs, last_action, explore) -> action``: keeper ``k`` (traced) has
  the ball and chooses; ``explore`` is the ε-greedy exploration probability;
- ``learn(params, k, s, a, r, s2, terminal, mask) -> params``: keeper ``k``'s update for its
  previous decision (s, a), reward r (seconds since that decision), next decision state s2,
  done only where ``mask`` (no-op elsewhere, so it can run every cycle inside ``vmap``).

The game loop (``game_cycle``) gives a keeper its reward when it decides again
(``step``: learn on the last decision, then act) and every keeper that decided in the
episode its last reward when the episode ends (``endEpisode``: a terminal update, no
bootstrap). Rewards are the time since that keeper's own last decision (§7.1,
r_i = t_i - t_{i-1}), in seconds (cycles x 0.1 s: with γ = 1 and zero-initialised values a
constant reward scale changes no choice). Exploration follows §7.1: the probability of a
greedy action rises from 0 by ``anneal`` (0.0001) per episode the learner has seen.

Every game of a batch simulates every cycle (a new episode starts in the cycle after one
ends), so a batch advances in lockstep; ``make_chunk`` runs several variants (each its own
learner over its own runs) in one program, so the soccer-server cycle, the costly part, is
one vmapped computation over all of their games. An episode's duration is the time from its
start (placement, ``KeepawayRef::resetField``) to its end.

§7 trains each run's keepers in one game (``per_run`` = 1). With ``per_run`` > 1 a run's
learners are fed by that many games at once (``shared``): each game's update is computed
from the same parameters and the changes are added up, the episode count for exploration is
the run's total, and training time is the play of all its games; a departure from §7 that
buys learning hours per wall-clock second.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp
from flax import struct


class Learner(NamedTuple):
    """Pure-function SMDP agent over the stacked parameters of a game's N keepers."""

    name: str
    act: Callable
    learn: Callable
    anneal: float = 0.0  # greedy probability gained per episode; 0 = ``explore`` is always 0


@struct.dataclass
class Game:
    s: object  # KeepawayState
    obs: jax.Array  # [N, F] each keeper's last decision state
    act: jax.Array  # int32[N] its last action, -1 before its first decision of the episode
    episodes: jax.Array  # int32, finished episodes
    cycles: jax.Array  # int32, cycles simulated (training time)


def new_game(env, params, key, episodes=0) -> Game:
    s = env.initial_state(key, params)
    n, f = env.n_keepers, env.n_features
    return Game(
        s,
        jnp.zeros((n, f), s.pos.dtype),
        jnp.full((n,), -1, jnp.int32),
        jnp.asarray(episodes, jnp.int32),
        jnp.zeros((), jnp.int32),
    )


class Decision(NamedTuple):
    holder: jax.Array  # int32, the keeper closest to the ball
    has: jax.Array  # bool, within its kickable distance
    decide: jax.Array  # bool, it chooses a macro-action this cycle
    obs: jax.Array  # [F] its Table 4 state
    reward: jax.Array  # seconds since its last decision


def pending(env, params, g: Game) -> Decision:
    """Who has the ball and whether that keeper decides this cycle (no learning)."""
    s = g.s
    h, has = env.holder(s, params)
    decide = has & ~env.follows_through(s, h, has)
    obs = env.observe(s.replace(decider=h), params)
    reward = ((s.cycle - s.last_decision[h]) * params.seconds_per_cycle).astype(obs.dtype)
    return Decision(h, has, decide, obs, reward)


def choose(learner: Learner, lp, g: Game, d: Decision, key, episodes=None):
    """``step``/``startEpisode`` of the deciding keeper: (params, action to execute).

    ``episodes``: the episodes the learner has seen (default the game's own)."""
    h = d.holder
    started = g.act[h] >= 0
    lp = learner.learn(lp, h, g.obs[h], jnp.maximum(g.act[h], 0), d.reward, d.obs, False, d.decide & started)
    episodes = g.episodes if episodes is None else episodes
    explore = jnp.clip(1.0 - learner.anneal * episodes, 0.0, 1.0) if learner.anneal > 0 else 0.0
    a = learner.act(lp, h, key, d.obs, g.act[h], explore)
    action = jnp.where(d.decide, a, g.s.last_action[h]).astype(jnp.int32)
    return lp, action


def advance(env, params, g: Game, d: Decision, action, key):
    """One server cycle after the choice: (game, ended, terminated, duration s, end rewards [N])."""
    k_cyc, k_new = jax.random.split(key)
    s, h = g.s, d.holder
    s = s.replace(last_decision=jnp.where(d.decide, s.last_decision.at[h].set(s.cycle), s.last_decision))
    obs = jnp.where(d.decide, g.obs.at[h].set(d.obs), g.obs)
    act = jnp.where(d.decide, g.act.at[h].set(action), g.act)
    nxt = env.cycle(k_cyc, s, params, h, d.has, action)
    spc = params.seconds_per_cycle
    ended = nxt.terminal | (nxt.cycle >= params.max_cycles)
    end_r = ((nxt.cycle - s.last_decision) * spc).astype(obs.dtype)
    duration = (nxt.cycle * spc).astype(obs.dtype)
    played = Game(nxt, obs, act, g.episodes, g.cycles + 1)
    fresh = new_game(env, params, k_new, g.episodes + 1)
    fresh = fresh.replace(cycles=played.cycles)
    out = jax.tree_util.tree_map(lambda a, b: jnp.where(ended, a, b), fresh, played)
    return out, played, ended, nxt.terminal, duration, end_r


def finish(learner: Learner, lp, played: Game, terminated, end_r):
    """``endEpisode`` of every keeper that decided in the episode: a terminal update."""
    zeros = jnp.zeros_like(played.obs[0])
    for j in range(played.act.shape[0]):
        mask = terminated & (played.act[j] >= 0)
        lp = learner.learn(lp, j, played.obs[j], jnp.maximum(played.act[j], 0), end_r[j], zeros, True, mask)
    return lp


def game_cycle(env, params, learner: Learner, key, g: Game, lp):
    """One cycle of one game with its learner: (game, params, ended, duration s)."""
    k_act, k_adv = jax.random.split(key)
    d = pending(env, params, g)
    lp, action = choose(learner, lp, g, d, k_act)
    g, played, ended, terminated, duration, end_r = advance(env, params, g, d, action, k_adv)
    return g, finish(learner, lp, played, terminated, end_r), ended, duration


def _slices(layout):
    start, out = 0, []
    for runs, per_run in layout:
        out.append(slice(start, start + runs * per_run))
        start += runs * per_run
    return out


MERGES = ("mean", "sum")


def shared(fn, lp, per_run: int, *xs, merge: str = "sum"):
    """``vmap`` of ``fn(lp, *x) -> (lp, *outs)`` over runs, each run's ``lp`` serving its
    ``per_run`` consecutive games of ``xs``, every game's update computed from the same
    parameters (parallel actors feeding one learner). ``merge`` combines them per entry:

    - ``sum``: the changes added up, as if the games' decisions had come one after another
      in a single game (exact for small steps); a table row that k games update in the
      same cycle moves k α of the way (at 8 games per run at most α = 1);
    - ``mean``: the mean change of the games that changed that entry, at most one step
      α per row and cycle (a mini-batch step; slower per hour of play on shared rows).

    Entries a game did not change add nothing (so constants such as infinite box bounds
    stay exact). per_run = 1 is a plain vmap (§7's single game) under either rule."""
    if merge not in MERGES:
        raise ValueError(f"merge {merge!r}: allowed {', '.join(MERGES)}")
    if per_run == 1:
        return jax.vmap(fn)(lp, *xs)
    split = lambda x: x.reshape((-1, per_run) + x.shape[1:])
    xs = jax.tree_util.tree_map(split, xs)
    inner = jax.vmap(fn, in_axes=(None,) + (0,) * len(xs))
    lp_g, *outs = jax.vmap(inner)(lp, *xs)

    def combine(new, old):
        # entries a game left as they were add nothing: 2SRL's leaf boxes have infinite
        # bounds, and inf - inf = NaN had sent every state to leaf 0 at 2+ games per run
        moved = new != old[:, None]
        total = jnp.sum(jnp.where(moved, new - old[:, None], 0), axis=1)
        if merge == "sum":
            return old + total
        n = jnp.sum(moved, axis=1)
        return old + total / jnp.maximum(n, 1).astype(total.dtype)

    lp = jax.tree_util.tree_map(combine, lp_g, lp)
    merge_out = lambda x: x.reshape((-1,) + x.shape[2:])
    return (lp, *jax.tree_util.tree_map(merge_out, outs))


def run_episodes(episodes, per_run: int):
    """Each game's run total of finished episodes (the learner's count), per game [R * per_run]."""
    return jnp.repeat(episodes.reshape(-1, per_run).sum(1), per_run)


def lockstep_cycle(env, params, learners, layout, key, games: Game, lps, merge: str = "sum"):
    """One cycle of every game. ``layout[v] = (runs, per_run)``: variant v owns the next
    runs x per_run games of ``games`` and ``lps[v]`` (stacked over its runs); ``merge``:
    how a run's games' updates combine (``shared``).
    Returns (games, lps, ended, duration)."""
    total = sum(r * g for r, g in layout)
    k_act, k_adv = jax.random.split(key)
    ka, kd = jax.random.split(k_act, total), jax.random.split(k_adv, total)
    d = jax.vmap(lambda g: pending(env, params, g))(games)
    take = lambda tree, sl: jax.tree_util.tree_map(lambda x: x[sl], tree)
    new_lps, actions = [], []
    for learner, lp, sl, (_, per) in zip(learners, lps, _slices(layout), layout):
        g = take(games, sl)
        eps = run_episodes(g.episodes, per)
        fn = lambda p, gg, dd, k, e, L=learner: choose(L, p, gg, dd, k, e)
        lp, a = shared(fn, lp, per, g, take(d, sl), ka[sl], eps, merge=merge)
        new_lps.append(lp)
        actions.append(a)
    step = jax.vmap(lambda g, dd, a, k: advance(env, params, g, dd, a, k))
    games, played, ended, terminated, duration, end_r = step(games, d, jnp.concatenate(actions), kd)
    out = []
    for learner, lp, sl, (_, per) in zip(learners, new_lps, _slices(layout), layout):
        fn = lambda p, pl, t, r, L=learner: (finish(L, p, pl, t, r),)
        fin = lambda *args, fn=fn, per=per: shared(fn, *args[:1], per, *args[1:], merge=merge)[0]
        args = (lp, take(played, sl), terminated[sl], end_r[sl])
        # episodes end in few cycles: a real branch (its predicate is outside the vmap) skips
        # the terminal updates in the others
        out.append(jax.lax.cond(jnp.any(terminated[sl]), fin, lambda p, *_: p, *args))
    return games, tuple(out), ended, duration


def make_chunk(env, params, learners, layout, n_cycles: int, merge: str = "sum"):
    """jit(key, games, lps) -> (games, lps, summed episode durations [G], episodes ended [G])
    over ``n_cycles`` lockstep cycles (one point of a learning curve); G = all games."""
    learners, layout = tuple(learners), tuple((int(r), int(g)) for r, g in layout)

    def body(carry, key):
        games, lps, dsum, cnt = carry
        games, lps, ended, duration = lockstep_cycle(env, params, learners, layout, key, games, lps, merge)
        return (games, lps, dsum + jnp.where(ended, duration, 0.0), cnt + ended), None

    @jax.jit
    def chunk(key, games, lps):
        total = sum(r * g for r, g in layout)
        zeros = jnp.zeros((total,), games.obs.dtype)
        init = (games, lps, zeros, jnp.zeros((total,), jnp.int32))
        (games, lps, dsum, cnt), _ = jax.lax.scan(body, init, jax.random.split(key, n_cycles))
        return games, lps, dsum, cnt

    return chunk


def new_games(env, params, key, n: int, episodes=None) -> Game:
    """``n`` fresh games stacked (``episodes``: int32[n] already played, e.g. in a first phase)."""
    episodes = jnp.zeros((n,), jnp.int32) if episodes is None else jnp.asarray(episodes, jnp.int32)
    return jax.vmap(lambda k, e: new_game(env, params, k, e))(jax.random.split(key, n), episodes)
