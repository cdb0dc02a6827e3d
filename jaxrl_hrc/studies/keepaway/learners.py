"""Keeper learners (``play.Learner``): the benchmarks, CMAC-QL, VQQL's and 2SRL's Q tables,
and the random-play recorder that gathers VQQL's and 2SRL's experience (García et al. §7).

The value-based learners share one form (``linear_q``): per keeper k and action a, Q(s, a)
is the sum of ``table[k, i, a]`` over a set of K active rows i = φ_a(s) ([A, K] indices):

- CMAC-QL (§7.3): φ_a(s) = the 13 x 32 active tiles of single-dimensional tilings, the
  same for every action (a separate value function per action: its own column); the
  step is α / 416 per tile, as the keepaway framework's ``LinearSarsaAgent::updateWeights``
  divides α by the number of active tiles;
- VQQL (§7.2): φ_a(s) = [the nearest of 64 centroids], one table row per cell;
- 2SRL (§5.2, §7.4): φ_a(s) = [the leaf of action a's tree], one discretisation per action.

The update is eq. 1, Q(s,a) += α [r + γ max_a' Q(s',a') - Q(s,a)] (``qlearning.td_error``),
with no bootstrap at the episode's end; actions are ε-greedy with random ties
(``qlearning.epsilon_greedy``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.keepaway import features, policies
from jaxrl_hrc.algos.qlearning import epsilon_greedy, td_error
from jaxrl_hrc.approx.tile_coding import TileCoder1D
from jaxrl_hrc.approx.vq import quantize
from jaxrl_hrc.studies.keepaway.play import Learner

BENCHMARKS = ("random", "always_hold", "hand_coded")


def benchmark(name: str, n_keepers: int, params=None) -> Learner:
    """The framework's fixed keepers (``HandCodedAgent``): no parameters, no learning."""
    if name not in BENCHMARKS:
        raise ValueError(f"benchmark: {name!r} is not one of {', '.join(BENCHMARKS)}")
    if name == "hand_coded":
        pol = lambda key, obs: policies.hand_coded(key, obs, n_keepers, params)
    elif name == "random":
        pol = lambda key, obs: policies.random_policy(key, obs, n_keepers)
    else:
        pol = lambda key, obs: policies.always_hold(key, obs, n_keepers)
    return Learner(name, lambda lp, k, key, obs, last, explore: pol(key, obs), lambda lp, *a: lp)


def linear_q(name: str, phi, alpha, gamma, anneal, step_scale: float = 1.0) -> Learner:
    """Q over table rows: ``phi(lp, k, obs) -> int32[A, K]``; ``lp["q"]`` is [N, rows, A].

    The step on each active row is ``alpha * step_scale`` (``1 / K`` for tile coding).
    """

    def q_of(lp, k, obs):
        idx = phi(lp, k, obs)  # [A, K]
        cols = jnp.arange(idx.shape[0])[:, None]
        return jnp.sum(lp["q"][k][idx, cols], axis=-1), idx

    def act(lp, k, key, obs, last, explore):
        q, _ = q_of(lp, k, obs)
        return epsilon_greedy(key, q, explore)

    def learn(lp, k, s, a, r, s2, terminal, mask):
        q_s, idx = q_of(lp, k, s)
        q_s2, _ = q_of(lp, k, s2)
        discount = jnp.where(terminal, 0.0, gamma)
        delta = td_error(q_s, a, r, discount, q_s2)
        step = jnp.where(mask, alpha * step_scale * delta, 0.0).astype(lp["q"].dtype)
        return {**lp, "q": lp["q"].at[k, idx[a], a].add(step)}

    return Learner(name, act, learn, anneal)


# ------------------------------------------------------------------------------ CMAC-QL
def cmac_coder(n_keepers, n_takers, length, width, n_tilings, tiles_center, tiles_dist, tiles_angle):
    """García et al.'s Table 5 tilings: per variable ``n_tilings`` 1-D tilings over its interval.

    Tiles per tiling: ``tiles_center`` (6) for distances to the centre, ``tiles_dist`` (11)
    for the other distances, ``tiles_angle`` (18) for the angles, i.e. widths of about 3 m and
    exactly 10 degrees over Table 5's intervals [0, 17.67], [0, 35.35] and [0, 180].
    """
    n, m = n_keepers, n_takers
    low, high = features.feature_bounds(n, m, length, width)
    tiles = [tiles_center] * (n + m) + [tiles_dist] * (2 * n - 2 + m) + [tiles_angle] * (n - 1)
    return TileCoder1D(low, high, tiles, n_tilings)


