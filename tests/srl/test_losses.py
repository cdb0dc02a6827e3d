"""The SRL objectives against values computed by hand (jaxrl_hrc.srl.losses).

Every value comes from one jitted program (a module fixture), so the fast tier compiles once."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxrl_hrc.srl import losses

LV2 = math.log(2.0)


def _all():
    mu = jnp.array([[1.0, 0.0], [0.0, 0.0]])
    lv = jnp.array([[0.0, LV2], [0.0, 0.0]])
    # three transitions in 1D: actions (0, 0, 1), next rewards (0, 1, 0)
    s = jnp.array([[0.0], [1.0], [3.0]])
    s_next = jnp.array([[1.0], [1.5], [3.0]])
    two = jnp.array([[0.0], [1.0]])
    params = {"a": {"kernel": jnp.array([[3.0, -4.0]]), "bias": jnp.array([100.0])}, "b": {"kernel": jnp.array([1.0])}}
    return {
        "mse": losses.mse(jnp.array([1.0, 3.0]), jnp.array([0.0, 1.0])),
        "kl": losses.kl_standard_normal(mu, lv),
        "ce_uniform": losses.cross_entropy(jnp.zeros((4, 3)), jnp.array([0, 1, 2, 0])),
        "ce": losses.cross_entropy(jnp.array([[0.0, math.log(3.0)]]), jnp.array([1])),
        "reward_class": losses.reward_class(jnp.array([-1.0, 0.0, 1.0])),
        "priors": losses.robotic_priors(s, s_next, jnp.array([0, 0, 1]), jnp.array([0.0, 1.0, 0.0])),
        "no_pairs": losses.robotic_priors(two, two + 1, jnp.array([0, 1]), jnp.array([0.0, 1.0])),
        "l1": losses.l1_penalty(params),
        "l2": losses.l2_penalty(params),
    }


@pytest.fixture(scope="module")
def v():
    return jax.tree_util.tree_map(np.asarray, jax.jit(_all)())


def test_mse_and_kl_by_hand(v):
    assert float(v["mse"]) == pytest.approx(2.5)
    # KL(N(mu, e^lv) || N(0, 1)) = 0.5 * (mu^2 + e^lv - 1 - lv) per dimension, summed, batch mean
    want = (0.5 * (1 + 1 - 1 - 0) + 0.5 * (0 + 2 - 1 - LV2)) / 2
    assert float(v["kl"]) == pytest.approx(want, rel=1e-6)


def test_cross_entropy_and_reward_classes(v):
    assert float(v["ce_uniform"]) == pytest.approx(math.log(3))
    assert float(v["ce"]) == pytest.approx(-math.log(0.75), rel=1e-6)  # p = (1/4, 3/4)
    np.testing.assert_array_equal(v["reward_class"], [0, 0, 1])


def test_robotic_priors_by_hand(v):
    p = v["priors"]
    # deltas (1, 0.5, 0): temporal coherence = mean of squares
    assert float(p["temporal_coherence"]) == pytest.approx((1 + 0.25 + 0) / 3)
    # the one same-action pair (0, 1) also differs in reward: causality = exp(-|s0 - s1|^2)
    assert float(p["causality"]) == pytest.approx(math.exp(-1.0), rel=1e-6)
    assert float(p["proportionality"]) == pytest.approx((1 - 0.5) ** 2, rel=1e-5)
    assert float(p["repeatability"]) == pytest.approx(math.exp(-1.0) * 0.25, rel=1e-5)


def test_priors_without_pairs_contribute_zero(v):
    p = v["no_pairs"]
    assert float(p["causality"]) == 0.0 and float(p["proportionality"]) == 0.0 and float(p["repeatability"]) == 0.0
    assert float(p["temporal_coherence"]) == pytest.approx(1.0)


def test_weight_penalties_skip_biases(v):
    assert float(v["l1"]) == pytest.approx(8.0)
    assert float(v["l2"]) == pytest.approx((5.0 + 1.0) / 2)
