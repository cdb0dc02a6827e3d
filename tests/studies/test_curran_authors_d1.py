"""The float64 re-statement of Curran et al.'s first IDRRL stage (``studies.curran.authors_d1``)."""

import numpy as np

from jaxrl_hrc.studies.curran.authors_d1 import HIGH, LOW, StageOne, episode, first_component, mc3d_step, tile_keys


def test_tile_keys_place_each_tiling_as_suttons_tiles():
    for u in np.linspace(0.0, 10.0, 37):
        q = int(np.floor(u * 10))
        keys = tile_keys(u, 10)
        assert [j for j, _ in keys] == list(range(10))
        for j, c in keys:  # tiling j's tiles start at j, j +- 10, ...: the one holding q
            assert (c - j) % 10 == 0 and 0 <= q - c < 10
    # neighbouring inputs share most tilings' tiles, inputs a tile width apart share none
    a, b, c = tile_keys(3.0, 10), tile_keys(3.1, 10), tile_keys(4.0, 10)
    assert len(set(a) & set(b)) == 9 and not set(a) & set(c)


def test_mc3d_step_clips_position_keeps_velocity_and_pays_zero_at_the_goal():
    s, r, goal = mc3d_step(np.array([0.59, 0.55, 0.05, 0.0]), 1)
    assert s[0] == HIGH[0] and s[2] > 0.0 and s[1] >= 0.5 and goal and r == 0.0
    s, r, goal = mc3d_step(np.array([-0.5, -0.5, 0.07, -0.07]), 1)
    assert s[2] == HIGH[2] and s[3] == LOW[3] and not goal and r == -1.0  # both velocities clipped


def test_first_component_range_covers_the_box():
    rng = np.random.default_rng(0)
    states = LOW + rng.random((500, 4)) * (HIGH - LOW)
    mean, axis, lo, hi = first_component(states)
    z = (states - mean) @ axis
    assert abs(np.linalg.norm(axis) - 1.0) < 1e-12 and lo <= z.min() and z.max() <= hi


def test_a_stage_that_never_learns_keeps_every_greedy_action():
    rng = np.random.default_rng(1)
    states = LOW + rng.random((200, 4)) * (HIGH - LOW)
    frozen = StageOne(states, np.random.default_rng(2), alpha=0.0)
    share, length, ret = episode(frozen, max_steps=300)
    assert share == 1.0 and ret == -length
    learning = StageOne(states, np.random.default_rng(2))  # -1 rewards lower the taken action's value
    share, _, _ = episode(learning, max_steps=300)
    assert share < 0.9
