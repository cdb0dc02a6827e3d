"""The thesis-claim checks (jaxrl_hrc.studies.hrc.claims) and hrc.md rendering on hand-built summaries."""

import numpy as np
import pytest
from scipy import stats

from jaxrl_hrc.studies.hrc import claims
from jaxrl_hrc.studies.hrc.report import render

P = np.linspace(0.1, 1.25, 10)
D = np.linspace(0.1, 1.1, 10)
PD_GRID = 200.0 + 100.0 * np.outer(np.ones(10), np.linspace(-1, 1, 10))  # 100..300 along D


def curve(seed_curves):
    """An ``extra.eval_curve`` entry (summary.curve_entry) from per-seed curves [S, K]."""
    c = np.asarray(seed_curves, np.float64)
    return {
        "steps": list(range(c.shape[1])),
        "mean": c.mean(0).tolist(),
        "sem": (c.std(0, ddof=1) / np.sqrt(c.shape[0])).tolist(),
        "seed_curves": c.tolist(),
        "seed_auc": c[:, 1:].mean(1).tolist(),
        "auc_mean": float(c[:, 1:].mean()),
        "final_mean": float(c[:, -1].mean()),
        "initial_mean": float(c[:, 0].mean()),
        "starts": 10,
    }


def rising(height, rise=100.0):
    """Three seeds' curves from height - rise to height (initial point, then 4 points)."""
    return [[height - rise + k, height - 5 + k, height + k, height - 2 + k, height + k] for k in (-1, 0, 1)]


def run(variant, dof, grid_seeds, alone_seeds=(300.0, 300.0, 300.0), auc=None, eval_curve=None):
    """A summary run as jaxrl_hrc.studies.hrc.summary.regime_run writes it, from per-seed grids [S, 10, 10]
    (``auc``: the mean training return; by default the mean grid return; ``eval_curve``: per-seed
    evaluation curves [S, K])."""
    g = np.asarray(grid_seeds, np.float64)
    mean = g.mean(0)
    sem = g.std(0, ddof=1) / np.sqrt(g.shape[0])
    alone = np.asarray(alone_seeds, np.float64)
    return {
        "variant": variant,
        "n_seeds": g.shape[0],
        "final_return_mean": float(mean.mean()),
        "auc_mean": float(mean.mean()) if auc is None else float(auc),
        "final_return_sem": float(g.mean((1, 2)).std(ddof=1) / np.sqrt(g.shape[0])),
        "extra": {
            "dof": dof,
            "grid_return_mean": mean.tolist(),
            "grid_return_sem": sem.tolist(),
            "frac_cells_improved": float((mean > PD_GRID).mean()),
            "seed_grid_return_mean": g.mean((1, 2)).tolist(),
            "return_min": float(mean.min()),
            "return_max": float(mean.max()),
            "return_mean": float(mean.mean()),
            "alone_return_mean": float(alone.mean()),
            "alone_return_sem": float(alone.std(ddof=1) / np.sqrt(alone.size)),
            "alone_returns": [[a, a] for a in alone],
            **({"eval_curve": curve(eval_curve)} if eval_curve is not None else {}),
        },
    }


def seeds_of(level, spread=1.0):
    """Three per-seed grids: PD_GRID shifted by ``level`` plus a small per-seed offset."""
    return np.stack([PD_GRID + level + spread * k for k in (-1, 0, 1)])


def summary(runs):
    return {
        "runs": runs,
        "device": "test",
        "stages_s": {"pd_alone": 1.0},
        "pd_alone": {"grid_return_mean": PD_GRID.tolist(), "trials_per_cell": 10, "v_rad_per_s": 1.0},
        "missing_groups": [],
    }


def by_name(results):
    return {r["claim"]: r for r in results}


def test_spearman_and_eta_squared_by_hand():
    assert claims.spearman([2, 3, 4, 5, 6], [1, 2, 3, 4, 5]) == pytest.approx(1.0)
    assert claims.spearman([2, 3, 4, 5, 6], [5, 4, 3, 2, 1]) == pytest.approx(-1.0)
    # one adjacent swap among five: 1 - 6*2/(5*24) = 0.9
    assert claims.spearman([2, 3, 4, 5, 6], [1, 3, 2, 4, 5]) == pytest.approx(0.9)
    assert claims.spearman([1, 2, 3, 4], [1, 1, 2, 2]) == pytest.approx(stats.spearmanr([1, 2, 3, 4], [1, 1, 2, 2])[0])
    assert claims.eta_squared(PD_GRID, axis=1) == pytest.approx(1.0)  # varies along D only
    assert claims.eta_squared(PD_GRID, axis=0) == pytest.approx(0.0)
    g = np.add.outer(np.arange(10.0), 2 * np.arange(10.0))  # P adds var 8.25, D adds 4 x 8.25
    assert claims.eta_squared(g, 0) == pytest.approx(0.2) and claims.eta_squared(g, 1) == pytest.approx(0.8)


