"""The committed PD-alone grid of the default BallTable (docs/results/ball_table_pd_baseline.json).

Reads the JSON (no physics) and checks that it is the §5.1 grid run with the env's current
defaults (the Fetch model) and that it has the shape Haslum 2019 reports for the PD human alone
(§5.1.2, §4.3.2, §5.1.4): returns spanning about 80 to 320, the best partners at
D in [0.15, 0.25], D >= 0.6 clearly worse, and P = 1.0, D = 0.2 among the better cells. It fails
when someone commits a grid without that shape, or one run with other constants than the env's.
The mocap model's grid (docs/results/ball_table_pd_baseline_mocap.json) is an ablation and only
checked for being the same grid of that model.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from envs_mjx.ball_table import BallTable

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
CONSTANTS = ("height_gain", "roll_gain", "pd_delay", "pos_rate", "pd_noise")


def load(name):
    data = json.loads((RESULTS / name).read_text())
    extra = data["runs"][0]["extra"]
    return data, extra, np.asarray(extra["grid_return_mean"])


@pytest.fixture(scope="module")
def result():
    return load("ball_table_pd_baseline.json")


def check_is_the_section_5_1_grid(data, extra, grid):
    np.testing.assert_allclose(extra["P"], np.linspace(0.1, 1.25, 10))
    np.testing.assert_allclose(extra["D"], np.linspace(0.1, 1.1, 10))
    assert grid.shape == (10, 10) and extra["trials_per_cell"] == 10 and extra["v_rad_per_s"] == 1.0
    assert set(data["versions"]) >= {"jax", "mujoco", "mujoco-mjx", "gymnasium-robotics"}
    assert data["date"] and data["device"] and data["command"].startswith("python -m scripts.ball_table_pd_baseline")
    assert np.all((grid >= 0) & (grid <= 400))


def test_is_the_section_5_1_grid_of_the_default_model(result):
    data, extra, grid = result
    assert data["experiment"] == "ball_table_pd_baseline" and extra["robot"] == "fetch"
    check_is_the_section_5_1_grid(data, extra, grid)
    env = BallTable(dof=2)
    assert env.robot == "fetch"  # the default model is the one the committed grid documents
    defaults = env.default_params()
    for name in CONSTANTS:
        assert extra[name] == pytest.approx(float(getattr(defaults, name))), name


def test_thesis_shape(result):
    _, extra, grid = result
    P, D = np.asarray(extra["P"]), np.asarray(extra["D"])
    good_d = (D >= 0.15) & (D <= 0.25)
    # range: about 80 to 320 of 400 (thesis §5.1.2): the top within 30 of 320, and partners who
    # do worse than a still table (about 150) down to below 110 (the bottom's level: next test)
    assert 290 <= grid.max() <= 350 and grid.min() <= 110
    # the best partners lie at D in [0.15, 0.25]: the best column, and a cell there within 5 %
    # of the best cell anywhere
    by_d = grid.mean(0)
    assert good_d[by_d.argmax()]
    assert grid[:, good_d].max() >= 0.95 * grid.max()
    # D >= 0.6 clearly worse: every such column at most 3/4 of the best column
    assert by_d[D >= 0.6].max() <= 0.75 * by_d.max()
    # the thesis's good collaborator P = 1.0, D = 0.2 is in the top quarter of the cells
    cell = grid[np.abs(P - 1.0).argmin(), np.abs(D - 0.2).argmin()]
    assert cell >= np.percentile(grid, 75)


def test_mocap_ablation_is_the_same_grid():
    data, extra, grid = load("ball_table_pd_baseline_mocap.json")
    # written when mocap was the default (experiment "ball_table_pd_baseline", no robot key) or since
    assert data["experiment"] in ("ball_table_pd_baseline", "ball_table_pd_baseline_mocap")
    assert extra.get("robot", "mocap") == "mocap"
    np.testing.assert_allclose(extra["P"], np.linspace(0.1, 1.25, 10))
    np.testing.assert_allclose(extra["D"], np.linspace(0.1, 1.1, 10))
    assert grid.shape == (10, 10) and extra["trials_per_cell"] == 10


@pytest.mark.xfail(strict=True, reason="the worst partners score about 50 here, the thesis's about 80")
def test_worst_partners_near_the_thesis_bottom(result):
    """Strict: when a committed grid reaches the thesis's bottom (80, within 30), drop the xfail."""
    _, _, grid = result
    assert grid.min() >= 50
