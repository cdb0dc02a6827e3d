"""hrc.md from an hrc.json summary: the regime × DOF table, the thesis claims checked, figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from jaxrl_hrc.studies.hrc.claims import check_claims
from jaxrl_hrc.studies.hrc.regimes import REGIMES


def _fmt(x, nd=1) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–"
    return f"{x:.{nd}f}"


def regime_table(summary) -> list[str]:
    """Markdown rows: one per regime × DOF, in the thesis's regime order."""
    order = {r: i for i, r in enumerate(REGIMES)}
    runs = sorted(summary["runs"], key=lambda r: (order.get(r["variant"], 99), r["extra"]["dof"]))
    speeds = next((r["extra"]["v_extra"]["v"] for r in runs if "v_extra" in r["extra"]), [])
    rows = [
        "| regime | DOF | seeds | grid return mean ± s.e. | cell min | cell max | cells improved over PD alone "
        "| robot alone (human still) ± s.e. | "
        + "".join(f"grid at v = {v:+g} | " for v in speeds)
        + "eval curve: first / last / mean |",
        "| --- " * (9 + len(speeds)) + "|",
    ]
    for r in runs:
        ex = r["extra"]
        vx = ex.get("v_extra")
        cells = [_fmt(m) for m in vx["return_mean"]] if vx else []
        c = ex.get("eval_curve")
        curve = f"{_fmt(c['initial_mean'])} / {_fmt(c['final_mean'])} / {_fmt(c['auc_mean'])}" if c else "–"
        rows.append(
            f"| {r['variant']} | {ex['dof']} | {r['n_seeds']} | {_fmt(r['final_return_mean'])} ± "
            f"{_fmt(r['final_return_sem'])} | {_fmt(ex['return_min'])} | {_fmt(ex['return_max'])} | "
            f"{100 * ex['frac_cells_improved']:.0f} % | {_fmt(ex['alone_return_mean'])} ± "
            f"{_fmt(ex['alone_return_sem'])} | "
            + "".join(f"{x} | " for x in (cells or ["–"] * len(speeds)))
            + curve
            + " |"
        )
    if speeds:
        rows += ["", "Grids at other speeds are evaluated for the regimes trained over a speed range only."]
    return rows


def _numbers(d, nd=3) -> str:
    parts = []
    for k, v in d.items():
        if isinstance(v, dict):
            parts.append(
                f"{k}: " + ", ".join(f"{kk} {_fmt(vv, nd) if isinstance(vv, float) else vv}" for kk, vv in v.items())
            )
        elif isinstance(v, list):
            parts.append(f"{k} {', '.join(map(str, v))}")
        else:
            parts.append(f"{k} {_fmt(v, nd) if isinstance(v, float) else v}")
    return "; ".join(parts)


def claims_section(summary) -> list[str]:
    rows = ["| claim | rule (ours) | verdict | numbers |", "| --- | --- | --- | --- |"]
    for c in check_claims(summary):
        rows.append(f"| {c['thesis']} | {c['rule']} | **{c['verdict']}** | {_numbers(c['numbers'])} |")
    return rows


def render(summary, title: str, intro: list[str], plots_rel: str | None = None) -> str:
    """The whole markdown page; ``plots_rel``: the plots folder relative to the page."""
    pd = np.asarray(summary["pd_alone"]["grid_return_mean"], np.float64)
    lines = [
        f"# {title}",
        "",
        *intro,
        "",
        f"Device (training): {summary.get('device')}. Stage wall times (s): "
        + ", ".join(f"{k} {_fmt(v, 0)}" for k, v in summary.get("stages_s", {}).items())
        + ".",
        "",
        f"PD alone over the {pd.shape[0]} × {pd.shape[1]} grid: mean {pd.mean():.1f}, min {pd.min():.1f}, "
        f"max {pd.max():.1f} ({summary['pd_alone']['trials_per_cell']} trials per cell, "
        f"v = {summary['pd_alone']['v_rad_per_s']} rad/s).",
        "",
    ]
    if summary.get("missing_groups"):
        lines += [f"Groups not finished (left out): {', '.join(summary['missing_groups'])}.", ""]
    if summary.get("missing_stages"):
        cut = "; ".join(f"{g}: {', '.join(s)}" for g, s in summary["missing_stages"].items())
        lines += [f"Evaluation stages not finished (left out): {cut}.", ""]
    lines += [
        "## Regime × DOF",
        "",
        *regime_table(summary),
        "",
        "## The thesis's claims",
        "",
        *claims_section(summary),
        "",
    ]
    if plots_rel is not None:
        lines += ["## Figures", ""]
        for regime in sorted({r["variant"] for r in summary["runs"]}, key=lambda r: REGIMES.index(r)):
            for kind in ("heatmaps", "distributions", "eval_curves", "learning_curves"):
                lines.append(f"![{kind} {regime}]({plots_rel}/{kind}_{regime}.png)")
        lines.append("")
    return "\n".join(lines)


def write_report(hrc_json, out_md, title: str, intro: list[str], plots_rel: str | None = None) -> str:
    summary = json.loads(Path(hrc_json).read_text())
    text = render(summary, title, intro, plots_rel)
    Path(out_md).write_text(text)
    return text