def test_bimodality_coefficient_matches_scipy_moments():
    rng = np.random.default_rng(0)
    x = rng.normal(size=50)
    g, k = stats.skew(x, bias=False), stats.kurtosis(x, bias=False)
    n = x.size
    assert claims.bimodality_coefficient(x) == pytest.approx((g**2 + 1) / (k + 3 * (n - 1) ** 2 / ((n - 2) * (n - 3))))
    assert claims.bimodality_coefficient(rng.normal(size=5000)) < 5 / 9  # normal: about 1/3
    two = np.concatenate([rng.normal(0, 1, 500), rng.normal(10, 1, 500)])
    assert claims.bimodality_coefficient(two) > 0.8


NONE_HEIGHT = dict(zip(claims.PD_DOFS, (200.0, 250.0, 300.0, 330.0, 310.0)))  # rises to 5 DOF, 6 lower


def full_runs(one_levels=(-50, -20, 0, 10, 30), bad_level=-80, all_grid=None):
    runs = []
    for i, d in enumerate(claims.PD_DOFS):
        none_curve = rising(NONE_HEIGHT[d])
        runs.append(run("none", d, seeds_of(0), alone_seeds=(320.0, 322.0, 324.0), eval_curve=none_curve))
        runs.append(run("one", d, seeds_of(one_levels[i]), eval_curve=rising(250.0 + one_levels[i])))
        runs.append(run("good", d, seeds_of(one_levels[i])))
        runs.append(run("bad", d, seeds_of(bad_level)))
        runs.append(
            run(
                "all",
                d,
                np.stack([all_grid] * 3) + np.arange(3)[:, None, None] if all_grid is not None else seeds_of(0),
            )
        )
    runs.append(run("robot_robot", 5, seeds_of(0), alone_seeds=(250.0, 255.0, 260.0)))
    runs.append(run("more_info", 5, seeds_of(one_levels[3] + 2)))
    runs.append(run("more_info_text", 5, seeds_of(one_levels[3] - 30)))
    return runs


def test_every_claim_holds_on_a_summary_built_to_satisfy_it():
    two_zones = np.where(D[None, :] <= 0.55, 300.0, 100.0) * np.ones((10, 1))  # bimodal, split along D
    out = by_name(claims.check_claims(summary(full_runs(all_grid=two_zones))))
    assert {k: v["verdict"] for k, v in out.items()} == {k: "holds" for k in out}
    assert out["robot_alone"]["numbers"]["best_pd_alone"] == pytest.approx(300.0)
    assert out["one_dof_trend"]["numbers"]["rho"] == pytest.approx(1.0)
    assert out["bad_hurts"]["numbers"]["dofs_holding"] == 5
    assert out["robot_robot_worse"]["numbers"]["diff"] == pytest.approx(255.0 - 322.0)
    assert out["robot_robot_worse"]["numbers"]["diff_vs_none@4"] == pytest.approx(255.0 - 322.0)
    # the collaborator's own statistics come with the bimodality verdict: PD_GRID is a ramp in D
    pd = out["all_bimodal_in_D"]["numbers"]["pd_alone"]
    assert pd["eta2_D"] == pytest.approx(1.0) and pd["eta2_P"] == pytest.approx(0.0)
    assert out["more_info_no_gain"]["numbers"]["worse_beyond_2se"] is False
    assert out["more_info_text_no_gain"]["numbers"]["worse_beyond_2se"] is True  # 30 below one@5
    assert out["none_learns"]["numbers"]["dofs_holding"] == 5
    assert out["none_learns"]["numbers"]["dof2"]["rise"] == pytest.approx(100.0)
    assert out["none_dof_trend"]["numbers"]["rho_dof2_5"] == pytest.approx(1.0)
    assert out["none_dof_trend"]["numbers"]["none@6_curve_mean"] == pytest.approx(310.0 - 1.75)


def _with_one_curves(runs, heights):
    return [
        run("one", r["extra"]["dof"], seeds_of(0), eval_curve=rising(heights[r["extra"]["dof"]]), auc=r["auc_mean"])
        if r["variant"] == "one"
        else r
        for r in runs
    ]


