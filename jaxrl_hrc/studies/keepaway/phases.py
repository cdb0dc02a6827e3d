"""The study's phases before and during learning: random play, VQQL's codebooks and replay,
2SRL's trees, and the lockstep training of every value-based and benchmark variant.

``run_curves`` plays ``n_points`` equal stretches of training; each is one compiled chunk
(``play.make_chunk``), so the host sees a learning-curve point per chunk, can report
progress and can stop early at a wall-clock budget (the hours actually played are kept).
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.approx.vq import kmeans
from jaxrl_hrc.studies.keepaway import learners, play, trees

CYCLES_PER_HOUR = 36_000  # 100 ms server cycles


def cycles_for(hours: float, n_points: int) -> int:
    """Cycles per curve point for ``hours`` of play in ``n_points`` points (at least 1)."""
    return max(1, int(round(hours * CYCLES_PER_HOUR / n_points)))


def run_curves(
    env,
    params,
    key,
    variants,
    n_points: int,
    cycles: int,
    max_wall_s: float = 0.0,
    progress=None,
    merge="sum",
    state=None,
    on_point=None,
):
    """Train ``variants`` [(learner, lps stacked over its R runs, episodes [R], games per run)]
    in lockstep.

    Returns (lps per variant, summed durations [points, G], episodes [points, G], games,
    wall s), G the variants' games one after another (run-major); fewer points than asked if
    ``max_wall_s`` (compiles included) ran out; ``merge``: ``play.shared``'s rule. A run's
    episodes played before (a first phase) are put on its first game, so its learner's
    episode count starts there. ``state`` (a dict ``on_point`` was given) continues a cut
    run; ``on_point(state)`` is called after every point with games, lps, dsum, cnt, key.
    """
    layout = [(int(np.shape(ep)[0]), int(per)) for _, _, ep, per in variants]
    chunk = play.make_chunk(env, params, [v[0] for v in variants], layout, cycles, merge)
    if state is None:
        k_games, key = jax.random.split(key)
        eps = []
        for (runs, per), (_, _, ep, _) in zip(layout, variants):
            e = np.zeros((runs, per), np.int64)
            e[:, 0] = np.asarray(ep)
            eps.append(e.reshape(-1))
        games = play.new_games(env, params, k_games, sum(r * g for r, g in layout), np.concatenate(eps))
        lps, dsums, cnts = tuple(v[1] for v in variants), [], []
    else:
        games, lps, key = state["games"], tuple(state["lps"]), state["key"]
        dsums, cnts = list(state["dsum"]), list(state["cnt"])
    t0, first = time.perf_counter(), len(dsums)
    for p in range(first, n_points):
        if max_wall_s and p > first and time.perf_counter() - t0 > max_wall_s:
            break  # after the point that passed the budget (at least one point per call)
        key, k = jax.random.split(key)
        games, lps, dsum, cnt = chunk(k, games, lps)
        dsums.append(np.asarray(dsum))
        cnts.append(np.asarray(cnt))
        if on_point:
            on_point({"games": games, "lps": lps, "dsum": np.stack(dsums), "cnt": np.stack(cnts), "key": key})
        if progress:
            progress(f"point {p + 1}/{n_points}: {cnts[-1].sum()} episodes, {time.perf_counter() - t0:.0f} s")
    return lps, np.stack(dsums), np.stack(cnts), games, time.perf_counter() - t0


def explore(env, params, key, runs: int, hours: float, capacity: int, n_points: int, games: int = 1):
    """Random play (every keeper random), recording each keeper's tuples.

    Returns (buffer [R, ...], summed durations [points, R], episodes [points, R], episodes
    per run [R], hours of play per point). With ``games`` > 1 each run's ``hours`` are played
    by that many independent games of ``hours / games`` each, their tuples put together: the
    same data as one long game (random keepers do not learn) in fewer sequential cycles.
    """
    rec = learners.recorder(env.n_keepers)
    cap = -(-capacity // games)  # per game
    buf0 = learners.recorder_init(env.n_keepers, env.n_features, cap)
    buf = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (runs * games,) + x.shape), buf0)
    cycles = cycles_for(hours / games, n_points)
    layout = [(rec, buf, np.zeros(runs * games), 1)]
    (buf,), dsum, cnt, g, _ = run_curves(env, params, key, layout, n_points, cycles)
    by_run = lambda x: np.asarray(x).reshape(x.shape[:-1] + (runs, games)).sum(-1)
    return pool_games(buf, runs, games), by_run(dsum), by_run(cnt), by_run(g.episodes), cycles * games / CYCLES_PER_HOUR


def pool_games(buf, runs: int, games: int):
    """[R * g, N, C, ...] buffers of g games per run -> [R, N, g * C, ...], each keeper's stored
    tuples first (game after game) and ``n`` their total."""
    buf = jax.tree_util.tree_map(np.asarray, buf)
    if games == 1:
        return buf
    n = buf["n"].reshape(runs, games, -1)  # [R, g, N]
    out = {
        k: np.zeros((runs, v.shape[1], games * v.shape[2]) + v.shape[3:], v.dtype) for k, v in buf.items() if k != "n"
    }
    for r in range(runs):
        for k in range(n.shape[2]):
            for name, arr in out.items():
                parts = [buf[name][r * games + j, k, : n[r, j, k]] for j in range(games)]
                got = np.concatenate(parts)
                arr[r, k, : len(got)] = got
    return {**out, "n": n.sum(1).astype(np.int32)}


def vqql_params(key, buf, n_centroids: int, n_actions: int, iters: int):
    """Per run and keeper: standardisation and a GLA codebook of its random-play states, zero Q.

    Every keeper is fitted on the same number of tuples (the fewest any keeper stored, in
    collection order), so one compiled k-means serves all of them.
    """
    n_min = int(np.min(np.asarray(buf["n"])))
    if n_min < n_centroids:
        raise ValueError(f"vqql: a keeper stored {n_min} tuples, fewer than n_centroids={n_centroids}")
    x = buf["s"][:, :, :n_min]  # [R, N, M, F]
    mean = jnp.mean(x, axis=2)
    std = jnp.maximum(jnp.std(x, axis=2), 1e-6)
    z = (x - mean[:, :, None]) / std[:, :, None]
    r, n = z.shape[:2]
    keys = jax.random.split(key, r * n).reshape(r, n, -1)
    fit = jax.jit(jax.vmap(jax.vmap(lambda k, d: kmeans(k, d, n_centroids, iters).centroids)))
    q = jnp.zeros((r, n, n_centroids, n_actions), x.dtype)
    return {"centroids": fit(keys, z), "mean": mean, "std": std, "q": q}


def replay(learner, lps, buf):
    """One Q-learning pass over every keeper's stored tuples in collection order (Table 1 step 4)."""
    cap = buf["a"].shape[-1]

    def one_run(lp, b):
        def body(lp, i):
            for k in range(b["a"].shape[0]):
                mask = i < b["n"][k]
                lp = learner.learn(
                    lp, k, b["s"][k, i], b["a"][k, i], b["r"][k, i], b["s2"][k, i], b["terminal"][k, i], mask
                )
            return lp, None

        return jax.lax.scan(body, lp, jnp.arange(cap))[0]

    return jax.jit(jax.vmap(one_run))(lps, buf)


