"""Gather the SRL study's parts (one ``srl.json`` per table x task run) into one summary and a
markdown report; the claims are recomputed over each table's runs of every task.

    python -m jaxrl_hrc.studies.srl.report RUN/*/*/srl.json --out docs/results/srl [--command "..."]

writes ``srl.json`` (docs/guide/results.md format; ``wall_s`` is the longest part, the parts
having run side by side; ``parts_wall_s`` each) and ``srl.md``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from jaxrl_hrc.studies.srl.claims import AXIS, table_claims
from jaxrl_hrc.studies.srl.paper import paper_value

TABLE_NAMES = {
    "network": "Table 3 (network configuration)",
    "dimension": "Table 4 (embedded dimension)",
    "sample_quality": "Table 5 (sample quality)",
}


def merge(parts: list[dict], command: str = "") -> dict:
    """One summary of several ``run_srl_study`` summaries."""
    tables, runs, walls, stages = {}, [], {}, {}
    for p in parts:
        name = f"{p['experiment']}:{','.join(p['config']['tasks'])}:{','.join(map(str, p['config']['values']))}"
        walls[name] = p["wall_s"]
        stages[name] = p.get("stages_s", {})
        for r in p["runs"]:
            r = dict(r, extra=dict(r["extra"], table=p["table"]))
            runs.append(r)
            tables.setdefault(p["table"], []).append(r)
    return {
        "experiment": "srl",
        "device": ", ".join(sorted({p["device"] for p in parts})),
        "wall_s": max(walls.values()) if walls else 0.0,
        "command": command,
        "runs": runs,
        "claims": {t: table_claims(t, rs) for t, rs in tables.items()},
        "parts_wall_s": walls,
        "stages_s": stages,
    }


def _row(table, r, axis) -> str:
    e = r["extra"]
    gtc = ", ".join(f"{g:.3f}" for g in e["gtc"])
    srl = e["srl_timing"]
    ref = paper_value(table, r["env"], e[axis], e["algo"])
    paper = (
        "-"
        if ref is None
        else f"{ref[0]:.3f} / {ref[1]:.2g} / " + ("-" if ref[2] is None else f"{ref[2]:.1f} ± {ref[3]:.1f}")
    )
    return (
        f"| {r['env']} | {e[axis]} | {e['algo']} | {gtc} | {e['gtc_mean']:.3f} | {e['knn_mse']:.4g} | "
        f"{r['final_return_mean']:.1f} ± {r['final_return_sem']:.1f} | {r['auc_mean']:.1f} | {paper} | "
        f"{srl['images_per_s']:.0f} |"
    )


def markdown(summary: dict) -> str:
    """The tables (one row per task x value x algorithm), the baselines and the claims."""
    lines = []
    for table, claims in summary["claims"].items():
        axis = AXIS[table]
        rs = [r for r in summary["runs"] if r["extra"]["table"] == table]
        lines += [
            f"## {TABLE_NAMES[table]}",
            "",
            f"| task | {axis} | RL | GTC per variable | GTC_mean | KNN-MSE | final reward ± s.e. | auc "
            "| paper: GTC_mean / KNN-MSE / reward ± std | SRL images/s |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        lines += [_row(table, r, axis) for r in rs if r["extra"]["input"] == "srl"]
        base = [r for r in rs if r["extra"]["input"] != "srl"]
        if base:
            lines += ["", "| task | input | RL | final reward | auc |", "| --- | --- | --- | --- | --- |"]
            lines += [
                f"| {r['env']} | {r['extra']['input']} | {r['extra']['algo']} | "
                f"{r['final_return_mean']:.1f} ± {r['final_return_sem']:.1f} | {r['auc_mean']:.1f} |"
                for r in base
            ]
        lines += ["", "| finding | verdict | why |", "| --- | --- | --- |"]
        verdict = {True: "holds", False: "does not hold", None: "not tested"}
        lines += [f"| {c['claim']} | {verdict[c['holds']]} | {c['why']} |" for c in claims]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("parts", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True, help="path stem: writes OUT.json and OUT.md")
    ap.add_argument("--command", default="")
    ap.add_argument("--plots", type=Path, default=None, help="also draw every table's figures into this folder")
    args = ap.parse_args(argv)
    parts = [json.loads(p.read_text()) for p in args.parts if p.is_file()]
    summary = merge(parts, args.command)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(summary, indent=1))
    args.out.with_suffix(".md").write_text(markdown(summary))
    if args.plots:
        from jaxrl_hrc.studies.srl.plots import plot_table

        for table in summary["claims"]:
            plot_table(args.plots, summary, table)
    print(f"{len(parts)} parts, {len(summary['runs'])} runs -> {args.out}.json, {args.out}.md")


if __name__ == "__main__":
    main()
