"""Figures of Curran et al. 2016 from run folders: the authors' metric beside our greedy curves.

``figure_data`` reads each run folder's ``metrics.parquet`` (and ``eval.parquet`` if there)
and returns, per config set and variant, the authors' block series, equal blocks and the
greedy evaluations against training episodes (``jaxrl_hrc.studies.curran.blocks``).
``plot_figure`` draws one PNG with two panels: left, the ε-greedy training return in blocks
of episodes (solid: equal blocks; dots: the authors' series), mean ± s.e. over seeds, as the
paper's figures; right, our greedy evaluation return against the episodes done.

Command line::

    python -m jaxrl_hrc.studies.curran OUT.png --set paper=RUN_DIR --set authors=RUN_DIR \
        [--title T] [--blocks 20] [--episodes N] [--json OUT.json] [--no-plot]
    python -m jaxrl_hrc.studies.curran OUT.png --from-json OUT.json [--title T]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from jaxrl_hrc.engine.store.results import read_parquet
from jaxrl_hrc.studies.curran.blocks import eval_by_episode, run_blocks


def read_columns(path: Path) -> dict:
    table = read_parquet(path)
    return {name: np.asarray(table.column(name).to_pylist()) for name in table.column_names}


def figure_data(run_dirs: dict, n_blocks: int = 20, n_episodes: int | None = None) -> dict:
    """``{set label: {variant: {"n_seeds", "n_episodes", "authors", "blocks", "eval"?}}}``."""
    out = {}
    for label, run_dir in run_dirs.items():
        run_dir = Path(run_dir)
        cols = read_columns(run_dir / "metrics.parquet")
        data = run_blocks(cols, n_blocks, n_episodes)
        if (run_dir / "eval.parquet").exists():
            for variant, ev in eval_by_episode(cols, read_columns(run_dir / "eval.parquet")).items():
                if variant in data:
                    data[variant]["eval"] = ev
        out[label] = data
    return out


def plot_figure(data: dict, out_png, title: str = "") -> Path:
    """Two panels (training return in blocks | greedy evaluation) of ``figure_data``'s output."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5))
    styles = ["-", "--", ":", "-."]
    for si, (label, variants) in enumerate(data.items()):
        for vi, (variant, d) in enumerate(variants.items()):
            color = f"C{vi}"
            name = f"{variant} ({label})"
            b = d["blocks"]
            x, m, e = (np.asarray(b[k]) for k in ("x", "mean", "sem"))
            left.plot(x, m, styles[si % 4], color=color, label=name)
            left.fill_between(x, m - e, m + e, color=color, alpha=0.2)
            a = d["authors"]
            left.plot(a["x"], a["mean"], ".", color=color, ms=4)
            if "eval" in d:
                ev = d["eval"]
                x, m, e = (np.asarray(ev[k]) for k in ("x", "mean", "sem"))
                right.plot(x, m, styles[si % 4], color=color, label=name)
                right.fill_between(x, m - e, m + e, color=color, alpha=0.2)
    left.set(xlabel="episode", ylabel="training return (block mean)", title="ε-greedy training return, blocks")
    right.set(xlabel="episode", ylabel="greedy return", title="greedy evaluation")
    for ax in (left, right):
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m jaxrl_hrc.studies.curran", description=__doc__.split("\n\n")[0])
    parser.add_argument("out_png")
    parser.add_argument("--set", action="append", default=[], metavar="LABEL=RUN_DIR", help="a run folder")
    parser.add_argument("--from-json", default=None, help="draw the numbers a --json run wrote (no run folders)")
    parser.add_argument("--title", default="")
    parser.add_argument("--blocks", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=None, help="cut every run to this many episodes")
    parser.add_argument("--json", default=None, help="also write the plotted numbers here")
    parser.add_argument("--no-plot", action="store_true", help="only the JSON (a host without matplotlib)")
    args = parser.parse_args(argv)
    if args.from_json:
        plot_figure(json.loads(Path(args.from_json).read_text()), args.out_png, args.title)
        return 0
    if not args.set:
        parser.error("give --set LABEL=RUN_DIR (one or more) or --from-json")
    run_dirs = {}
    for item in args.set:
        label, sep, path = item.partition("=")
        if not sep or not label:
            parser.error(f"--set: expected LABEL=RUN_DIR, got {item!r}")
        run_dirs[label] = path
    data = figure_data(run_dirs, args.blocks, args.episodes)
    if not args.no_plot:
        plot_figure(data, args.out_png, args.title)
    if args.json:
        Path(args.json).write_text(json.dumps(data, indent=1))
    return 0
