"""Q-learning options for Curran et al.'s code: terminal bootstrap, episode budget, noisy initial
weights, per-variable tiles and the shared hashed table (defaults are the plain algorithm)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import qlearning as ql
from jaxrl_hrc.core.schema import ConfigError
from tests.algos.test_qlearning import GAMMA, GOAL_R, Chain, ChainParams, N

BASE = {"n_tilings": 2, "tiles_per_dim": 6, "n_eval_episodes": 0, "max_episodes": 16}


def test_discount_of_terminal_bootstrap():
    qf = ql.LinearQ(None, None, 1.0)
    term = jnp.array([True, False])
    np.testing.assert_allclose(ql.discount_of(qf, 0.9, term, jnp.float32), [0.0, 0.9])
    np.testing.assert_allclose(ql.discount_of(qf._replace(terminal_bootstrap=True), 0.9, term, jnp.float32), 0.9)


@pytest.mark.slow
def test_terminal_bootstrap_adds_gamma_max_q_at_the_goal():
    env = Chain()
    coder = ql.make_tile_coder(ql.resolve_static(dict(BASE, total_steps=1, steps_per_update=1)), env)
    w = jnp.asarray(np.random.default_rng(0).uniform(0, 1, (coder.n_features, 2)), jnp.float32)
    w = w.at[:, 1].add(5.0)  # greedy: right, so from N-1 the step reaches the goal
    params = ChainParams(start=N - 1)
    auto = AutoReset(env)
    obs, state = auto.reset(jax.random.PRNGKey(0), params)
    hp = {"alpha": 0.5, "gamma": GAMMA, "epsilon": 0.0}
    deltas = {}
    for boot in (False, True):
        qf = ql.LinearQ(coder.active_tiles, None, 1.0 / coder.n_active, boot)
        step = jax.jit(lambda w, s, o, qf=qf: ql.learner_step(qf, auto, jax.random.PRNGKey(1), w, s, o, hp, params)[3])
        out = step(w, state, obs)
        assert bool(out.terminated) and float(out.reward) == GOAL_R
        deltas[boot] = float(out.td)
    q_goal = np.asarray(ql.q_values(w, coder.active_tiles(jnp.array([N - 0.5]))))  # final obs: s = N-1 again
    np.testing.assert_allclose(deltas[True] - deltas[False], GAMMA * q_goal.max(), rtol=1e-5)


@pytest.mark.slow
def test_episode_budget_freezes_the_learner():
    tr = ql.make_trainer(dict(BASE, total_steps=400, steps_per_update=100, episode_budget=5), Chain())
    update = jax.jit(lambda c: tr.update(c, None, ChainParams()))
    c = tr.init(jax.random.PRNGKey(3), None, ChainParams())
    seen = []
    for _ in range(3):
        c = update(c)
        seen.append((np.asarray(c.weights), int(c.log.steps), int(c.log.count)))
    assert seen[0][2] == 5 and seen[-1][2] == 5  # Chain episodes are <= 4 steps: 5 done in the first 100
    np.testing.assert_array_equal(seen[0][0], seen[-1][0])  # nothing moved after the budget
    assert seen[0][1] == seen[-1][1] == int(tr.metrics(c)["episode_end_step"][4])  # no step counted past it


def test_initial_weight_noise_and_default():
    key = jax.random.PRNGKey(0)
    w, k = ql.initial_weights(key, (50, 3), 0.5, 0.01, jnp.float32)
    w = np.asarray(w)
    assert w.min() >= 0.5 and w.max() < 0.51 and np.unique(w).size > 100 and not np.array_equal(k, key)
    w0, k0 = ql.initial_weights(key, (50, 3), 0.5, 0.0, jnp.float32)
    assert np.all(np.asarray(w0) == 0.5) and np.array_equal(k0, key)  # no draw: the key stream is unchanged


def test_tile_options_reach_the_coder():
    env, _ = envs_mjx.make("Swimmer3", actions="discrete")
    box = {"low": [-3.2, -8.0] * 3, "high": [3.2, 8.0] * 3}
    cfg = ql.resolve_static(
        dict(
            box,
            total_steps=1,
            steps_per_update=1,
            n_tilings=32,
            tiles_per_var=[10, 1] * 3,
            table_size=128_000,
            table_layout="shared",
        )
    )
    coder = ql.make_tile_coder(cfg, env)
    assert coder.tiles_per_dim == (10, 1) * 3 and coder.shared and coder.n_features == 128_000
    dense = ql.make_tile_coder(ql.resolve_static(dict(box, total_steps=1, steps_per_update=1, dense_limit=2**30)), env)
    assert not dense.hashed and dense.max_dense == 2**30  # 16 * 11^6 features: dense under the raised limit


def test_option_errors_name_the_key():
    with pytest.raises(ConfigError, match="static.episode_budget"):
        ql.resolve_static({"episode_budget": 100, "max_episodes": 10})
    with pytest.raises(ConfigError, match="static.table_layout"):
        ql.resolve_static({"table_layout": "shared"})
    with pytest.raises(ConfigError, match="static.table_layout"):
        ql.resolve_static({"table_layout": "global", "table_size": 10})
    with pytest.raises(ConfigError, match="static.tiles_per_var"):
        ql.make_trainer({"tiles_per_var": [10, 10]}, envs_mjx.make("MountainCar3D")[0])
