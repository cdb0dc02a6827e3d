"""Merge results folders of one experiment (say, one folder per variant from a device call)
into a single results folder and a DESIGN.md summary JSON, then plot it.

    PYTHONPATH=. python3 scripts/merge_runs.py --out runs/mc3d_merged --json docs/results/x.json \
        --experiment idrrl_mountain_car --command "bash scripts/gpu/experiments_a.sh" DIR [DIR ...]

Each DIR is a ``jaxrl-hrc run`` folder (config.yaml, summary.json, metrics.parquet,
eval.parquet). The merged folder holds the concatenated tables, every source config under
``configs/``, a summary.json whose runs carry ``extra.source`` (the folder), ``extra.device``
and ``extra.wall_s`` (that folder's own run time), and ``plots/`` (learning and evaluation
curves of all variants together). ``device`` is the one device, or the distinct ones joined.
"""
from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import pyarrow as pa

from jaxrl_hrc.atomic import atomic_write_json
from jaxrl_hrc.results import read_parquet, write_parquet


def merge(dirs, out: Path, experiment: str, command: str | None = None, smooth: int = 20) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    (out / "configs").mkdir(exist_ok=True)
    runs, devices, wall, tables = [], [], 0.0, {"metrics.parquet": [], "eval.parquet": []}
    for d in map(Path, dirs):
        summary_path = d / "summary.json"
        if not summary_path.exists():
            raise SystemExit(f"merge_runs: {d} has no summary.json (the run did not finish)")
        s = json.loads(summary_path.read_text())
        devices.append(s["device"])
        wall += float(s.get("wall_s") or 0.0)
        for r in s["runs"]:
            r.setdefault("extra", {}).update(source=str(d), device=s["device"], wall_s=s.get("wall_s"))
            runs.append(r)
        shutil.copyfile(d / "config.yaml", out / "configs" / f"{d.name}.yaml")
        for name in tables:
            if (d / name).exists():
                tables[name].append(read_parquet(d / name))
    for name, parts in tables.items():
        if parts:
            write_parquet(out / name, pa.concat_tables(parts, promote_options="default"))
    distinct = sorted(set(devices))
    summary = {"experiment": experiment, "device": distinct[0] if len(distinct) == 1 else ", ".join(distinct),
               "wall_s": round(wall, 2), "runs": runs}
    if command:
        summary["command"] = command
    atomic_write_json(out / "summary.json", summary)
    from jaxrl_hrc.plots import plot_results

    plot_results(out, smooth=smooth)
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--out", required=True, help="merged results folder")
    ap.add_argument("--json", help="also write the summary here (docs/results/...)")
    ap.add_argument("--experiment", required=True)
    ap.add_argument("--command", help="the command that produced the runs (kept in the summary)")
    ap.add_argument("--smooth", type=int, default=20, help="moving-average window of the per-episode curves")
    a = ap.parse_args(argv)
    summary = merge(a.dirs, Path(a.out), a.experiment, a.command, a.smooth)
    if a.json:
        atomic_write_json(Path(a.json), summary)
    for r in summary["runs"]:
        print(f"{r['variant']:<14}{r['env']:<15}{r['n_seeds']:>4}  final {r['final_return_mean']:10.2f} ± {r['final_return_sem']:7.2f}"
              f"  auc {r['auc_mean']:10.2f} ± {r['auc_sem']:7.2f}   [{r['extra']['device']}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
