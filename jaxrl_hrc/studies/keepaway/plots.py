"""García et al.'s Figs. 13-17 from a study's curves (PNG, matplotlib Agg).

Figs. 13-16: every run's learning curve (thin) and their mean (thick), episode duration (s)
against training time (hours of simulated play), for VQQL (13), CMAC-QL (14), 2SRL with
M5 and J48 (15, one panel each) and evolutionary RL (16). Fig. 17: mean ± s.d. over runs
of every variant, the benchmarks included (dashed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FIGURES = {
    "fig13_vqql.png": ("VQQL (García et al. Fig. 13)", ["vqql", "vqql_1game"]),
    "fig14_cmac.png": ("CMAC-QL (Fig. 14)", ["cmac", "cmac_1game"]),
    "fig15_srl2.png": ("2SRL (Fig. 15)", ["srl2_m5", "srl2_j48", "srl2_m5_1game", "srl2_j48_1game"]),
    "fig16_evolution.png": ("Evolutionary RL (Fig. 16)", ["evolution"]),
}
LABELS = {
    "srl2_m5": "2SRL, M5-like tree",
    "srl2_j48": "2SRL, J48-like tree (88 classes)",
    "cmac_1game": "CMAC-QL, one game per run (as §7)",
    "vqql_1game": "VQQL, one game per run (as §7)",
    "srl2_m5_1game": "2SRL M5-like, one game per run",
    "srl2_j48_1game": "2SRL J48-like, one game per run",
}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axes_labels(ax):
    ax.set_xlabel("training time (hours of simulated play)")
    ax.set_ylabel("episode duration (s)")
    ax.grid(alpha=0.3)


def runs_figure(curves: dict, title: str, names: list, path: Path) -> bool:
    """Per-run curves and their mean, one panel per variant present; False if none is."""
    names = [n for n in names if n in curves]
    if not names:
        return False
    plt = _plt()
    fig, axes = plt.subplots(1, len(names), figsize=(5.5 * len(names), 4), squeeze=False)
    for ax, name in zip(axes[0], names):
        h, d = np.asarray(curves[name]["hours"]), np.asarray(curves[name]["duration"], float)
        for row in d:
            ax.plot(h, row, lw=0.7, alpha=0.5)
        ax.plot(h, np.nanmean(d, 0), "k", lw=2, label=f"mean of {len(d)} runs")
        if "elite_duration" in curves[name]:  # evolution: the selected networks on fresh episodes
            ax.plot(h, np.nanmean(np.asarray(curves[name]["elite_duration"], float), 0), "k--", label="elite, mean")
        ax.set_title(LABELS.get(name, title.split(" (")[0]))
        _axes_labels(ax)
        ax.legend(loc="upper left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def summary_figure(curves: dict, path: Path) -> None:
    """Fig. 17: mean ± s.d. over runs of every variant."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for name, c in curves.items():
        h, d = np.asarray(c["hours"]), np.asarray(c["duration"], float)
        m, s = np.nanmean(d, 0), np.nanstd(d, 0)
        style = "--" if name in ("random", "always_hold", "hand_coded") else "-"
        (line,) = ax.plot(h, m, style, label=name)
        ax.fill_between(h, m - s, m + s, color=line.get_color(), alpha=0.15)
    ax.set_title("Keepaway 3 vs 2: mean ± s.d. over runs (García et al. Fig. 17)")
    _axes_labels(ax)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_figures(curves: dict, folder) -> list[Path]:
    """Write Figs. 13-17 for the variants in ``curves``; returns the files written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for fname, (title, names) in FIGURES.items():
        if runs_figure(curves, title, names, folder / fname):
            written.append(folder / fname)
    if curves:
        summary_figure(curves, folder / "fig17_summary.png")
        written.append(folder / "fig17_summary.png")
    return written
