"""The small random-policy sweep config that the sweep-engine tests share."""

from pathlib import Path

import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[2]


def sweep_config(total=3000, per=300, seeds=3, axes=None, chunks=3, max_episodes=64, group=0):
    """A raw config: random policy on MountainCar3D, ``seeds`` seeds, ``chunks`` chunks."""
    return {
        "experiment": "sweep_test",
        "env": {"name": "MountainCar3D", "params": {"max_steps": 150}},
        "variants": [
            {
                "name": "random",
                "algo": "random",
                "static": {"total_steps": total, "steps_per_update": per, "max_episodes": max_episodes},
            }
        ],
        "sweep": {"seeds": seeds, "axes": axes or {}},
        "run": {"chunks": chunks, "plots": False, "max_batch_per_group": group},
    }


def read_table(path):
    """A Parquet table as a dict of columns."""
    return pq.read_table(path).to_pydict()
