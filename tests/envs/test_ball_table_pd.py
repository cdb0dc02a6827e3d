"""The PD human's perception (a noisy, delayed reading of the ball), by hand; no physics, fast."""

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.ball_table import BallTable
from envs_mjx.ball_table import pd_human as H


def test_delayed_picks_the_error_seen_delay_steps_ago():
    hist = jnp.arange(2 * H.MAX_DELAY, dtype=jnp.float32).reshape(-1, 2) + 10.0
    err, prev = jnp.array([0.5, -0.5]), jnp.array([1.0, -1.0])
    e, p = H.delayed(err, prev, hist, 0)
    np.testing.assert_array_equal(e, err)  # no delay: now and the last step
    np.testing.assert_array_equal(p, prev)
    e, p = H.delayed(err, prev, hist, 1)
    np.testing.assert_array_equal(e, prev)
    np.testing.assert_array_equal(p, hist[0])
    e, p = H.delayed(err, prev, hist, 3)
    np.testing.assert_array_equal(e, hist[1])
    np.testing.assert_array_equal(p, hist[2])
    e, p = H.delayed(err, prev, hist, 99)  # clipped to the history's length
    np.testing.assert_array_equal(e, hist[H.MAX_DELAY - 2])
    np.testing.assert_array_equal(p, hist[H.MAX_DELAY - 1])


def test_reset_fills_the_history_with_the_first_error():
    env = BallTable(dof=2, robot="mocap")

    _, s = env.reset(jax.random.PRNGKey(0), env.default_params())
    assert s.pd_hist.shape == (H.MAX_DELAY, 2)
    np.testing.assert_allclose(np.asarray(s.pd_hist), np.tile(np.asarray(s.pd_err), (H.MAX_DELAY, 1)))
    assert env.default_params().pd_delay == 0  # the mocap model's human reacts at once


def test_perceived_error_is_exact_without_noise_and_gaussian_with_it():
    goal, ball = jnp.array([0.13, 0.0]), jnp.array([0.05, -0.02])
    keys = jax.random.split(jax.random.PRNGKey(3), 2000)
    exact = jax.vmap(lambda k: H.perceived_error(goal, ball, 0.0, k))(keys)
    np.testing.assert_allclose(np.asarray(exact), np.tile(np.asarray(goal - ball), (2000, 1)), rtol=1e-6)
    seen = np.asarray(jax.vmap(lambda k: H.perceived_error(goal, ball, 0.005, k))(keys))
    noise = seen - np.asarray(goal - ball)
    np.testing.assert_allclose(noise.mean(0), 0.0, atol=4 * 0.005 / np.sqrt(2000))
    np.testing.assert_allclose(noise.std(0), 0.005, rtol=0.05)  # per axis, independent
    assert abs(np.corrcoef(noise.T)[0, 1]) < 0.1
    again = np.asarray(jax.vmap(lambda k: H.perceived_error(goal, ball, 0.005, k))(keys))
    np.testing.assert_array_equal(seen, again)  # the step key decides the draw
