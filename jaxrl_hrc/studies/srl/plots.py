"""Figures of the SRL study from a summary: per task and algorithm, the learning curves of every
value and baseline (Figs. 5-9), the final reward and GTC_mean against the table's axis."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from jaxrl_hrc.studies.srl.claims import AXIS  # noqa: E402


def _label(r, axis):
    e = r["extra"]
    return f"{axis}={e[axis]}" if e.get("input") == "srl" else e.get("input", "?")


def _finish(fig, ax, path: Path, xlabel: str, ylabel: str, title: str = "") -> Path:
    """Label, legend and save one figure to ``path``; closes it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_curves(folder: Path, summary: dict, axis: str, name: str) -> list[Path]:
    """``<name>_curves_<task>_<algo>.png``: seed-mean return per twentieth of training."""
    paths = []
    groups = sorted({(r["env"], r["extra"]["algo"]) for r in summary["runs"] if "curve_mean" in r["extra"]})
    for task, algo in groups:
        fig, ax = plt.subplots(figsize=(6, 4))
        for r in summary["runs"]:
            e = r["extra"]
            if r["env"] != task or e["algo"] != algo or "curve_mean" not in e:
                continue
            y = np.array([np.nan if c is None else c for c in e["curve_mean"]], float)
            x = (np.arange(len(y)) + 0.5) * e.get("rl_total_steps", len(y)) / len(y)
            ax.plot(x, y, marker=".", label=_label(r, axis))
        path = folder / f"{name}_curves_{task}_{algo}.png"
        paths.append(_finish(fig, ax, path, "env steps", "episode reward (seed mean)", f"{task} {algo}"))
    return paths


def plot_table(folder: Path, summary: dict, table: str | None = None) -> list[Path]:
    """The curves plus ``<name>_final_reward.png`` and ``<name>_gtc_mean.png`` into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = table or summary["table"]
    axis = AXIS[table]
    runs = [r for r in summary["runs"] if r["extra"].get("table", table) == table]
    sub = dict(summary, runs=runs)
    paths = plot_curves(folder, sub, axis, table)
    learned = [r for r in runs if r["extra"].get("input") == "srl"]
    for name, key, sem in (("final_reward", "final_return_mean", "final_return_sem"), ("gtc_mean", None, None)):
        fig, ax = plt.subplots(figsize=(6, 4))
        for task, algo in sorted({(r["env"], r["extra"]["algo"]) for r in learned}):
            rs = [r for r in learned if r["env"] == task and r["extra"]["algo"] == algo]
            rs.sort(key=lambda r: str(r["extra"][axis]) if table == "sample_quality" else float(r["extra"][axis]))
            xs = [str(r["extra"][axis]) for r in rs]
            ys = [r[key] if key else r["extra"]["gtc_mean"] for r in rs]
            es = [r[sem] for r in rs] if sem else None
            ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=f"{task} {algo}")
        ylabel = "mean reward, last episodes" if key else "GTC_mean"
        paths.append(_finish(fig, ax, folder / f"{table}_{name}.png", axis, ylabel))
    return paths
