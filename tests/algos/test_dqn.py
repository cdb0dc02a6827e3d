"""DQN: TD targets by hand, the replay ring, epsilon, probe envs with known Q-values, observation
normalisation, the pixel torso, config errors, and (slow) vmap determinism and learning on
MobileRobot1D."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct

import envs_mjx
import jaxrl_hrc
from envs_mjx import spaces
from envs_mjx.core import Environment
from jaxrl_hrc.algos import dqn
from jaxrl_hrc.algos.dqn.buffer import replay_add, replay_init, replay_sample
from jaxrl_hrc.core.schema import ConfigError, validate


@struct.dataclass
class _ProbeParams:
    max_steps: int = 2


@struct.dataclass
class _ProbeState:
    time: jax.Array


class TwoStepProbe(Environment):
    """obs = one-hot(t); t = 0: reward 0 for either action; t = 1: reward 1 for action 1, 0 for
    action 0, then terminated. Q*(o0) = [gamma, gamma], Q*(o1) = [0, 1]."""

    def default_params(self):
        return _ProbeParams()

    def reset_env(self, key, params):
        s = _ProbeState(time=jnp.zeros((), jnp.int32))
        return self._obs(s), s

    def step_env(self, key, state, action, params):
        last = state.time == 1
        reward = jnp.where(last & (action == 1), 1.0, 0.0)
        # Environment.step advances state.time after this; the obs is that of the next time
        return self._obs(state.replace(time=state.time + 1)), state, reward, last, {}

    def _obs(self, s):
        return jax.nn.one_hot(jnp.minimum(s.time, 1), 2)

    def observation_space(self, params):
        return spaces.Box.of(np.zeros(2), np.ones(2))

    def action_space(self, params):
        return spaces.Discrete(2)


class EndlessProbe(TwoStepProbe):
    """Reward 1 every step, never terminated, truncated after one step: bootstrapping through
    truncation gives Q* = 1 / (1 - gamma); treating truncation as terminal would give 1."""

    def default_params(self):
        return _ProbeParams(max_steps=1)

    def step_env(self, key, state, action, params):
        return jnp.zeros(2), state, jnp.ones(()), jnp.zeros((), bool), {}

    def _obs(self, s):
        return jnp.zeros(2)


PROBE_STATIC = {
    "total_steps": 3000,
    "learning_starts": 100,
    "buffer_size": 500,
    "target_update_interval": 50,
    "train_freq": 1,
    "hidden": [16],
}
PROBE_HPARAMS = {"lr": 3e-3, "gamma": 0.9, "exploration_fraction": 0.5, "eps_end": 0.2}


def test_td_error_dqn_and_double_by_hand():
    q_tm1 = jnp.array([0.5, 2.0])
    q_t_target = jnp.array([1.0, 3.0])  # target net: argmax 1 -> 3.0
    q_t_online = jnp.array([4.0, 0.0])  # online net: argmax 0 -> target net's 1.0
    # DQN: 1 + 0.9 * 3 - 2.0 ; Double: 1 + 0.9 * 1 - 2.0
    np.testing.assert_allclose(dqn.td_error(q_tm1, 1, 1.0, 0.9, q_t_target, q_t_target), 1.7, rtol=1e-6)
    np.testing.assert_allclose(dqn.td_error(q_tm1, 1, 1.0, 0.9, q_t_target, q_t_online), -0.1, rtol=1e-5)
    np.testing.assert_allclose(dqn.td_error(q_tm1, 0, 1.0, 0.0, q_t_target, q_t_online), 0.5, rtol=1e-6)


def test_replay_ring_wraps_and_samples_filled_slots():
    add, sample = jax.jit(replay_add), jax.jit(replay_sample, static_argnums=2)
    buf = replay_init(5, {"x": jnp.zeros(()), "a": jnp.zeros((), jnp.int32)})
    buf = add(buf, {"x": jnp.arange(3.0), "a": jnp.arange(3)})
    assert int(buf.size) == 3 and int(buf.ptr) == 3
    drawn = sample(buf, jax.random.key(0), 200)["x"]
    assert set(np.asarray(drawn).tolist()) == {0.0, 1.0, 2.0}  # never an empty slot
    buf = add(buf, {"x": jnp.arange(3.0, 7.0), "a": jnp.arange(3, 7)})
    assert int(buf.size) == 5 and int(buf.ptr) == 2
    np.testing.assert_array_equal(buf.data["x"], [5.0, 6.0, 2.0, 3.0, 4.0])


def test_epsilon_schedule():
    hp = dqn.default_hparams()
    eps = lambda t: float(dqn.epsilon(jnp.asarray(t), hp, 1000))
    assert eps(0) == 1.0 and abs(eps(50) - (1.0 - 0.5 * 0.99)) < 1e-6 and abs(eps(100) - 0.01) < 1e-7
    assert abs(eps(900) - 0.01) < 1e-7


@pytest.fixture(scope="module")
def two_step_run():
    env = TwoStepProbe()
    train = jax.jit(jaxrl_hrc.make_train("dqn", env, PROBE_STATIC))
    carry, metrics = train(jax.random.key(0), PROBE_HPARAMS)
    return env, carry, metrics


def test_probe_q_values_match_the_known_answer(two_step_run):
    env, carry, metrics = two_step_run
    q = dqn.q_values(dqn.net_config(PROBE_STATIC, env))(carry.online, jnp.eye(2))
    np.testing.assert_allclose(q, [[0.9, 0.9], [0.0, 1.0]], atol=0.1)
    assert int(metrics["n_episodes"]) == 1500 and int(carry.steps) == 3000


class OffsetProbe(TwoStepProbe):
    """The two-step probe seen through observations far from the origin: 100 + 3 one-hot(t)."""

    def _obs(self, s):
        return 100.0 + 3.0 * jax.nn.one_hot(jnp.minimum(s.time, 1), 2)


def test_normalize_obs_stores_what_vecnormalize_returns():
    """``normalize_obs`` (the toolbox's VecNormalize): the running mean and variance of the
    observations the envs returned (two frames per episode, [103, 100] and [100, 103]), and the
    replay holding them normalised (entries near +-1, not 100); "auto" is on for vectors only."""
    env = OffsetProbe()
    static = dict(PROBE_STATIC, total_steps=200, learning_starts=10_000, normalize_obs="on")
    carry, _ = jax.jit(jaxrl_hrc.make_train("dqn", env, static))(jax.random.key(0), PROBE_HPARAMS)
    np.testing.assert_allclose(carry.obs_norm.mean, [101.5, 101.5], atol=0.05)
    np.testing.assert_allclose(carry.obs_norm.var, [2.25, 2.25], rtol=0.05)
    stored = np.asarray(carry.replay.data["obs"])[100:200]
    np.testing.assert_allclose(np.abs(stored), 1.0, atol=0.05)
    np.testing.assert_allclose(np.abs(np.asarray(carry.obs)), 1.0, atol=0.05)  # the agent's view too
    layout = dqn.train._layout
    vec, _ = envs_mjx.make("MobileRobot1D", obs="state")
    assert layout({"normalize_obs": "auto"}, vec).normalize and not layout({}, vec).normalize
    pixels, _ = envs_mjx.make("MobileRobot1D", image_size=36)
    assert not layout({"normalize_obs": "auto"}, pixels).normalize
    with pytest.raises(ConfigError, match="static.normalize_obs"):
        layout({"normalize_obs": "on"}, pixels)


@pytest.mark.slow
def test_truncation_bootstraps():
    env = EndlessProbe()
    static = dict(PROBE_STATIC, total_steps=4000)
    carry, _ = jax.jit(jaxrl_hrc.make_train("dqn", env, static))(jax.random.key(1), dict(PROBE_HPARAMS, gamma=0.5))
    q = dqn.q_values(dqn.net_config(static, env))(carry.online, jnp.zeros(2))
    np.testing.assert_allclose(q, [2.0, 2.0], atol=0.15)  # 1 / (1 - 0.5), not 1


@pytest.mark.slow
def test_pixel_env_uses_the_conv_torso_with_defaults():
    env, _ = envs_mjx.make("MobileRobot1D", image_size=36)
    config = dqn.net_config({}, env)
    assert config.torso == "conv" and config.dueling and config.hidden == (256,) and config.obs_shape == (36, 36, 3)
    static = {"total_steps": 16, "learning_starts": 8, "buffer_size": 16, "batch_size": 4}
    train = jax.jit(jaxrl_hrc.make_train("dqn", env, static))
    carry, metrics = train(jax.random.key(0), jaxrl_hrc.default_hparams("dqn"))
    assert carry.replay.data["obs"].dtype == jnp.uint8 and int(carry.replay.size) == 16
    assert np.isfinite(float(carry.stats["loss"])) and float(carry.stats["loss"]) > 0
    vec, _ = envs_mjx.make("MobileRobot1D", obs="state")
    c = dqn.net_config({}, vec)
    assert c.torso == "mlp" and not c.dueling and c.hidden == (64, 64)


def test_bad_configs_name_the_key():
    vec, _ = envs_mjx.make("MobileRobot1D", obs="state")
    with pytest.raises(ConfigError, match="static.torso"):
        jaxrl_hrc.make_train("dqn", vec, {"torso": "conv"})
    small, _ = envs_mjx.make("MobileRobot1D", image_size=32)
    with pytest.raises(ConfigError, match="at least 36 x 36"):
        jaxrl_hrc.make_train("dqn", small)
    with pytest.raises(ConfigError, match="static.dueling"):
        jaxrl_hrc.make_train("dqn", vec, {"dueling": "yes"})
    with pytest.raises(ConfigError, match="static.total_steps"):
        jaxrl_hrc.make_train("dqn", vec, {"total_steps": 2})
    with pytest.raises(ConfigError, match="Discrete"):
        jaxrl_hrc.make_train("dqn", "PointMass1D")
    with pytest.raises(ConfigError, match="hparams.lr"):
        validate("hparams", {"lr": -1.0}, dqn.HPARAM_SCHEMA)


@pytest.mark.slow
def test_vmap_matches_single_seed():
    env, _ = envs_mjx.make("MobileRobot1D", obs="state")
    train = jaxrl_hrc.make_train("dqn", env, {"total_steps": 800, "learning_starts": 100})
    keys = jax.random.split(jax.random.key(3), 2)
    carry_v, m_v = jax.jit(jax.vmap(train))(keys)
    carry_1, m_1 = jax.jit(train)(keys[1])
    np.testing.assert_array_equal(m_v["episode_return"][1], m_1["episode_return"])
    for a, b in zip(jax.tree_util.tree_leaves(carry_v.online), jax.tree_util.tree_leaves(carry_1.online)):
        np.testing.assert_allclose(a[1], b, rtol=1e-5, atol=1e-6)


@pytest.mark.slow
def test_learns_mobile_robot_1d_from_ground_truth():
    """Default hparams (the toolbox's), 30k steps, two seeds in one vmapped program: the last 20
    episodes of each beat a random policy by far.

    An optimal policy earns about 225 of the 251 steps (it drives at most ~3 m, then stays in
    reward); a uniform random policy about 40 (measured below)."""
    env, _ = envs_mjx.make("MobileRobot1D", obs="state")
    keys = jax.random.split(jax.random.key(0), 2)
    _, m = jax.jit(jax.vmap(jaxrl_hrc.make_train("dqn", env, {"total_steps": 30_000})))(keys)
    _, r = jax.jit(jaxrl_hrc.make_train("random", env, {"total_steps": 10_040, "steps_per_update": 251}))(keys[0])
    random_return = float(np.mean(np.asarray(r["episode_return"])[: int(r["n_episodes"])]))
    for i in range(2):
        n = int(m["n_episodes"][i])
        dqn_return = float(np.mean(np.asarray(m["episode_return"][i])[n - 20 : n]))
        assert dqn_return > 150 and dqn_return > random_return + 100, (i, dqn_return, random_return)