def test_dof_trend_ranks_the_evaluation_curves_not_the_grid():
    """Fig. 5.4 evaluates the policy during training with its partner: the DOF trend reads the
    `one` regime's evaluation curves, whatever the grid means or the training episodes do."""
    falling = dict(zip(claims.PD_DOFS, (300.0, 290.0, 280.0, 270.0, 260.0)))
    runs = [dict(r, auc_mean=400.0 - i) if r["variant"] == "one" else r for i, r in enumerate(full_runs())]
    runs = _with_one_curves(runs, falling)
    runs = [r if r["variant"] != "one" else dict(r, final_return_mean=r["extra"]["dof"]) for r in runs]
    out = by_name(claims.check_claims(summary(runs)))["one_dof_trend"]
    assert out["verdict"] == "does not hold"
    assert out["numbers"]["rho"] == pytest.approx(-1.0) and out["numbers"]["rho_grid_mean"] == pytest.approx(1.0)
    assert out["numbers"]["rho_last_point"] == pytest.approx(-1.0)
    # two disjoint adjacent swaps (sum d^2 = 4) still hold; without evaluation curves: not run
    swapped = dict(zip(claims.PD_DOFS, (2.0, 1.0, 4.0, 3.0, 5.0)))
    out = by_name(claims.check_claims(summary(_with_one_curves(runs, swapped))))["one_dof_trend"]
    assert out["numbers"]["rho"] == pytest.approx(0.8) and out["verdict"] == "holds"
    runs = [run("one", r["extra"]["dof"], seeds_of(0)) if r["variant"] == "one" else r for r in runs]
    out = by_name(claims.check_claims(summary(runs)))["one_dof_trend"]
    assert out["verdict"] == "not run" and out["numbers"]["missing"][0] == "eval_curve of one@2"


def test_none_curves_that_do_not_rise_fail_fig_5_2():
    flat = [r for r in full_runs() if not (r["variant"] == "none" and r["extra"]["dof"] == 3)]
    noisy = [[250.0 + k, 260.0, 240.0, 250.0, 250.0 - k] for k in (-1.0, 0.0, 1.0)]  # last - first: 2, 0, -2
    flat.append(run("none", 3, seeds_of(0), eval_curve=noisy))
    out = by_name(claims.check_claims(summary(flat)))
    assert out["none_learns"]["verdict"] == "does not hold" and out["none_learns"]["numbers"]["dofs_holding"] == 4
    falls = [r for r in full_runs() if r["variant"] != "none"]
    falls += [run("none", d, seeds_of(0), eval_curve=rising(400.0 - 40 * d)) for d in claims.PD_DOFS]
    trend = by_name(claims.check_claims(summary(falls)))["none_dof_trend"]
    assert trend["verdict"] == "does not hold" and trend["numbers"]["rho_dof2_5"] == pytest.approx(-1.0)


def test_a_clearly_worse_more_info_is_flagged():
    runs = [r for r in full_runs() if r["variant"] != "more_info"] + [run("more_info", 5, seeds_of(10 - 40))]
    out = by_name(claims.check_claims(summary(runs)))["more_info_no_gain"]
    assert out["verdict"] == "holds" and out["numbers"]["worse_beyond_2se"] is True


def test_claims_fail_or_are_inconclusive_when_the_numbers_say_so():
    runs = full_runs(one_levels=(30, 10, 0, -20, -50), bad_level=0, all_grid=None)
    runs = [r for r in runs if r["variant"] != "robot_robot"]
    runs.append(run("robot_robot", 5, seeds_of(0), alone_seeds=(318.0, 322.0, 326.0)))  # same as none@5
    runs = [r for r in runs if r["variant"] != "more_info_text"] + [run("more_info_text", 5, seeds_of(-20 + 40))]
    runs = [r for r in runs if r["variant"] != "more_info"] + [run("more_info", 5, seeds_of(-20 + 40))]
    out = by_name(claims.check_claims(summary(runs)))
    assert out["one_dof_trend"]["verdict"] == "does not hold"  # DOF and return anti-correlated
    assert out["one_6dof_every_cell"]["verdict"] == "does not hold"  # one@6 is 50 below PD alone everywhere
    assert out["one_6dof_every_cell"]["numbers"]["worst_relative"] == pytest.approx(-50.0)
    assert out["bad_hurts"]["verdict"] == "does not hold"
    assert out["all_bimodal_in_D"]["verdict"] == "does not hold"  # a linear ramp in D is not bimodal
    assert out["robot_robot_worse"]["verdict"] == "inconclusive"
    assert out["more_info_no_gain"]["verdict"] == "does not hold"  # +40 on a mean of 180 (good@5)
    assert out["more_info_text_no_gain"]["verdict"] == "does not hold"  # the same against one@5
    pd_low = summary(runs)
    pd_low["runs"] = [r for r in runs if r["variant"] != "none"] + [
        run("none", d, seeds_of(0), alone_seeds=(250.0, 251.0, 252.0)) for d in claims.PD_DOFS
    ]
    assert by_name(claims.check_claims(pd_low))["robot_alone"]["verdict"] == "does not hold"


