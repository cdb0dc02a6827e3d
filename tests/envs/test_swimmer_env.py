"""Coulom swimmer env API: step semantics, spaces, reset, episode limit and a swimming gait."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.swimmer import Swimmer, SwimmerParams

P = SwimmerParams()


def test_step_semantics_and_spaces():
    env, params = envs_mjx.make("Swimmer3", actions="discrete")
    assert params.max_steps == 1000
    # reset: θ_i ~ U[-1, 1] (mean 0, variance 1/3), velocities and G at rest
    obs0, st0 = jax.jit(jax.vmap(env.reset, (0, None)))(jax.random.split(jax.random.PRNGKey(9), 2000), params)
    th0 = np.asarray(obs0[:, 0::2])
    assert np.abs(th0).max() <= 1 and abs(th0.mean()) < 0.03 and abs(th0.var() - 1 / 3) < 0.02
    assert np.all(np.asarray(obs0[:, 1::2]) == 0) and np.all(np.asarray(st0.pos) == 0)
    params = params.replace(max_steps=60)
    assert env.action_space(params) == envs_mjx.spaces.Discrete(9)
    assert envs_mjx.make("Swimmer6", actions="discrete")[0].action_space(params).n == 243
    cont, _ = envs_mjx.make("Swimmer", n_links=4, obs="full")
    assert cont.action_space(params).shape == (3,) and cont.observation_space(params).shape == (10,)
    _, state = env.reset(jax.random.PRNGKey(1), params)
    obs, s1, r, term, trunc, _ = env.step(None, state, 8, params)  # 8 -> (+3, +3)
    ref = jax.jit(Swimmer(3).step_env)(None, state, jnp.array([3.0, 3.0]), params)[1]
    np.testing.assert_allclose(s1.x, ref.x)
    assert not bool(term) and not bool(trunc) and int(s1.time) == 1
    # reward is G's Δx; angles stay wrapped in [−π, π)
    np.testing.assert_allclose(r, s1.pos[0] - state.pos[0])
    step = jax.jit(env.step)
    s, total = state, 0.0
    for t in range(params.max_steps):
        _, s, r, term, trunc, _ = step(None, s, t % 9, params)
        total += float(r)
        if t < params.max_steps - 1:
            assert not bool(trunc)
        assert not bool(term)
    assert bool(trunc)
    assert np.all(np.abs(s.x[2::2]) <= np.pi)
    np.testing.assert_allclose(total, float(s.pos[0] - state.pos[0]), rtol=1e-3, atol=1e-4)
    with pytest.raises(ValueError):
        Swimmer(1)
    with pytest.raises(ValueError):
        envs_mjx.make("Swimmer3", actions="binary")


def test_oscillating_gait_swims():
    # a travelling wave of joint torques (2 Hz) propels the swimmer from rest; reversing
    # the wave reverses the direction of travel
    n = 3
    env = Swimmer(n)
    _, state = env.reset(jax.random.PRNGKey(0), P)
    state = state.replace(x=jnp.zeros(2 * n + 2))

    def run(phase):
        def body(s, t):
            u = 3.0 * jnp.sin(2 * jnp.pi * 2.0 * t * P.dt + phase * jnp.arange(n - 1))
            _, s, r, *_ = env.step(None, s, u, P)
            return s, (r, s.pos)

        return jax.lax.scan(body, state, jnp.arange(500))[1]

    r, pos = jax.jit(jax.vmap(run))(jnp.array([1.0, -1.0]))
    fwd, bwd = float(r[0].sum()), float(r[1].sum())
    assert abs(fwd) > 0.3 and abs(bwd) > 0.3 and np.sign(fwd) != np.sign(bwd)
    np.testing.assert_allclose(r.sum(1), pos[:, -1, 0], rtol=1e-4)
    # gait cycles are 25 control steps: the last two cover about the same distance
    cyc = np.linalg.norm(np.diff(np.asarray(pos[:, -51::25]), axis=1), axis=-1)
    np.testing.assert_allclose(cyc[:, 0], cyc[:, 1], rtol=0.1)
    assert np.all(cyc > 0.01)


@pytest.fixture(scope="module")
def velocity_swimmer():
    env, params = envs_mjx.make("Swimmer3", actions="discrete", reward="velocity")
    return env, params.replace(init_angle=np.pi, max_steps=1500)


def test_velocity_reward_and_authors_reset():
    # Curran et al.'s code: reward = G's x-velocity after the step, theta_i ~ U[-pi, pi], 1,500 steps
    env = Swimmer(2, n_substeps=1, reward="velocity")  # small: the reward is the same code for any n
    params = SwimmerParams(init_angle=np.pi, max_steps=1500)
    obs0, st0 = jax.jit(jax.vmap(env.reset, (0, None)))(jax.random.split(jax.random.PRNGKey(3), 2000), params)
    th0 = np.abs(np.asarray(obs0[:, 0::2]))
    assert th0.max() <= np.pi and th0.max() > 3.0 and abs(np.mean(th0**2) - np.pi**2 / 3) < 0.2
    state = jax.tree.map(lambda v: v[0], st0)
    state = state.replace(x=state.x.at[3].set(1.0).at[5].set(-1.0))  # moving joints: drag moves G
    _, s1, r, *_ = jax.jit(env.step)(None, state, jnp.array([3.0]), params)
    assert float(r) == float(s1.x[0]) and float(r) != 0.0  # the state's first entry after the step
    assert repr(Swimmer(3)) == "Swimmer(n_links=3, obs='angles', n_substeps=8, solver='auto')"  # cache keys
    assert "reward='velocity'" in repr(env) and Swimmer(3, reward="velocity").for_evaluation().reward == "velocity"
    with pytest.raises(ValueError, match="reward must be one of"):
        Swimmer(3, reward="distance")


@pytest.mark.slow
def test_velocity_reward_integrates_to_the_distance(velocity_swimmer):
    env, params = velocity_swimmer
    dx_env, _ = envs_mjx.make("Swimmer3", actions="discrete")
    _, state = env.reset(jax.random.PRNGKey(1), params)

    def roll(e):
        def body(s, t):
            _, s, r, *_ = e.step(None, s, (t // 6) % 9, params)
            return s, (r, s.pos[0])

        return jax.lax.scan(body, state, jnp.arange(300))[1]

    r_vel, _ = jax.jit(lambda: roll(env))()
    r_dx, px = jax.jit(lambda: roll(dx_env))()
    # the velocity summed times dt tracks the distance swum (Δx summed, the default reward)
    np.testing.assert_allclose(float(np.sum(r_vel)) * params.dt, float(np.sum(r_dx)), rtol=0.05, atol=1e-3)
    np.testing.assert_allclose(float(np.sum(r_dx)), float(px[-1] - state.pos[0]), rtol=1e-3, atol=1e-4)
