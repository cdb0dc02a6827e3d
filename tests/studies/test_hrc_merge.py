"""Merging seed batches of the ball-table suite (jaxrl_hrc.studies.hrc.merge): the array and summary arithmetic."""

import numpy as np
import pytest
import yaml

from jaxrl_hrc.studies.hrc.merge import _combine_runs, _configs, _per_regime
from jaxrl_hrc.studies.hrc.suite_config import parse_suite


def test_per_regime_keeps_regime_major_order_with_the_batches_seeds_in_turn():
    # 2 regimes; batch 1 has seeds 0-1, batch 2 seed 2; entries tagged regime * 10 + seed
    a = np.array([0, 1, 10, 11])[:, None] * np.ones((1, 3))
    b = np.array([2, 12])[:, None] * np.ones((1, 3))
    out = _per_regime([a, b], [2, 1], 2)
    assert out.shape == (6, 3) and out[:, 0].tolist() == [0, 1, 2, 10, 11, 12]


def test_combined_training_figures_are_seed_weighted():
    def entry(m, se, init):
        return {
            "final_return_mean": m,
            "final_return_sem": se,
            "auc_mean": m,
            "auc_sem": se,
            "n_seeds": 1,
            "extra": {"initial_return_mean": init, "n_nan_flagged": 1},
        }

    runs = _combine_runs([[entry(100.0, 3.0, 10.0)], [entry(200.0, 4.0, 40.0)]], [3, 1])
    r = runs[0]
    assert r["n_seeds"] == 4 and r["final_return_mean"] == pytest.approx(125.0)
    assert r["final_return_sem"] == pytest.approx(np.hypot(3 * 3.0, 1 * 4.0) / 4)
    assert r["extra"]["initial_return_mean"] == pytest.approx(17.5) and r["extra"]["n_nan_flagged"] == 2


def test_batches_must_share_the_config_and_follow_each_other(tmp_path):
    def part(name, **over):
        d = tmp_path / name
        d.mkdir()
        cfg = parse_suite(dict({"dofs": [2], "regimes": ["none"]}, **over))
        (d / "suite_config.yaml").write_text(yaml.safe_dump(cfg.resolved()))
        return d

    a, b = part("a", seeds=3), part("b", seeds=2, seed_offset=3)
    assert [c.seeds for c in _configs([a, b])] == [3, 2]
    with pytest.raises(ValueError, match="seeds start at 0, expected 5"):
        _configs([b, a])
    c = part("c", seeds=2, seed_offset=3, eval={"trials": 3})
    with pytest.raises(ValueError, match="differs .* in more than seeds"):
        _configs([a, c])