def cmac(coder, n_actions: int, alpha, gamma, anneal) -> Learner:
    k_active = coder.n_active
    phi = lambda lp, k, obs: jnp.broadcast_to(coder.active_tiles(obs), (n_actions, k_active))
    return linear_q("cmac", phi, alpha, gamma, anneal, 1.0 / k_active)


def cmac_init(coder, n_keepers: int, n_actions: int, dtype=jnp.float32):
    """Zero weights [N, n_features, A] (the framework starts every weight at 0)."""
    return {"q": jnp.zeros((n_keepers, coder.n_features, n_actions), dtype)}


# --------------------------------------------------------------------------------- VQQL
def vqql(alpha, gamma, anneal) -> Learner:
    """Cells = nearest centroid of the standardised state (``lp``: centroids, mean, std, q)."""

    def phi(lp, k, obs):
        x = (obs - lp["mean"][k]) / lp["std"][k]
        cell = quantize(lp["centroids"][k], x)
        return jnp.broadcast_to(cell, (lp["q"].shape[-1], 1))

    return linear_q("vqql", phi, alpha, gamma, anneal)


# --------------------------------------------------------------------------------- 2SRL
def leaf_of(lo, hi, obs):
    """Index of the leaf box containing ``obs``: ``lo``/``hi`` [L, F] with lo < x <= hi.

    A tree's leaves partition the space into such boxes (``trees.leaf_boxes``); padded
    leaves have an empty box. One vectorised test instead of a walk down the tree.
    """
    inside = jnp.all((obs > lo) & (obs <= hi), axis=-1)
    return jnp.argmax(inside).astype(jnp.int32)


def srl2(name: str, alpha, gamma, anneal) -> Learner:
    """MDQL over the leaves of one tree per action (``lp``: lo, hi [N, A, L, F], q [N, L, A])."""

    def phi(lp, k, obs):
        leaves = jax.vmap(lambda lo, hi: leaf_of(lo, hi, obs))(lp["lo"][k], lp["hi"][k])
        return leaves[:, None]

    return linear_q(name, phi, alpha, gamma, anneal)


# -------------------------------------------------------------------------- recording
def recorder(n_keepers: int) -> Learner:
    """Random keepers that store each keeper's tuples <s, a, r, s', terminal> (Table 1 step 1).

    ``lp``: s, s2 [N, B, F], a int32[N, B], r, terminal [N, B], n int32[N] (tuples stored;
    the buffer stops filling at B).
    """

    def act(lp, k, key, obs, last, explore):
        return policies.random_policy(key, obs, n_keepers)

    def learn(lp, k, s, a, r, s2, terminal, mask):
        cap = lp["a"].shape[1]
        i = jnp.minimum(lp["n"][k], cap - 1)
        ok = mask & (lp["n"][k] < cap)
        put = lambda arr, v: arr.at[k, i].set(jnp.where(ok, v, arr[k, i]))
        return {
            "s": put(lp["s"], s),
            "s2": put(lp["s2"], s2),
            "a": put(lp["a"], a),
            "r": put(lp["r"], r),
            "terminal": put(lp["terminal"], terminal),
            "n": lp["n"].at[k].add(ok.astype(jnp.int32)),
        }

    return Learner("random", act, learn)


def recorder_init(n_keepers: int, n_features: int, capacity: int, dtype=jnp.float32):
    z = lambda *shape: jnp.zeros(shape, dtype)
    return {
        "s": z(n_keepers, capacity, n_features),
        "s2": z(n_keepers, capacity, n_features),
        "a": jnp.zeros((n_keepers, capacity), jnp.int32),
        "r": z(n_keepers, capacity),
        "terminal": jnp.zeros((n_keepers, capacity), bool),
        "n": jnp.zeros((n_keepers,), jnp.int32),
    }


def tuples_of(buf, run: int, keeper: int) -> dict:
    """The stored tuples of one run's keeper as NumPy arrays (host side)."""
    n = int(buf["n"][run, keeper])
    return {k: np.asarray(v[run, keeper, :n]) for k, v in buf.items() if k != "n"}
