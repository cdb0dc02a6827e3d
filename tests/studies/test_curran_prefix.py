"""Tables of a run stopped at a checkpoint (``jaxrl_hrc.studies.curran.prefix``): the prefix a killed
run reached equals the same run's finished tables up to that step."""

import signal

import numpy as np
import pyarrow.parquet as pq
import pytest

import jaxrl_hrc
from jaxrl_hrc.engine import interrupt
from jaxrl_hrc.studies.curran.prefix import write_prefix_tables

CONFIG = {
    "experiment": "prefix_test",
    "env": {"name": "MountainCar3D", "static": {"walls": "clip"}, "params": {"max_steps": 300}},
    "variants": [
        {
            "name": "q",
            "algo": "qlearning",
            "static": {
                "total_steps": 2000,
                "steps_per_update": 500,
                "n_tilings": 2,
                "tiles_per_dim": 4,
                "n_eval_episodes": 1,
                "eval_max_steps": 20,
                "max_episodes": 32,
                "episode_budget": 30,
                "backend": "xla",
            },
        }
    ],
    "sweep": {"seeds": 2},
    "run": {"chunks": 2, "plots": False},
}


@pytest.mark.slow
def test_prefix_of_a_stopped_run_is_the_finished_run_cut(tmp_path):
    full = tmp_path / "full"
    jaxrl_hrc.run_experiment(CONFIG, full, show_progress=False)
    stopped = tmp_path / "stopped"
    interrupt.request(signal.SIGTERM)  # as a time limit's SIGTERM: stop after the first chunk
    try:
        with pytest.raises(interrupt.Interrupted):
            jaxrl_hrc.run_experiment(CONFIG, stopped, show_progress=False)
    finally:
        interrupt._state["signum"] = None
    assert not (stopped / "metrics.parquet").exists()
    info = write_prefix_tables(stopped)["q"]
    assert info["updates_done"] == 2 and info["n_updates"] == 4 and info["env_steps_done"] == 1000
    got = pq.read_table(stopped / "metrics.parquet").to_pydict()
    want = pq.read_table(full / "metrics.parquet").to_pydict()
    keep = np.asarray(want["end_step"]) <= 1000
    assert len(got["return"]) == int(keep.sum()) > 0
    for col in ("seed", "episode", "return", "length", "end_step"):
        np.testing.assert_array_equal(np.asarray(got[col]), np.asarray(want[col])[keep])
    ev = pq.read_table(stopped / "eval.parquet").to_pydict()
    assert sorted(set(ev["eval"])) == [0, 1]  # the two evaluations done before the stop


def test_stage_record_counts_converged_episodes_as_the_transfer_rule_does():
    from jaxrl_hrc.studies.curran.prefix import longest_streak, stage_record, stage_table

    assert longest_streak([True, True, False, True, True, True, False]) == 3
    assert longest_streak([]) == 0
    unchanged = np.array([[0.95, 0.96, 0.97, 0.5, 0.0], [0.2, 0.99, 0.99, 0.0, 0.0]])
    metrics = {
        "n_episodes": np.array([4, 3]),
        "episode_unchanged": unchanged,
        "episode_stage": np.array([[0, 0, 0, 1, 0], [0, 0, 0, 0, 0]]),
        "stage": np.array([1, 0]),
        "stage_switch_episode": np.array([[3, -1], [-1, -1]]),
    }
    strict = stage_record(metrics, {"unchanged_threshold": 0.95, "strict_threshold": True, "patience": 2})
    assert strict["longest_streak"] == [2, 2] and strict["converged_share"] == [0.5, 2 / 3]
    assert strict["final_stage"] == [1, 0] and strict["switch_episode"] == [[3, -1], [-1, -1]]
    loose = stage_record(metrics, {"unchanged_threshold": 0.95})  # >= : 0.95 itself counts
    assert loose["longest_streak"] == [3, 2] and loose["unchanged_median_last100"] == [0.955, 0.99]
    assert stage_record({"n_episodes": np.array([1])}, {}) is None  # Q-learning: no stages
    table = stage_table("idrrl", np.array([7, 8]), metrics).to_pydict()
    assert table["seed"] == [7] * 4 + [8] * 3 and table["episode"] == [0, 1, 2, 3, 0, 1, 2]
    assert table["stage"] == [0, 0, 0, 1, 0, 0, 0] and table["unchanged"][3] == 0.5
