"""Write a Keepaway study's committed result: ``docs/results/keepaway.json`` (the summary
format plus the command, date, versions and §7's claims) and the numbers part of
``keepaway.md``; the curves and figures go to ``docs/results/raw/keepaway_*``.

    python -m jaxrl_hrc.studies.keepaway.report RUN_DIR [RUN_DIR ...] --command "..." [--docs docs/results] [--name keepaway]
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from jaxrl_hrc.studies.keepaway import claims
from jaxrl_hrc.studies.keepaway.config import VARIANTS

VERSION_KEYS = ("jax", "jaxlib", "numpy", "scikit-learn", "python")


def _load(run_dir: Path, name: str):
    path = run_dir / name
    return json.loads(path.read_text()) if path.exists() else {}


def results_table(summary: dict) -> str:
    lines = [
        "| variant | runs | hours of play per run | start (s) | final (s), mean ± s.d. | mean over training (s) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in summary["runs"]:
        e = r["extra"]
        lines.append(
            f"| {r['variant']} | {r['n_seeds']} | {e['hours_trained']:.1f} | {e['initial_return_mean']:.2f} | "
            f"{r['final_return_mean']:.2f} ± {e['final_return_sd']:.2f} | {r['auc_mean']:.2f} |"
        )
    return "\n".join(lines)


def gather(run_dirs):
    """(summary, curves, run_info, config) of one run folder or several (e.g. the value-based
    phase and evolution run as separate processes): their variants and curves merged, their
    timing by folder name; run_info and config of the first, ``wall_s`` the longest (they run
    side by side)."""
    dirs = [Path(d) for d in ([run_dirs] if isinstance(run_dirs, (str, Path)) else run_dirs)]
    summaries = [_load(d, "summary.json") for d in dirs]
    rank = {v: i for i, v in enumerate(VARIANTS)}  # §7's order, whichever folder a variant came from
    runs = sorted((r for s in summaries for r in s.get("runs", [])), key=lambda r: rank.get(r["variant"], len(rank)))
    summary = {**summaries[0], "runs": runs}
    if len(dirs) > 1:  # each folder's phases under its name (two folders may both have a td_phase)
        summary["timing"] = {d.name: s.get("timing", {}) for d, s in zip(dirs, summaries)}
    summary["wall_s"] = max(s.get("wall_s", 0.0) for s in summaries)
    summary.pop("partial", None)
    if any(s.get("partial") for s in summaries):
        summary["partial"] = True
    curves = {k: v for d in dirs for k, v in _load(d, "curves.json").get("curves", {}).items()}
    return summary, curves, _load(dirs[0], "run_info.json"), _load(dirs[0], "config.json")


def write(run_dirs, command: str, docs="docs/results", name: str = "keepaway") -> dict:
    """Gather ``run_dirs`` (one folder or several) into ``docs``; returns the committed JSON document.

    Figures: copied from a single folder's plots/, drawn again from the merged curves for several."""
    docs = Path(docs)
    summary, curves, info, cfg = gather(run_dirs)
    rows = claims.check(summary)
    versions = info.get("versions", {})
    doc = {
        **summary,
        "command": command,
        "date": info.get("date"),
        "versions": {k: versions[k] for k in VERSION_KEYS if k in versions},
        "config": cfg,
        "claims": rows,
    }
    docs.mkdir(parents=True, exist_ok=True)
    (docs / f"{name}.json").write_text(json.dumps(doc, indent=1) + "\n")
    raw = docs / "raw"
    raw.mkdir(exist_ok=True)
    (raw / f"{name}_curves.json").write_text(json.dumps({"curves": curves, "timing": summary.get("timing", {})}) + "\n")
    dirs = [run_dirs] if isinstance(run_dirs, (str, Path)) else list(run_dirs)
    if len(dirs) > 1 and curves:
        from jaxrl_hrc.studies.keepaway import plots

        with tempfile.TemporaryDirectory() as tmp:
            for png in plots.write_figures(curves, tmp):
                shutil.copy(png, raw / f"{name}_{png.name}")
    else:
        for png in sorted((Path(dirs[0]) / "plots").glob("*.png")):
            shutil.copy(png, raw / f"{name}_{png.name}")
    return doc


def numbers_markdown(doc: dict, name: str = "keepaway") -> str:
    """The tables and figure links of the Markdown page (the discussion is written by hand)."""
    figs = "\n".join(
        f"![{f}](raw/{name}_{f}.png)"
        for f in ("fig17_summary", "fig14_cmac", "fig13_vqql", "fig15_srl2", "fig16_evolution")
    )
    return f"## Results\n\n{results_table(doc)}\n\n## §7's claims\n\n{claims.table(doc['claims'])}\n\n## Figures\n\n{figs}\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", nargs="+", help="one study folder, or several to merge")
    ap.add_argument("--command", required=True, help="the command that produced run_dir")
    ap.add_argument("--docs", default="docs/results")
    ap.add_argument("--name", default="keepaway")
    args = ap.parse_args(argv)
    doc = write(args.run_dir, args.command, args.docs, args.name)
    print(numbers_markdown(doc, args.name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
