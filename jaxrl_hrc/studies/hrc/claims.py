"""Haslum's claims (§5.1.3–§5.1.6) checked against an hrc.json summary, with numbers.

The thesis states its findings in words, from one seed per condition. Each check below turns
one sentence into a rule over the suite's figures (5 or more seeds); the rules are ours and
are printed next to every verdict. Verdicts are "holds", "does not hold", "inconclusive"
(a difference within two standard errors), or "not run" (the groups it needs are missing).
The two "at >= n of the DOFs" rules are decided on a partial suite once the missing DOFs can
no longer change them (their numbers then list what is missing).
Regimes at one DOF share each seed's network initialisation and start keys (common random
numbers); the rules treat seeds of different regimes as independent, so a difference
between regimes is judged conservatively.

- **robot_alone** (§5.1.3, "Both the four and five DOF agents ... perform on par or even
  better than ... the best emulated human acting alone"): the ``none`` policy with the
  human still, at 4 and 5 DOF, reaches at least 98 % of the best PD-alone cell.
- **none_learns** (§5.1.3, Fig. 5.2: "regardless of the number of DOF, the agent's average
  reward increased with the number of time steps"): at every DOF, the ``none`` policy's
  evaluation curve (``curves``: greedy, the training conditions, standard starts) ends above
  its initial point by more than two standard errors (paired over seeds).
- **none_dof_trend** (§5.1.3, Fig. 5.2: "The average performance of each agent seems to
  increase with the number of DOF it control, except for the six DOF"): Spearman's rank
  correlation between DOF 2-5 and the height of ``none``'s evaluation curve (mean over its
  points after the initial one) is at least 0.8 (one adjacent swap among four); 6 DOF is
  reported, not ranked.
- **one_dof_trend** (§5.1.4, single good collaborator, "As seen in Figure 5.4 ... the general
  trend of higher DOF outperforming lower DOF seem to be consistent although oscillating"):
  Fig. 5.4 evaluates the policy during training with the training partner (P = 1, D = 0.2,
  v = 1) from a standard start, so the rule ranks the ``one`` regime's evaluation curves:
  Spearman's rank correlation between DOF and the curve's height (mean over its points after
  the initial one) is at least 0.8 (Σd² ≤ 4 over five DOFs: one adjacent swap gives 0.9, two
  disjoint ones 0.8). The same correlation for the curve's last point, the mean training
  return (all training episodes, random starts) and the mean grid return is reported.
- **one_6dof_every_cell** (§5.1.4, "The six DOF agent perform on par with the baseline or
  better for each combination of P and D"): every cell of ``one`` at 6 DOF has a seed-mean
  return of at least PD alone minus two standard errors (over seeds) of that cell.
- **bad_hurts** (§5.1.4, "a poorly chosen training partner does have a negative effect"):
  at 4 or more of the 5 DOFs, ``bad``'s mean grid return is below the mean of ``one`` and
  ``good`` by more than two standard errors. The same difference against ``good`` alone on
  the grids at v = ±1.5 (§4.3.1's speeds, both trained over them) is reported beside it.
- **all_bimodal_in_D** (§5.1.4, all collaborators: bimodal distributions "related to the D
  parameter value"): at 3 or more DOFs, the 100 cell returns of ``all`` have Sarle's
  bimodality coefficient above 5/9 (the value of a uniform distribution) and D explains
  more of the between-cell variance than P (eta², a one-way split by column vs by row).
  The thesis reads this off the policies' returns alone; the same statistics of the PD
  collaborator alone are reported next to them, since a split along D that the
  collaborator already has is not the policy's doing.
- **robot_robot_worse** (§5.1.5, "two robots ... performs worse than the one acting alone in
  four and five DOF"): ``robot_robot``'s return is below the ``none`` 5-DOF policy's
  return alone (human still), by more than two standard errors (the 5-DOF reading;
  the same difference against ``none`` at 4 DOF is reported alongside).
- **more_info_no_gain**, **more_info_text_no_gain** (§5.1.6, "no major improvement of the
  reward"), once per reading of §4.3.4: ``more_info`` (the Fig. 5.17 caption: the good ranges)
  against ``good`` at 5 DOF, and ``more_info_text`` (the text: P = 1, D = 0.2) against ``one``; each
  holds when the mean grid return exceeds its reference by less than 5 % of the reference's.
  A variant that is worse by more than two standard errors also satisfies this one-sided
  rule; the numbers say so (``worse_beyond_2se``) rather than hide it.
"""

