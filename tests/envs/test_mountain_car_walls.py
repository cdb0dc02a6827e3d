"""MountainCar's ``walls`` option: velocity zeroed at the walls (default) or kept (Curran et al.'s code)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.mountain_car import MountainCarState


def _step_at_wall(walls):
    env, params = envs_mjx.make("MountainCar3D", walls=walls)
    state = MountainCarState(jnp.array([-1.19, 0.0]), jnp.array([-0.05, 0.01]), jnp.zeros((), jnp.int32))
    _, new, *_ = env.step_env(jax.random.PRNGKey(0), state, 1, params)  # action 1: push -x
    return np.asarray(new.position), np.asarray(new.velocity)


def test_clip_keeps_the_velocity_stop_zeroes_it():
    pos_stop, vel_stop = _step_at_wall("stop")
    pos_clip, vel_clip = _step_at_wall("clip")
    np.testing.assert_allclose(pos_stop, pos_clip)
    assert pos_clip[0] == -1.2  # clipped at the lower wall either way
    assert vel_stop[0] == 0.0 and vel_clip[0] < 0.0
    assert vel_clip[1] == pytest.approx(vel_stop[1])  # the free axis is the same


def test_walls_value_checked_and_repr():
    with pytest.raises(ValueError, match="walls must be one of"):
        envs_mjx.make("MountainCar3D", walls="bounce")
    assert repr(envs_mjx.make("MountainCar3D")[0]) == "MountainCar(n_axes=2)"  # demo cache keys unchanged
    assert "walls='clip'" in repr(envs_mjx.make("MountainCar3D", walls="clip")[0])
