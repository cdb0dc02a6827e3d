"""Keepaway's 13 state variables (García et al. Table 4) on constructed positions, general
N vs M counts and bounds, and the framework's hand-coded and benchmark keepers' choices."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envs_mjx.keepaway import Keepaway, features, physics, policies
from envs_mjx.keepaway.params import KeepawayParams

P = KeepawayParams()
P0 = P.replace(noise=0.0)  # deterministic server
KICK, DASH, TURN = physics.KIND_KICK, physics.KIND_DASH, physics.KIND_TURN


# ----------------------------------------------------------------------------- features
def test_table4_features_on_constructed_positions():
    env = Keepaway(3, 2)
    s = env.initial_state(jax.random.PRNGKey(0), P)
    keepers = [[3.0, 4.0], [0.0, 0.0], [0.0, -10.0]]  # the holder is keeper index 1, at C
    takers = [[6.0, 0.0], [0.0, 2.0]]
    s = s.replace(pos=jnp.asarray(keepers + takers), decider=jnp.int32(1))
    obs = np.asarray(jax.jit(env.observe)(s, P))
    a2 = math.degrees(math.atan2(4, 3))
    expected = [
        0.0, 5.0, 10.0,  # dist(K1..K3, C): K2 = (3, 4), K3 = (0, -10)
        2.0, 6.0,  # dist(T1, C), dist(T2, C): T1 = (0, 2) is the closer to K1
        5.0, 10.0,  # dist(K1, K2), dist(K1, K3)
        2.0, 6.0,  # dist(K1, T1), dist(K1, T2)
        math.hypot(3, 2), math.hypot(6, 10),  # min dist of K2, K3 to a taker
        min(90 - a2, a2), 90.0,  # min angle at K1 between K2 / K3 and a taker (degrees)
    ]  # fmt: skip
    np.testing.assert_allclose(obs, expected, atol=1e-4)
    assert len(features.feature_names(3, 2)) == 13 == env.observation_space(P).shape[0]
    # the framework's order (keeperStateVars): dist to C, to K2, K3, T1, T2, ...
    fw = obs[features.framework_order(3, 2)]
    np.testing.assert_allclose(fw[:5], [0.0, 5.0, 10.0, 2.0, 6.0], atol=1e-4)
    np.testing.assert_allclose(fw[5:9], [5.0, 10.0, 2.0, 6.0], atol=1e-4)


def test_feature_counts_and_bounds_general_n_vs_m():
    assert [features.n_features(n, m) for n, m in [(3, 2), (4, 3), (5, 4)]] == [13, 19, 25]
    low, high = features.feature_bounds(3, 2, 25.0, 25.0)
    np.testing.assert_allclose(high[[0, 5, 11]], [17.6777, 35.3553, 180.0], atol=1e-3)  # Table 5
    assert sorted(features.framework_order(4, 3)) == list(range(19))


# --------------------------------------------------------------------- hand-coded choices
def _obs(d_t1, min_d, min_a):
    o = np.zeros(13, np.float32)
    o[7], o[9:11], o[11:13] = d_t1, min_d, min_a
    return jnp.asarray(o)


@pytest.mark.parametrize(
    "d_t1,min_d,min_a,want",
    [
        (6.0, [1.0, 1.0], [0.0, 0.0], 0),  # closest taker > 5 m: hold
        (3.0, [10.0, 2.0], [30.0, 80.0], 0),  # scores 90, 70, 88: hold
        (3.0, [20.0, 2.0], [30.0, 80.0], 1),  # 90, 110, 88: pass to the closest teammate
        (3.0, [10.0, 12.0], [30.0, 80.0], 2),  # 90, 70, 128
        (3.0, [15.0, 15.0], [40.0, 40.0], 1),  # a tie: the first best
    ],
)
def test_hand_coded_keeper_choice(d_t1, min_d, min_a, want):
    assert int(policies.hand_coded(None, _obs(d_t1, min_d, min_a), 3)) == want


def test_benchmark_policies():
    keys = jax.random.split(jax.random.PRNGKey(0), 300)
    acts = np.asarray(jax.vmap(lambda k: policies.random_policy(k, None, 3))(keys))
    assert set(acts.tolist()) == {0, 1, 2}
    assert int(policies.always_hold(None, None, 3)) == 0
