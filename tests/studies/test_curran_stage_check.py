"""The transfer-rule check (``jaxrl_hrc.studies.curran.stage_check``) on a quick IDRRL config."""

from pathlib import Path

import pytest

from jaxrl_hrc.studies.curran.stage_check import check

ROOT = Path(__file__).resolve().parents[2]
QUICK = ROOT / "configs" / "quick" / "authors" / "curran_mc3d_fig3.yaml"
SHORT = [
    "env.params.max_steps=50",  # 50-step episodes: 60 of them in 3,000 steps
    "static.total_steps=3000",
    "static.steps_per_update=1500",
    "static.backend=xla",
    "static.max_stage_episodes=2",  # every stage is forced to hand over after 2 episodes
]


@pytest.mark.slow
def test_stage_check_reports_the_forced_transfers(tmp_path, monkeypatch):
    monkeypatch.setenv("JAXRL_HRC_CACHE", str(tmp_path))
    record = check(QUICK, "idrrl_random", seeds=2, overrides=SHORT)
    assert record["seeds"] == 2 and len(record["final_stage"]) == 2
    for episodes, switches, final, per_stage in zip(
        record["episodes"], record["switch_episode"], record["final_stage"], record["return_per_stage"]
    ):
        assert episodes >= 5
        # the quick config has two stages (d = 2, then the full state): the switch after episode 2
        assert final == 1 and switches == [2]
        assert sorted(per_stage) == [0, 1] and all(-50.0 <= r <= 0.0 for r in per_stage.values())
    assert all(0.0 <= s <= 1.0 for s in record["converged_share"])