def srl2_params(buf, kind: str, n_actions: int, cfg: dict, gamma: float, progress=None):
    """ISQL trees per run and keeper (host, scikit-learn) as stacked leaf boxes and Q tables."""
    runs, n_keepers, _, f = np.shape(buf["s"])
    opts = dict(
        n_classes=cfg["n_classes"], min_samples_leaf=cfg["min_samples_leaf"], max_leaf_nodes=cfg["max_leaf_nodes"]
    )
    fitted = []
    for r in range(runs):
        t = [learners.tuples_of(buf, r, k) for k in range(n_keepers)]
        fitted.append([trees.isql(x, n_actions, kind, cfg["iters"], cfg["alpha"], gamma, **opts) for x in t])
        if progress:
            progress(f"srl2_{kind}: run {r + 1}/{runs} trees fitted")
    leaves = np.asarray([[[len(m.values) for m in models] for models in per] for per in fitted])
    width = int(leaves.max())  # tables padded to the largest tree, not to max_leaf_nodes: less to test
    out = {"lo": [], "hi": [], "q": []}
    for per in fitted:
        arrays = [trees.table_arrays(models, width, f) for models in per]
        for name, i in (("lo", 0), ("hi", 1), ("q", 2)):
            out[name].append(np.stack([a[i] for a in arrays]))
    lp = {k: jnp.asarray(np.stack(v), jnp.float32) for k, v in out.items()}
    return lp, leaves