from __future__ import annotations

import math

import numpy as np

from jaxrl_hrc.engine.store.results import _mean_sem
from jaxrl_hrc.studies.hrc.stats import bimodality_coefficient, eta_squared, spearman

PD_DOFS = (2, 3, 4, 5, 6)
SE_FACTOR = 2.0


def _runs(summary) -> dict:
    return {(r["variant"], r["extra"]["dof"]): r for r in summary["runs"]}


def _result(claim, thesis, rule, verdict, numbers) -> dict:
    return {"claim": claim, "thesis": thesis, "rule": rule, "verdict": verdict, "numbers": numbers}


def _missing(claim, thesis, rule, keys) -> dict:
    return _result(claim, thesis, rule, "not run", {"missing": [f"{v}@{d}" for v, d in keys]})


def _diff_verdict(diff, se, want_negative: bool) -> str:
    """'holds' when diff has the wanted sign beyond SE_FACTOR standard errors."""
    if abs(diff) <= SE_FACTOR * se:
        return "inconclusive"
    return "holds" if (diff < 0) == want_negative else "does not hold"


def _seed_means(run) -> np.ndarray:
    return np.asarray(run["extra"]["seed_grid_return_mean"], np.float64)


def _mean_diff(a, b) -> tuple[float, float]:
    """mean(a) - mean(b) and its standard error (independent seeds)."""
    return float(np.mean(a) - np.mean(b)), math.hypot(_mean_sem(a)[1], _mean_sem(b)[1])


def _lookup(summary, claim, thesis, rule, need):
    """(runs by (variant, DOF), None) or (None, the 'not run' result naming what is missing)."""
    runs = _runs(summary)
    missing = [k for k in need if k not in runs]
    return (None, _missing(claim, thesis, rule, missing)) if missing else (runs, None)


def _alone_seed_means(run) -> np.ndarray:
    return np.asarray(run["extra"]["alone_returns"], np.float64).mean(-1)


def _curve(run):
    """The run's evaluation curve entry (``summary.curve_entry``) or None."""
    return run["extra"].get("eval_curve")


def _paired_rise(curve) -> tuple[float, float]:
    """Mean over seeds of (last point - initial point) and its s.e. (paired)."""
    c = np.asarray(curve["seed_curves"], np.float64)
    return _mean_sem(c[:, -1] - c[:, 0])


def check_robot_alone(summary) -> dict:
    thesis = "§5.1.3: the robot alone at 4-5 DOF matches or beats the best PD alone"
    rule = "none@4 and none@5 return alone (human still) >= 0.98 x best PD-alone cell"
    runs, missing = _lookup(summary, "robot_alone", thesis, rule, [("none", 4), ("none", 5)])
    if missing:
        return missing
    best = float(np.max(summary["pd_alone"]["grid_return_mean"]))
    alone = {d: runs[("none", d)]["extra"]["alone_return_mean"] for d in (4, 5)}
    ok = all(a >= 0.98 * best for a in alone.values())
    return _result(
        "robot_alone",
        thesis,
        rule,
        "holds" if ok else "does not hold",
        {"best_pd_alone": best, **{f"none@{d}_alone": a for d, a in alone.items()}},
    )


def _no_curves(claim, thesis, rule, keys) -> dict:
    return _result(claim, thesis, rule, "not run", {"missing": [f"eval_curve of {v}@{d}" for v, d in keys]})


