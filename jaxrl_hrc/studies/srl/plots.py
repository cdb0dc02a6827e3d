"""Figures of one SRL table: final reward and GTC_mean against the table's axis, per task."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from jaxrl_hrc.studies.srl.claims import AXIS  # noqa: E402


def plot_table(folder: Path, summary: dict) -> list[Path]:
    """``final_reward.png`` and ``gtc_mean.png`` into ``folder``; returns their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    axis = AXIS[summary["table"]]
    learned = [r for r in summary["runs"] if r["extra"].get("input") == "srl"]
    paths = []
    for name, key, sem in (("final_reward", "final_return_mean", "final_return_sem"), ("gtc_mean", None, None)):
        fig, ax = plt.subplots(figsize=(6, 4))
        for task, algo in sorted({(r["env"], r["extra"]["algo"]) for r in learned}):
            rs = [r for r in learned if r["env"] == task and r["extra"]["algo"] == algo]
            xs = [str(r["extra"][axis]) for r in rs]
            ys = [r[key] if key else r["extra"]["gtc_mean"] for r in rs]
            es = [r[sem] for r in rs] if sem else None
            ax.errorbar(xs, ys, yerr=es, marker="o", capsize=3, label=f"{task} {algo}" if key else task)
        ax.set_xlabel(axis)
        ax.set_ylabel("mean reward, last episodes" if key else "GTC_mean")
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
