"""García et al.'s §7.6 claims, checked against a study's summary.

Each claim is about the mean episode duration (s) at the end of training
(``final_return_mean``) or at its start (``initial_return_mean``). "About X" holds when our
value is within ``TOLERANCE`` (20%) of X; a range "X-Y" when it lies in
[X (1 - TOLERANCE), Y (1 + TOLERANCE)]; "best" when the method's final value is the highest
of the learning methods present. Claims about absent variants are reported as not tested.
"""

from __future__ import annotations

TOLERANCE = 0.2
LEARNED = ("cmac", "vqql", "srl2_m5", "srl2_j48", "evolution")
# (id, text as García et al. state it, variant, figure, kind, paper value(s))
CLAIMS = (
    ("cmac_best", "CMAC-QL achieves the best result (§7.6)", "cmac", "final", "best", None),
    ("cmac_start", "CMAC-QL starts at about 7 s", "cmac", "initial", "about", 7.0),
    ("cmac_final", "CMAC-QL grows to about 25 s", "cmac", "final", "about", 25.0),
    ("srl2_j48_final", "2SRL with J48 (88 classes) reaches about 20 s", "srl2_j48", "final", "about", 20.0),
    ("srl2_m5_final", "2SRL with M5 reaches about 18 s", "srl2_m5", "final", "about", 18.0),
    ("vqql_final", "VQQL reaches about 18 s (19 s in §7.6)", "vqql", "final", "about", 18.0),
    ("evolution_final", "Evolutionary RL reaches about 12-14 s", "evolution", "final", "range", (12.0, 14.0)),
)


def _value(run: dict, which: str) -> float:
    return run["final_return_mean"] if which == "final" else run["extra"]["initial_return_mean"]


def check(summary: dict) -> list[dict]:
    """One row per claim: ours, the paper's, holds (True / False / None = not tested), why."""
    runs = {r["variant"]: r for r in summary["runs"]}
    rows = []
    for cid, text, variant, which, kind, paper in CLAIMS:
        row = {"id": cid, "claim": text, "variant": variant, "paper": paper, "ours": None, "holds": None}
        if variant not in runs:
            rows.append({**row, "why": f"{variant} was not run"})
            continue
        ours = _value(runs[variant], which)
        row["ours"] = round(ours, 2)
        if kind == "best":
            others = {v: runs[v]["final_return_mean"] for v in LEARNED if v in runs and v != variant}
            best_other = max(others, key=others.get) if others else None
            holds = best_other is None or ours > others[best_other]
            why = f"{variant} {ours:.2f} s vs best other {best_other} {others[best_other]:.2f} s" if others else "alone"
        elif kind == "about":
            holds = abs(ours - paper) <= TOLERANCE * paper
            why = f"{ours:.2f} s vs {paper:g} s (within ±{TOLERANCE:.0%}: {holds})"
        else:
            lo, hi = paper[0] * (1 - TOLERANCE), paper[1] * (1 + TOLERANCE)
            holds = lo <= ours <= hi
            why = f"{ours:.2f} s vs {paper[0]:g}-{paper[1]:g} s (accepted {lo:.1f}-{hi:.1f} s)"
        rows.append({**row, "holds": bool(holds), "why": why})
    return rows


def _paper_text(paper) -> str:
    if paper is None:
        return "-"
    if isinstance(paper, (tuple, list)):
        return f"{paper[0]:g}-{paper[1]:g} s"
    return f"{paper:g} s"


def table(rows: list[dict]) -> str:
    """The claims as a Markdown table."""
    mark = {True: "holds", False: "does not hold", None: "not tested"}
    lines = ["| claim (García et al. §7) | paper | ours | verdict | detail |", "| --- | --- | --- | --- | --- |"]
    for r in rows:
        paper = _paper_text(r["paper"])
        ours = "-" if r["ours"] is None else f"{r['ours']:.2f} s"
        lines.append(f"| {r['claim']} | {paper} | {ours} | {mark[r['holds']]} | {r['why']} |")
    return "\n".join(lines)
