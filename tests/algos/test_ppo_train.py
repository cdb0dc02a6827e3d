"""PPO training: vmap consistency, learning on PointMass1D, policy export, config checks."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc.algos import ppo
from jaxrl_hrc.core.schema import ConfigError

TINY = dict(
    total_steps=256,
    num_envs=2,
    num_steps=64,
    num_minibatches=4,
    num_epochs=2,
    hidden=[16, 16],
    max_episodes=32,
    n_eval_episodes=2,
)


@pytest.fixture(scope="module")
def tiny():
    """One jitted TINY train on PointMass1D, shared so it compiles once per module."""
    env, params = envs_mjx.make("PointMass1D")
    return env, params, ppo.make_train(TINY, env), jax.jit(ppo.make_train(TINY, env))


def _hp(**over):
    return {k: jnp.asarray(over.get(k, v), jnp.float32) for k, v in ppo.default_hparams().items()}


@pytest.mark.slow
def test_vmap_over_seeds_hparams_env_params_matches_single_runs(tiny):
    env, params, train, single = tiny
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    lrs, targets = [3e-4, 1e-3, 3e-3], [0.0, 0.5, -0.5]
    hp = _hp()
    hp["lr"] = jnp.asarray(lrs, jnp.float32)
    env_b = jax.tree_util.tree_map(lambda x: jnp.broadcast_to(jnp.asarray(x), (3,)), params)
    env_b = env_b.replace(target=jnp.asarray(targets, jnp.float32), max_steps=jnp.asarray([30, 40, 50], jnp.int32))
    _, m_b = jax.jit(jax.vmap(train))(keys, {k: jnp.broadcast_to(v, (3,)) for k, v in hp.items()}, env_b)
    for i in range(3):
        p_i = params.replace(target=jnp.float32(targets[i]), max_steps=jnp.int32([30, 40, 50][i]))
        _, m = single(keys[i], _hp(lr=lrs[i]), p_i)
        for k in m:
            np.testing.assert_allclose(np.asarray(m_b[k][i]), np.asarray(m[k]), rtol=1e-5, atol=1e-5, err_msg=k)
    # different lengths -> different episode counts: the env params really were vmapped
    assert len(set(np.asarray(m_b["n_episodes"]).tolist())) == 3
    assert m_b["eval_return"].shape == (3, 1, 2)


@pytest.mark.slow
def test_same_key_same_result_and_metrics_shapes(tiny):
    env, params, _, train = tiny
    trainer = ppo.make_trainer(TINY, env)
    assert trainer.n_updates == 2 and trainer.env_steps_per_update == 128
    (_, a), (_, b) = train(jax.random.PRNGKey(5), _hp(), params), train(jax.random.PRNGKey(5), _hp(), params)
    for k in a:
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]))
    assert a["episode_return"].shape == (32,) and int(a["n_episodes"]) == 2  # 256 steps / 100-step episodes
    assert int(a["episode_end_step"][0]) == 200 and int(a["episode_length"][0]) == 100


@pytest.mark.slow
def test_learns_point_mass():
    """16-seed reference run of this config: greedy eval 84.8..97.4 (mean 92.7), last-10 training
    episodes 81.6..94.7, first-10 17..41; holding still scores ~33, the optimum ~97."""
    env, params = envs_mjx.make("PointMass1D")
    static = dict(total_steps=20480, num_envs=4, num_steps=128, num_minibatches=4, num_epochs=4, n_eval_episodes=16)
    train = jax.jit(jax.vmap(ppo.make_train(static, env), in_axes=(0, None, None)))
    carry, m = train(jax.random.split(jax.random.PRNGKey(1), 4), _hp(), params)
    rets, n = np.asarray(m["episode_return"]), np.asarray(m["n_episodes"])
    first = rets[:, :10].mean()
    last = np.mean([rets[i, n[i] - 10 : n[i]].mean() for i in range(4)])
    evals = np.asarray(m["eval_return"]).mean(axis=(1, 2))
    assert evals.mean() > 80.0 and evals.min() > 65.0, evals
    assert last > 75.0 and last - first > 40.0, (first, last)


def test_act_evaluate_save_load_roundtrip(tiny, tmp_path):
    env, params, _, train = tiny
    carry, m = train(jax.random.PRNGKey(0), _hp(), params)
    pol = ppo.policy_from_carry(carry, ppo.net_config(TINY, env))
    ppo.save_policy(tmp_path / "pol", pol)
    loaded = ppo.load_policy(tmp_path / "pol")
    assert loaded.config == pol.config
    obs = jnp.asarray([[0.3, -0.2, 0.0], [5.0, 0.0, 0.0]])
    key = jax.random.PRNGKey(3)
    for det in (True, False):
        np.testing.assert_array_equal(ppo.act(loaded, obs, key, det), ppo.act(pol, obs, key, det))
    a = np.asarray(ppo.act(pol, obs * 100, key, False))
    assert a.shape == (2, 1) and np.all(np.abs(a) <= 1.0)  # clipped to the action space

    # evaluate == a plain Python episode loop with the same keys
    key = jax.random.PRNGKey(9)
    got = np.asarray(ppo.evaluate(env, params, pol, None, key, 2, True))
    step = jax.jit(lambda ka, ks, s, o: env.step(ks, s, ppo.act(pol, o, ka, True), params))
    for i, k in enumerate(jax.random.split(key, 2)):
        k_reset, k = jax.random.split(k)
        obs, state = env.reset(k_reset, params)
        ret, done = 0.0, False
        while not done:
            k, k_act, k_step = jax.random.split(k, 3)
            obs, state, r, term, trunc, _ = step(k_act, k_step, state, obs)
            ret, done = ret + float(r), bool(term | trunc)
        assert got[i] == pytest.approx(ret, rel=1e-4)
    assert m["eval_return"].shape == (1, 2) and int(m["n_evals"]) == 1


@pytest.mark.slow
def test_discrete_actions_train_and_act():
    env, params = envs_mjx.make("MountainCar2D")
    params = params.replace(max_steps=50)  # 128 steps per env: two episodes each
    carry, m = jax.jit(ppo.make_train(TINY, env))(jax.random.PRNGKey(0), _hp(), params)
    pol = ppo.policy_from_carry(carry, ppo.net_config(TINY, env))
    a = ppo.act(pol, jnp.zeros((5, 2)), jax.random.PRNGKey(0), False)
    assert a.dtype == jnp.int32 and a.shape == (5,) and np.all((a >= 0) & (a < 3))
    assert int(m["n_episodes"]) == 4
    np.testing.assert_array_equal(np.asarray(m["episode_return"][:4]), -50.0)  # the goal is out of reach
    assert np.isfinite(float(carry.stats["v_loss"]))


@pytest.mark.parametrize(
    "static, key",
    [
        (dict(num_envs=2, num_steps=10, num_minibatches=3), "num_minibatches"),
        (dict(total_steps=10), "total_steps"),
        (dict(bogus=1), "bogus"),
    ],
)
def test_bad_static_config_names_the_key(static, key):
    env, _ = envs_mjx.make("PointMass1D")
    with pytest.raises(ConfigError, match=key):
        ppo.make_trainer(static, env)


@pytest.mark.slow
def test_reward_normalisation_and_snapshots_in_training(tiny):
    """normalize_reward changes what the learner sees, not the logged (raw) returns; the last
    snapshot slot holds the final policy when snapshot_every divides the updates."""
    env, params, _, plain = tiny
    params = params.replace(max_steps=30)  # episodes end at steps 30 and 60 of the first rollout
    static = dict(TINY, normalize_reward=True, snapshot_every=1)
    carry, m = jax.jit(ppo.make_train(static, env))(jax.random.PRNGKey(0), _hp(), params)
    _, m_raw = plain(jax.random.PRNGKey(0), _hp(), params)
    assert float(carry.ret_norm.stats.count) == pytest.approx(256 + 1e-4)  # one update per env step
    assert float(carry.ret_norm.stats.var) != 1.0
    # the first rollout is the same (same keys, same initial policy): the same raw returns
    np.testing.assert_array_equal(np.asarray(m["episode_return"][:4]), np.asarray(m_raw["episode_return"][:4]))
    snaps = ppo.snapshot_policies(carry, ppo.net_config(static, env))
    assert ppo.snapshot_steps(1, 2, 128) == [0, 128, 256]
    for got, want in zip(jax.tree_util.tree_leaves(snaps.net), jax.tree_util.tree_leaves(carry.params["policy"])):
        assert got.shape[0] == 3
        np.testing.assert_array_equal(np.asarray(got[-1]), np.asarray(want))
    with pytest.raises(ValueError, match="snapshot_every"):
        ppo.snapshot_policies(carry.replace(snapshots=None), None)