def test_count_rules_are_decided_on_a_partial_suite_once_the_missing_dofs_cannot_change_them():
    """bad_hurts needs 4 of 5 DOFs: with DOF 4 missing, 4 holding DOFs decide it; 3 holding leave
    it open (DOF 4 could make 4); 2 holding and 2 failing decide it against. The numbers say
    which groups were missing."""
    two_zones = np.where(D[None, :] <= 0.55, 300.0, 100.0) * np.ones((10, 1))
    runs = [r for r in full_runs(all_grid=two_zones) if r["extra"]["dof"] != 4]
    out = by_name(claims.check_claims(summary(runs)))
    assert out["bad_hurts"]["verdict"] == "holds" and out["bad_hurts"]["numbers"]["dofs_holding"] == 4
    assert out["bad_hurts"]["numbers"]["missing"] == ["bad@4", "one@4", "good@4"]
    assert out["all_bimodal_in_D"]["verdict"] == "holds" and out["all_bimodal_in_D"]["numbers"]["missing"] == ["all@4"]
    assert out["robot_alone"]["verdict"] == "not run"  # needs none@4 itself

    def bad_at(levels):  # bad's level per DOF present (one/good's level there: no worse; -80: clearly worse)
        return [
            run("bad", r["extra"]["dof"], seeds_of(levels[r["extra"]["dof"]])) if r["variant"] == "bad" else r
            for r in runs
        ]

    open_ = by_name(claims.check_claims(summary(bad_at({2: -80, 3: -80, 5: -80, 6: 30}))))["bad_hurts"]
    assert open_["verdict"] == "not run" and open_["numbers"]["dofs_holding"] == 3
    lost = by_name(claims.check_claims(summary(bad_at({2: -80, 3: -80, 5: 10, 6: 30}))))["bad_hurts"]
    assert lost["verdict"] == "does not hold" and lost["numbers"]["dofs_holding"] == 2


def test_missing_groups_are_reported_not_run_and_the_page_renders():
    runs = [run("none", 2, seeds_of(0)), run("one", 2, seeds_of(5))]
    results = by_name(claims.check_claims(summary(runs)))
    assert results["robot_alone"]["verdict"] == "not run"
    assert results["robot_alone"]["numbers"]["missing"] == ["none@4", "none@5"]
    page = render(summary(runs), "HRC", ["intro"], plots_rel="hrc_plots")
    assert "| none | 2 | 3 | 200.0 ± 0.6 | 100.0 | 300.0 |" in page
    assert "| one | 2 | 3 | 205.0 ± 0.6 |" in page and "100 %" in page
    assert "![heatmaps one](hrc_plots/heatmaps_one.png)" in page
    assert page.count("**not run**") == len(claims.CHECKS)
    assert "stages not finished" not in page
    cut = dict(summary(runs), missing_stages={"dof2": ["v_extra"]})
    assert "Evaluation stages not finished (left out): dof2: v_extra." in render(cut, "HRC", ["intro"])


def test_report_script_copies_summary_and_plots(tmp_path):
    import json

    from scripts.hrc_report import main

    src = tmp_path / "suite"
    (src / "plots").mkdir(parents=True)
    (src / "plots" / "heatmaps_none.png").write_bytes(b"png")
    (src / "hrc.json").write_text(json.dumps(summary([run("none", 2, seeds_of(0))])))
    argv = [str(src), "--results", str(tmp_path / "out"), "--title", "Ball table", "--note", "Command: x."]
    assert main(argv) == 0
    page = (tmp_path / "out" / "hrc.md").read_text()
    assert page.startswith("# Ball table\n") and "Command: x." in page
    assert (tmp_path / "out" / "hrc_plots" / "heatmaps_none.png").read_bytes() == b"png"
    with pytest.raises(SystemExit, match="no such file"):
        main([str(tmp_path / "nowhere")])
