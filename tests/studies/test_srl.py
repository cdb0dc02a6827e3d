"""The SRL study kind (jaxrl_hrc.studies.srl): config validation before anything compiles, the
claims' verdicts on hand-made runs, the report's merge, and a quick twin end to end (slow)."""

import json
from pathlib import Path

import numpy as np
import pytest

from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.engine.runner import load_any
from jaxrl_hrc.studies.srl import claims, report
from jaxrl_hrc.studies.srl.config import parse_srl_study
from jaxrl_hrc.studies.srl.rl import final_figures

ROOT = Path(__file__).resolve().parents[2]
BASE = {"kind": "srl", "table": "dimension", "values": [1, 2]}


@pytest.mark.parametrize(
    "change, key",
    [
        ({"table": "colour"}, "table"),
        ({"values": [0]}, "values"),
        ({"table": "network", "values": [4]}, "values"),
        ({"table": "sample_quality", "values": ["ppo_1e7"]}, "values"),
        ({"tasks": ["CartPole"]}, "tasks"),
        ({"srl": {"objectives": ["autoencoder"], "colour": 1}}, "srl.colour"),
        ({"rl": {"algos": ["a2c"]}}, "rl.algos"),
        ({"rl": {"inputs": ["depth"]}}, "rl.inputs"),
        ({"rl": {"ppo": {"static": {"num_envs": 0}}}}, "rl.ppo.static.num_envs"),
        ({"dataset": {"ppo_steps": {"ppo_1e3": 0}}}, "dataset.ppo_steps.ppo_1e3"),
    ],
)
def test_bad_configs_fail_naming_the_key(change, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_srl_study({**BASE, **change})


def test_table_axis_sets_the_spec():
    cfg = load_any(ROOT / "configs" / "srl_table3.yaml")[1]
    assert [cfg.spec_for(v).conv_config for v in cfg.values] == [1, 2, 3]
    assert {cfg.spec_for(v).state_dim for v in cfg.values} == {200}
    cfg = load_any(ROOT / "configs" / "srl_table5.yaml")[1]
    assert [cfg.sampling_for(v) for v in cfg.values] == list(cfg.values)
    assert load_any(ROOT / "configs" / "srl_table4.yaml")[1].spec_for(50).state_dim == 50


def test_final_figures_take_the_last_recorded_episodes():
    m = {"episode_return": [[1.0, 2.0, 3.0, 4.0, 0.0], [5.0, 0.0, 0.0, 0.0, 0.0]], "n_episodes": [4, 9]}
    fig = final_figures(m, 2)
    assert fig["final"].tolist() == [3.5, 0.0] and fig["auc"].tolist() == [2.5, 1.0]


def test_learning_curve_bins_episodes_by_their_end_step():
    from jaxrl_hrc.studies.srl.rl import learning_curve

    curve = learning_curve(np.array([1.0, 2.0, 3.0, 4.0, 9.0]), np.array([10, 60, 70, 199, 5]), 4, 200, bins=4)
    np.testing.assert_array_equal(curve, [1.0, 2.5, np.nan, 4.0])  # the fifth episode is beyond n


def _run(task, value, final, sem, auc=0.0, gtc=(0.5, 0.5), per_seed=None, axis="state_dim"):
    extra = {"input": "srl", "algo": "ppo", axis: value, "gtc": list(gtc), "gtc_mean": sum(gtc) / len(gtc)}
    extra["final_per_seed"] = per_seed or [final - sem, final + sem]
    return {
        "env": task,
        "final_return_mean": final,
        "final_return_sem": sem,
        "auc_mean": auc,
        "auc_sem": 1.0,
        "extra": extra,
    }


def test_dimension_claims_on_hand_made_runs():
    one, two = "MobileRobot1D", "MobileRobot2D"
    runs = [
        _run(one, 1, 230, 3, auc=200),
        _run(one, 2, 238, 3, auc=210),
        _run(one, 20, 236, 4, auc=150),
        _run(one, 200, 237, 4, auc=140),
        _run(two, 1, 10, 5, gtc=(0.2,) * 4),
        _run(two, 4, 220, 10, gtc=(0.6,) * 4),
        _run(two, 50, 215, 10, gtc=(0.5,) * 4),
    ]
    out = claims.dimension_claims(runs)
    assert "small state dimension" in out[0]["claim"] and out[0]["holds"] is True  # auc 205 vs 145
    assert "harder task" in out[1]["claim"] and out[1]["holds"] is True  # dim 1 (10) below dims 4 and 50
    thresholds = [c for c in claims.dimension_claims(runs) if "threshold" in c["claim"]]
    assert [c["holds"] for c in thresholds] == [True, True]
    runs[5] = _run(two, 4, 120, 5)  # dims 4 and 50 now far apart on the 2D task
    assert [c["holds"] for c in claims.dimension_claims(runs) if "threshold" in c["claim"]] == [True, False]


def test_sample_and_indicator_claims():
    s = "sampling"
    runs = [
        _run("A", "random", 200, 1, per_seed=[199, 201], axis=s),
        _run("A", "ppo_1e3", 210, 9, per_seed=[201, 219], axis=s),
        _run("B", "random", 150, 1, per_seed=[149, 151], axis=s),
        _run("B", "ppo_1e3", 100, 5, per_seed=[95, 105], axis=s),
    ]
    stable, order = claims.sample_claims(runs)
    assert stable["holds"] is True and order["holds"] is True  # random first on B, second on A
    runs[0]["extra"]["final_per_seed"] = [150, 250]
    assert claims.sample_claims(runs)[0]["holds"] is False
    rs = [_run("A", d, f, 1, gtc=(g,)) for d, f, g in [(1, 10, 0.2), (2, 50, 0.5), (3, 90, 0.9)]]
    assert claims.gtc_indicator(rs)["holds"] is True
    rs[0]["final_return_mean"] = 100
    rs[2]["final_return_mean"] = 5
    assert claims.gtc_indicator(rs)["holds"] is False
    assert claims.gtc_indicator(rs[:2])["holds"] is None


def test_report_merges_parts_and_recomputes_claims():
    part = lambda task, v, f: {
        "experiment": "t4",
        "device": "cpu",
        "wall_s": 10.0 + f,
        "table": "dimension",
        "config": {"tasks": [task], "values": [v]},
        "runs": [dict(_run(task, v, f, 1), variant=f"state_dim={v}/ppo")],
    }
    for r in (p := [part("MobileRobot1D", 2, 200), part("MobileRobot1D", 20, 100)]):
        r["runs"][0]["extra"]["srl_timing"] = {"images_per_s": 1.0}
        r["runs"][0]["extra"]["knn_mse"] = 0.1
    merged = report.merge(p, "cmd")
    assert merged["wall_s"] == 210.0 and len(merged["runs"]) == 2 and merged["command"] == "cmd"
    (thr,) = [c for c in merged["claims"]["dimension"] if "threshold" in c["claim"]]
    assert thr["holds"] is False  # the two parts' dims 2 and 20 differ: judged across parts
    text = report.markdown(merged)
    assert "Table 4" in text and "| MobileRobot1D | 20 | ppo |" in text and "does not hold" in text


@pytest.mark.slow
def test_quick_sample_quality_twin_runs_end_to_end(tmp_path):
    import jaxrl_hrc

    summary = jaxrl_hrc.run_experiment(str(ROOT / "configs/quick/srl_table5.yaml"), tmp_path, show_progress=False)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert [r["variant"] for r in on_disk["runs"]] == ["sampling=random/ppo", "sampling=ppo_1e3/ppo"]
    for r in on_disk["runs"]:
        assert r["n_seeds"] == 2 and len(r["extra"]["gtc"]) == 2 and 0 <= r["extra"]["gtc_mean"] <= 1
        assert (
            r["extra"]["srl_timing"]["images_per_s"] > 0
            and r["extra"]["dataset"]["behaviour_ppo_steps"]["ppo_1e3"] == 512
        )
    assert summary["claims"] and (tmp_path / "srl.json").is_file()
