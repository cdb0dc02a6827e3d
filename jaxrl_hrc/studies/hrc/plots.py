"""Figures of the suite in the style of Haslum 2019 §5.1 (PNG, matplotlib Agg).

- ``heatmaps_<regime>.png`` (Fig. 5.5): one row per DOF; left the mean return over the
  P × D grid, right the return relative to PD alone (difference, diverging colours,
  white = equal); the training range as a green box in grid-index coordinates (a single
  collaborator, ``one``, gets a small square).
- ``distributions_<regime>.png`` (Fig. 5.1): per DOF, densities of the per-cell returns of
  PD alone (green) and of PD + PPO (red), each cell a rug mark; for regimes trained
  without a collaborator also the robot alone (blue; per seed × trial episode, since
  alone every cell is the same).
- ``eval_curves_<regime>.png`` (Figs. 5.2, 5.4): the policy evaluated during training with
  its training partner from the standard starts (``curves``) vs env steps per learner, one
  line per DOF, mean ± s.e. over seeds: the thesis's plot.
- ``learning_curves_<regime>.png``: mean training-episode return (random starts, sampled
  actions) vs env steps per learner, the same layout, for comparison.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jaxrl_hrc.engine.store.results import read_parquet

PD_COLOUR, PPO_COLOUR, ALONE_COLOUR = "tab:green", "tab:red", "tab:blue"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _index(values, x):
    """Continuous grid index of ``x`` on the evenly spaced ``values`` (cell centres at integers)."""
    values = np.asarray(values, np.float64)
    return 0.0 if len(values) < 2 else (x - values[0]) / (values[1] - values[0])


def _train_box(ax, run):
    from matplotlib.patches import Rectangle

    ex = run["extra"]
    if not ex["with_collaborator"]:
        return
    (p_lo, p_hi), (d_lo, d_hi) = ex["train_ranges"]["P"], ex["train_ranges"]["D"]
    x0, x1 = _index(ex["D"], d_lo), _index(ex["D"], d_hi)
    y0, y1 = _index(ex["P"], p_lo), _index(ex["P"], p_hi)
    half = 0.3  # a degenerate range is drawn as a small square
    if x1 - x0 < 2 * half:
        x0, x1 = (x0 + x1) / 2 - half, (x0 + x1) / 2 + half
    if y1 - y0 < 2 * half:
        y0, y1 = (y0 + y1) / 2 - half, (y0 + y1) / 2 + half
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="lime", lw=2))


def _heat(ax, grid, run, cmap, vmin, vmax, fmt="{:.0f}"):
    ex = run["extra"]
    im = ax.imshow(grid, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax, aspect="auto")
    ax.set_xticks(range(len(ex["D"])), [f"{d:.2f}" for d in ex["D"]], rotation=60, fontsize=6)
    ax.set_yticks(range(len(ex["P"])), [f"{p:.2f}" for p in ex["P"]], fontsize=6)
    ax.set_xlabel("D")
    ax.set_ylabel("P")
    if grid.size <= 100:
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                ax.text(j, i, fmt.format(grid[i, j]), ha="center", va="center", fontsize=5)
    _train_box(ax, run)
    return im


def heatmaps(path, runs, regime: str):
    """Fig. 5.5: absolute and relative-to-PD-alone heatmaps, one row per DOF."""
    plt = _plt()
    fig, axes = plt.subplots(len(runs), 2, figsize=(9, 3.4 * len(runs)), squeeze=False)
    for row, run in zip(axes, runs):
        ex = run["extra"]
        rel = np.asarray(ex["grid_relative_mean"])
        lim = max(float(np.abs(rel).max()), 1.0)
        im0 = _heat(row[0], np.asarray(ex["grid_return_mean"]), run, "viridis", 0, 400)
        im1 = _heat(row[1], rel, run, "RdBu", -lim, lim, "{:+.0f}")
        fig.colorbar(im0, ax=row[0], label="return")
        fig.colorbar(im1, ax=row[1], label="return − PD alone")
        row[0].set_title(f"{regime}, {ex['dof']} DOF: return", fontsize=9)
        row[1].set_title(f"relative to PD alone ({100 * ex['frac_cells_improved']:.0f}% cells better)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _density(ax, values, colour, label, lo=0.0, hi=400.0):
    from scipy.stats import gaussian_kde

    values = np.asarray(values, np.float64).ravel()
    xs = np.linspace(lo, hi, 400)
    if values.size > 1 and np.ptp(values) > 1e-6:
        ax.plot(xs, gaussian_kde(values)(xs), color=colour, label=label)
        ax.fill_between(xs, gaussian_kde(values)(xs), color=colour, alpha=0.2)
    else:  # a point mass has no density; mark where it sits
        ax.axvline(values.mean(), color=colour, label=label)
    ax.plot(values, np.zeros_like(values), "|", color=colour, ms=12, alpha=0.7)


def distributions(path, runs, regime: str, pd_grid):
    """Fig. 5.1: per-cell return densities with rugs, PD alone vs with the policy."""
    plt = _plt()
    fig, axes = plt.subplots(len(runs), 1, figsize=(6.4, 2.2 * len(runs)), squeeze=False, sharex=True)
    for ax, run in zip(axes[:, 0], runs):
        ex = run["extra"]
        _density(ax, pd_grid, PD_COLOUR, "PD alone (per cell)")
        _density(ax, ex["grid_return_mean"], PPO_COLOUR, "PD + PPO (per cell)")
        if not ex["with_collaborator"]:
            _density(ax, ex["alone_returns"], ALONE_COLOUR, "PPO alone (per episode)")
        ax.set_ylabel(f"{ex['dof']} DOF")
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("return (max 400)")
    axes[0, 0].set_title(f"regime {regime}: return densities", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def binned_curve(steps, returns, seeds, n_bins: int = 40):
    """Mean return per env-step bin, mean ± s.e. over seeds -> (centres, mean, sem)."""
    steps, returns, seeds = (np.asarray(a) for a in (steps, returns, seeds))
    edges = np.linspace(0, steps.max() if steps.size else 1, n_bins + 1)
    which = np.clip(np.digitize(steps, edges) - 1, 0, n_bins - 1)
    per_seed = np.full((len(np.unique(seeds)), n_bins), np.nan)
    for i, s in enumerate(np.unique(seeds)):
        for b in range(n_bins):
            sel = (seeds == s) & (which == b)
            if sel.any():
                per_seed[i, b] = returns[sel].mean()
    count = np.isfinite(per_seed).sum(0)
    ok = count > 0
    mean = np.nanmean(per_seed[:, ok], 0)
    sem = np.nanstd(per_seed[:, ok], 0) / np.sqrt(count[ok])
    return (edges[:-1] + edges[1:])[ok] / 2, mean, sem


def learning_curves(path, entries, regime: str):
    """Fig. 5.2/5.4: training return vs env steps per DOF; ``entries`` [(dof, parquet, point)]."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4))
    for dof, parquet, point in entries:
        t = read_parquet(parquet)
        sel = t.column("point").to_numpy() == point
        x, m, s = binned_curve(
            t.column("end_step").to_numpy()[sel], t.column("return").to_numpy()[sel], t.column("seed").to_numpy()[sel]
        )
        ax.plot(x, m, label=f"{dof} DOF")
        ax.fill_between(x, m - s, m + s, alpha=0.25)
    ax.set_xlabel("env steps per learner")
    ax.set_ylabel("training episode return (mean ± s.e. over seeds)")
    ax.set_title(f"regime {regime}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def eval_curves(path, runs, regime: str):
    """Figs. 5.2/5.4: evaluated return during training per DOF (runs with an ``eval_curve``)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4))
    for run in runs:
        c = run["extra"]["eval_curve"]
        x, m, s = np.asarray(c["steps"]), np.asarray(c["mean"]), np.asarray(c["sem"])
        ax.plot(x, m, marker=".", label=f"{run['extra']['dof']} DOF")
        ax.fill_between(x, m - s, m + s, alpha=0.25)
    ax.set_xlabel("env steps per learner")
    ax.set_ylabel("evaluated return, training partner, standard starts")
    ax.set_title(f"regime {regime} (mean ± s.e. over seeds)", fontsize=9)
    ax.set_ylim(0, 400)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_suite(plot_dir, summary: dict, pd_returns, curves: dict) -> list[Path]:
    """All figures of a suite; ``curves[(regime, dof)] = (metrics.parquet, point index)``."""
    plot_dir = Path(plot_dir)
    plot_dir.mkdir(parents=True, exist_ok=True)
    pd_grid = np.asarray(pd_returns).mean(-1)
    written = []
    for regime in dict.fromkeys(r["variant"] for r in summary["runs"]):
        runs = sorted((r for r in summary["runs"] if r["variant"] == regime), key=lambda r: r["extra"]["dof"])
        for name, fn in (
            ("heatmaps", lambda p: heatmaps(p, runs, regime)),
            ("distributions", lambda p: distributions(p, runs, regime, pd_grid)),
            (
                "learning_curves",
                lambda p: learning_curves(
                    p, [(r["extra"]["dof"], *curves[(regime, r["extra"]["dof"])]) for r in runs], regime
                ),
            ),
        ):
            path = plot_dir / f"{name}_{regime}.png"
            fn(path)
            written.append(path)
        if all("eval_curve" in r["extra"] for r in runs):
            eval_curves(plot_dir / f"eval_curves_{regime}.png", runs, regime)
            written.append(plot_dir / f"eval_curves_{regime}.png")
    return written
