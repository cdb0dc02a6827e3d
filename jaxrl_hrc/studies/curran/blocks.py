"""Curran et al. 2016's plotted metric: block means of ε-greedy training returns.

Their code stores each training episode's return and writes, per run, a "moving average"
of ``num_epochs / 20`` episode blocks (``utils::moving_average`` called from
``IExperiment::output_results``), which the figures plot against episodes, mean ± error in
the mean over 20 runs (§5). ``authors_blocks`` reproduces that series exactly, including its
edge cases: the first point is episode 0 alone; the second sums episodes 0 .. B (B + 1
returns) over B; the later ones are plain means of B episodes, and the last sums the
episodes after the last full block over their count minus one (``i % B`` at the last
index). So 20 blocks of B give 21 points. ``equal_blocks`` is the clean version (equal
blocks of B episodes, plain means), which we plot beside it.

``run_blocks`` turns a results folder's ``metrics.parquet`` (one row per seed × training
episode) into both series per variant: mean and s.e. over seeds, x = the last episode of
each block (1-based: the number of episodes done).
"""

from __future__ import annotations

import numpy as np


def authors_blocks(returns, bin_size: int):
    """``utils::moving_average`` of Curran et al.'s code on one run's per-episode ``returns``.

    Returns ``(x, y)``: the 0-based index of the last episode in each point and the value.
    """
    data = np.asarray(returns, float)
    n = len(data)
    if bin_size < 1 or n == 0:
        return np.zeros(0, int), np.zeros(0)
    xs, ys, tot = [], [], 0.0
    for i, r in enumerate(data):
        tot += r
        if i == 0:
            xs.append(0)
            ys.append(tot)
        if i == n - 1:
            # the C++ divides by i % bin_size, which is 0 when the last episode closes a block
            xs.append(i)
            ys.append(tot / (i % bin_size) if i % bin_size else np.inf)
        if i % bin_size == 0 and i not in (0, n - 1):
            xs.append(i)
            ys.append(tot / bin_size)
            tot = 0.0
    return np.asarray(xs), np.asarray(ys)


def equal_blocks(returns, n_blocks: int):
    """Mean of ``n_blocks`` equal blocks of episodes (the remainder after the last full block
    is dropped). Returns ``(x, y)``: episodes done at each block's end (1-based) and the means."""
    data = np.asarray(returns, float)
    size = len(data) // n_blocks
    if size == 0:
        return np.zeros(0, int), np.zeros(0)
    means = data[: size * n_blocks].reshape(n_blocks, size).mean(1)
    return size * np.arange(1, n_blocks + 1), means


def _per_seed(cols, variant):
    """{seed: returns in episode order} of ``variant`` (grid point 0 only)."""
    sel = (cols["variant"] == variant) & (cols["point"] == 0)
    out = {}
    for s in np.unique(cols["seed"][sel]):
        rows = sel & (cols["seed"] == s)
        order = np.argsort(cols["episode"][rows])
        out[int(s)] = cols["return"][rows][order]
    return out


def _mean_sem(mat):
    mat = np.asarray(mat, float)
    sem = mat.std(0, ddof=1) / np.sqrt(mat.shape[0]) if mat.shape[0] > 1 else np.zeros(mat.shape[1])
    return mat.mean(0), sem


def run_blocks(cols: dict, n_blocks: int = 20, n_episodes: int | None = None) -> dict:
    """Per variant: the authors' series and equal blocks, mean ± s.e. over seeds.

    ``cols``: columns of a ``metrics.parquet`` (numpy arrays). Every seed is cut to the
    fewest episodes any seed has (or ``n_episodes``, the authors' ``num_epochs``, if given
    and reached by all), rounded down to whole blocks (at least 2 episodes each), so every
    point averages the same seeds over the same episodes.
    Returns ``{variant: {"n_seeds", "n_episodes", "authors": {x, mean, sem},
    "blocks": {x, mean, sem}}}`` (lists, JSON-ready).
    """
    out = {}
    for variant in sorted(set(cols["variant"].tolist())):
        runs = _per_seed(cols, variant)
        n = min(len(r) for r in runs.values())
        if n_episodes is not None:
            n = min(n, n_episodes)
        n -= n % n_blocks  # whole blocks: the authors' last point then divides by B - 1, not 0
        if n < 2 * n_blocks:
            continue
        cut = [r[:n] for r in runs.values()]
        a = [authors_blocks(r, n // n_blocks) for r in cut]
        b = [equal_blocks(r, n_blocks) for r in cut]
        a_mean, a_sem = _mean_sem([y for _, y in a])
        b_mean, b_sem = _mean_sem([y for _, y in b])
        out[variant] = {
            "n_seeds": len(cut),
            "n_episodes": int(n),
            "authors": {"x": (a[0][0] + 1).tolist(), "mean": a_mean.tolist(), "sem": a_sem.tolist()},
            "blocks": {"x": b[0][0].tolist(), "mean": b_mean.tolist(), "sem": b_sem.tolist()},
        }
    return out


def eval_by_episode(metrics_cols: dict, eval_cols: dict) -> dict:
    """Greedy evaluation return (mean ± s.e. over seeds) per variant against training
    episodes: each evaluation's ``eval_step`` is mapped to the episodes the seed had finished
    by then (``end_step`` of its training episodes). Returns ``{variant: {x, mean, sem}}``."""
    out = {}
    for variant in sorted(set(eval_cols["variant"].tolist())):
        sel = (eval_cols["variant"] == variant) & (eval_cols["point"] == 0)
        seeds = np.unique(eval_cols["seed"][sel])
        rows_x, rows_y = [], []
        for s in seeds:
            ev = sel & (eval_cols["seed"] == s)
            order = np.argsort(eval_cols["eval"][ev])
            steps = eval_cols["eval_step"][ev][order]
            m = (metrics_cols["variant"] == variant) & (metrics_cols["seed"] == s) & (metrics_cols["point"] == 0)
            ends = np.sort(metrics_cols["end_step"][m])
            rows_x.append(np.searchsorted(ends, steps, side="right"))
            rows_y.append(eval_cols["eval_return"][ev][order])
        k = min(len(y) for y in rows_y)
        mean, sem = _mean_sem([y[:k] for y in rows_y])
        out[variant] = {"x": np.mean([x[:k] for x in rows_x], 0).tolist(), "mean": mean.tolist(), "sem": sem.tolist()}
    return out
