"""A Keepaway study cut short continues from its checkpoint: the config check, the atomic
round trip, and (slow) a cut-and-resumed run equal to an uninterrupted one."""

import json

import numpy as np
import pytest

from jaxrl_hrc.studies.keepaway import config
from jaxrl_hrc.studies.keepaway.resume import Checkpoints


def test_checkpoints_round_trip_and_refuse_another_config(tmp_path):
    cfg = config.parse({"kind": "keepaway", "runs": 2})
    ck = Checkpoints(tmp_path, cfg)
    assert ck.load("td") is None
    ck.save("td", {"dsum": np.arange(3.0), "lps": ({"q": np.ones((2, 2))},)})
    ck.save("td", {"dsum": np.arange(4.0), "lps": ({"q": np.ones((2, 2))},)})  # the first kept as .prev
    assert (tmp_path / "td.pkl.prev").exists()
    np.testing.assert_array_equal(ck.load("td")["dsum"], np.arange(4.0))
    capped = config.parse({"kind": "keepaway", "runs": 2, "max_wall_s": 5.0, "evolution": {"max_wall_s": 3.0}})
    assert Checkpoints(tmp_path, capped).load("td") is not None  # the caps may change
    other = config.parse({"kind": "keepaway", "runs": 2, "hours": 10.0, "srl2": {"iters": 3}})
    with pytest.raises(ValueError, match=r"hours, srl2\.iters"):
        Checkpoints(tmp_path, other).load("td")


OVERRIDES = [
    "variants=[always_hold,cmac,evolution]",
    "runs=2",
    "hours=0.03",
    "curve_points=3",
    "final_points=1",
    "evolution.hours=0.02",
    "evolution.population=4",
    "evolution.n_elite=1",
    "evolution.episodes=1",
    "games_per_run=2",
    "plots=false",
]


@pytest.mark.slow
def test_a_cut_run_resumes_to_the_uninterrupted_result(tmp_path):
    from jaxrl_hrc.engine.runner import run_config

    quick = "configs/quick/keepaway.yaml"
    whole = run_config(quick, tmp_path / "whole", overrides=OVERRIDES, show_progress=False)
    # a 1e-9 s cap stops each phase after its first point / generation, as a time limit would
    cut = run_config(
        quick,
        tmp_path / "cut",
        overrides=OVERRIDES + ["max_wall_s=1e-9", "evolution.max_wall_s=1e-9"],
        show_progress=False,
    )
    partial = json.loads((tmp_path / "cut" / "curves.json").read_text())["curves"]
    assert np.shape(partial["cmac"]["duration"]) == (2, 1) and np.shape(partial["evolution"]["duration"])[1] == 1
    assert cut["runs"][1]["extra"]["hours_trained"] < whole["runs"][1]["extra"]["hours_trained"]
    again = run_config(quick, tmp_path / "cut", overrides=OVERRIDES, show_progress=False)
    for a, b in zip(again["runs"], whole["runs"]):
        assert a["variant"] == b["variant"]
        assert a["final_return_mean"] == pytest.approx(b["final_return_mean"], rel=1e-6)
        assert a["extra"]["episodes"] == b["extra"]["episodes"]