def check_none_learns(summary) -> dict:
    thesis = "§5.1.3 (Fig. 5.2): trained alone, the evaluated return rises with training at every DOF"
    rule = "at all 5 DOFs: none's evaluation curve, last point - initial point > 2 s.e. (paired over seeds)"

    def judge(runs, d):
        curve = _curve(runs[("none", d)])
        if curve is None:
            return None, "eval_curve of none"
        rise, se = _paired_rise(curve)
        ok = rise > SE_FACTOR * se
        return ok, {"initial": curve["initial_mean"], "final": curve["final_mean"], "rise": rise, "se": se, "holds": ok}

    return _per_dof(summary, "none_learns", thesis, rule, ("none",), 5, judge)


def check_none_dof_trend(summary) -> dict:
    thesis = "§5.1.3 (Fig. 5.2): trained alone, the average return rises with DOF, except at six DOF"
    rule = "Spearman rho(DOF 2-5, height of none's evaluation curve) >= 0.8; 6 DOF reported"
    keys = [("none", d) for d in PD_DOFS]
    runs, missing = _lookup(summary, "none_dof_trend", thesis, rule, keys[:4])
    if missing:
        return missing
    present = [k for k in keys if k in runs and _curve(runs[k]) is not None]
    if any(k not in present for k in keys[:4]):
        return _no_curves("none_dof_trend", thesis, rule, [k for k in keys[:4] if k not in present])
    height = {k[1]: _curve(runs[k])["auc_mean"] for k in present}
    rho = spearman(PD_DOFS[:4], [height[d] for d in PD_DOFS[:4]])
    numbers = {"rho_dof2_5": rho, **{f"none@{d}_curve_mean": h for d, h in height.items()}}
    return _result("none_dof_trend", thesis, rule, "holds" if rho >= 0.8 - 1e-9 else "does not hold", numbers)


def check_one_dof_trend(summary) -> dict:
    thesis = "§5.1.4 (Fig. 5.4): trained with one good collaborator, higher DOF does better"
    rule = "Spearman rho(DOF, height of one's evaluation curve with its partner) >= 0.8 over DOF 2-6"
    keys = [("one", d) for d in PD_DOFS]
    runs, missing = _lookup(summary, "one_dof_trend", thesis, rule, keys)
    if missing:
        return missing
    curves = [_curve(runs[k]) for k in keys]
    if any(c is None for c in curves):
        return _no_curves("one_dof_trend", thesis, rule, [k for k, c in zip(keys, curves) if c is None])
    height = [c["auc_mean"] for c in curves]
    rho = spearman(PD_DOFS, height)
    grid = [runs[k]["final_return_mean"] for k in keys]
    numbers = {
        "rho": rho,
        "rho_last_point": spearman(PD_DOFS, [c["final_mean"] for c in curves]),
        "rho_grid_mean": spearman(PD_DOFS, grid),
        **{f"one@{d}_curve_mean": h for d, h in zip(PD_DOFS, height)},
        **{f"one@{d}_grid_mean": g for d, g in zip(PD_DOFS, grid)},
    }
    train = [runs[k].get("auc_mean") for k in keys]
    if all(t is not None and math.isfinite(t) for t in train):
        numbers["rho_training_episodes"] = spearman(PD_DOFS, train)
    # (the tolerance: rho of exactly 0.8 comes out as 0.7999... in floating point)
    return _result("one_dof_trend", thesis, rule, "holds" if rho >= 0.8 - 1e-9 else "does not hold", numbers)


