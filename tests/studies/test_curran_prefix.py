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