def check_one_6dof_every_cell(summary) -> dict:
    thesis = "§5.1.4: trained with one good collaborator, 6 DOF is on par with or better than PD alone in every cell"
    rule = "every cell of one@6: seed-mean return >= PD alone - 2 s.e. (over seeds)"
    runs, missing = _lookup(summary, "one_6dof_every_cell", thesis, rule, [("one", 6)])
    if missing:
        return missing
    ex = runs[("one", 6)]["extra"]
    mean = np.asarray(ex["grid_return_mean"], np.float64)
    sem = np.asarray(ex["grid_return_sem"], np.float64)
    pd = np.asarray(summary["pd_alone"]["grid_return_mean"], np.float64)
    on_par = mean >= pd - SE_FACTOR * sem
    return _result(
        "one_6dof_every_cell",
        thesis,
        rule,
        "holds" if on_par.all() else "does not hold",
        {
            "cells_on_par_or_better": int(on_par.sum()),
            "cells": int(on_par.size),
            "frac_strictly_improved": float(ex["frac_cells_improved"]),
            "worst_relative": float((mean - pd).min()),
        },
    )


def _count_verdict(n_hold: int, n_missing: int, need: int) -> str:
    """A rule "at >= need of the DOFs" on the DOFs present: decided once the missing ones can no
    longer change it (``need`` reached, or out of reach even if every missing DOF held)."""
    if n_hold >= need:
        return "holds"
    if n_hold + n_missing < need:
        return "does not hold"
    return "not run"


def _per_dof(summary, claim, thesis, rule, need_per_dof, need: int, judge) -> dict:
    """Apply ``judge(runs, dof) -> (holds, numbers)`` at every DOF whose groups are all present;
    the verdict counts them (``_count_verdict``), and the numbers name the missing groups."""
    runs = _runs(summary)
    numbers, n_hold, missing, n_missing = {}, 0, [], 0
    for d in PD_DOFS:
        absent = [(v, d) for v in need_per_dof if (v, d) not in runs]
        if absent:
            missing += [f"{v}@{d}" for v, d in absent]
            n_missing += 1
            continue
        ok, numbers[f"dof{d}"] = judge(runs, d)
        if ok is None:  # the judge lacks a figure it needs (say, an evaluation curve)
            missing.append(f"{numbers.pop(f'dof{d}')}@{d}")
            n_missing += 1
            continue
        n_hold += ok
    out = {"dofs_holding": n_hold, **numbers}
    if missing:
        out["missing"] = missing
    return _result(claim, thesis, rule, _count_verdict(n_hold, n_missing, need), out)


def check_bad_hurts(summary) -> dict:
    thesis = "§5.1.4: bad training partners hurt"
    rule = "at >= 4 of 5 DOFs, bad's mean grid return < mean(one, good) by > 2 s.e."

    def judge(runs, d):
        bad = _seed_means(runs[("bad", d)])
        ref = np.concatenate([_seed_means(runs[("one", d)]), _seed_means(runs[("good", d)])])
        diff, se = _mean_diff(bad, ref)
        v = _diff_verdict(diff, se, want_negative=True)
        numbers = {"bad": float(bad.mean()), "one_good": float(ref.mean()), "diff": diff, "se": se, "verdict": v}
        vb, vg = runs[("bad", d)]["extra"].get("v_extra"), runs[("good", d)]["extra"].get("v_extra")
        if vb and vg:  # v = +-1.5: bad against good (both trained over those speeds)
            for k, speed in enumerate(vb["v"]):
                dk, sk = _mean_diff(vb["seed_grid_return_mean"][k], vg["seed_grid_return_mean"][k])
                numbers[f"diff_vs_good_at_v{speed:+g}"] = dk
                numbers[f"se_vs_good_at_v{speed:+g}"] = sk
        return v == "holds", numbers

    return _per_dof(summary, "bad_hurts", thesis, rule, ("bad", "one", "good"), 4, judge)


def check_all_bimodal_in_d(summary) -> dict:
    thesis = "§5.1.4: training over all collaborators gives bimodal returns, split along D"
    rule = (
        "at >= 3 of 5 DOFs: bimodality coefficient of all's 100 cell returns > 5/9 and eta2(D) > eta2(P) "
        "(PD alone's own values shown for context)"
    )

    def judge(runs, d):
        grid = np.asarray(runs[("all", d)]["extra"]["grid_return_mean"], np.float64)
        bc, e_p, e_d = bimodality_coefficient(grid), eta_squared(grid, 0), eta_squared(grid, 1)
        ok = bool(bc > 5 / 9 and e_d > e_p)
        return ok, {"bimodality": bc, "eta2_P": e_p, "eta2_D": e_d, "holds": ok}

    out = _per_dof(summary, "all_bimodal_in_D", thesis, rule, ("all",), 3, judge)
    pd = np.asarray(summary["pd_alone"]["grid_return_mean"], np.float64)
    out["numbers"]["pd_alone"] = {
        "bimodality": bimodality_coefficient(pd),
        "eta2_P": eta_squared(pd, 0),
        "eta2_D": eta_squared(pd, 1),
    }
    return out


def check_robot_robot_worse(summary) -> dict:
    thesis = "§5.1.5: one agent driving both arms (robot-robot) is worse than one 5-DOF robot alone"
    rule = "robot_robot return < none@5 return alone (human still) by > 2 s.e."
    runs, missing = _lookup(summary, "robot_robot_worse", thesis, rule, [("robot_robot", 5), ("none", 5)])
    if missing:
        return missing
    rr, alone = _alone_seed_means(runs[("robot_robot", 5)]), _alone_seed_means(runs[("none", 5)])
    diff, se = _mean_diff(rr, alone)
    numbers = {"robot_robot": float(rr.mean()), "none@5_alone": float(alone.mean()), "diff": diff, "se": se}
    if ("none", 4) in runs:  # §5.1.5 names four DOF too; the rule checked is the 5-DOF one
        d4, se4 = _mean_diff(rr, _alone_seed_means(runs[("none", 4)]))
        numbers.update(
            {
                "none@4_alone": float(_alone_seed_means(runs[("none", 4)]).mean()),
                "diff_vs_none@4": d4,
                "se_vs_none@4": se4,
            }
        )
    return _result("robot_robot_worse", thesis, rule, _diff_verdict(diff, se, want_negative=True), numbers)


def _no_gain(summary, claim, thesis, variant, ref) -> dict:
    rule = f"{variant}@5 mean grid return - {ref}@5 < 5 % of {ref}@5"
    runs, missing = _lookup(summary, claim, thesis, rule, [(variant, 5), (ref, 5)])
    if missing:
        return missing
    mi, base = _seed_means(runs[(variant, 5)]), _seed_means(runs[(ref, 5)])
    diff, se = _mean_diff(mi, base)
    numbers = {
        variant: float(mi.mean()),
        ref: float(base.mean()),
        "diff": diff,
        "se": se,
        "worse_beyond_2se": bool(diff < -SE_FACTOR * se),
    }
    return _result(claim, thesis, rule, "holds" if diff < 0.05 * abs(base.mean()) else "does not hold", numbers)


def check_more_info_no_gain(summary) -> dict:
    thesis = "§5.1.6, Fig. 5.17 caption (good ranges): more information brings no major gain"
    return _no_gain(summary, "more_info_no_gain", thesis, "more_info", "good")


def check_more_info_text_no_gain(summary) -> dict:
    thesis = "§5.1.6, §4.3.4 text (P = 1, D = 0.2): more information brings no major gain"
    return _no_gain(summary, "more_info_text_no_gain", thesis, "more_info_text", "one")


CHECKS = (
    check_robot_alone,
    check_none_learns,
    check_none_dof_trend,
    check_one_dof_trend,
    check_one_6dof_every_cell,
    check_bad_hurts,
    check_all_bimodal_in_d,
    check_robot_robot_worse,
    check_more_info_no_gain,
    check_more_info_text_no_gain,
)


def check_claims(summary) -> list[dict]:
    """Every claim's verdict and numbers, in the thesis's order."""
    return [check(summary) for check in CHECKS]
