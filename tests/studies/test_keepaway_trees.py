"""2SRL's host phase: leaf boxes agree with scikit-learn's trees, ISQL propagates rewards,
J48's 88 classes, the float32 threshold rounding, and the padded Q-table arrays."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxrl_hrc.studies.keepaway import learners, trees

OPTS = dict(n_classes=88, min_samples_leaf=5, max_leaf_nodes=32)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 20, (600, 3)).astype(np.float32)
    y = np.where(x[:, 0] > 10, 5.0, 1.0) + np.where(x[:, 1] > 5, 2.0, 0.0) + 0.1 * rng.normal(size=600)
    return x, y


@pytest.mark.parametrize("kind", trees.KINDS)
def test_leaf_boxes_find_the_leaf_scikit_learn_finds(kind, data):
    x, y = data
    m = trees.fit_leaf_model(kind, x, y, seed=0, **OPTS)
    assert 4 <= len(m.values) <= 32
    lo, hi, _ = trees.table_arrays([m], 32, 3)
    probe = np.random.default_rng(1).uniform(-1, 21, (400, 3)).astype(np.float32)
    ours = np.asarray(jax.vmap(lambda o: learners.leaf_of(jnp.asarray(lo[0]), jnp.asarray(hi[0]), o))(probe))
    theirs = m.node_leaf[m.tree.apply(probe)]
    np.testing.assert_array_equal(ours, theirs)
    # the leaf values are the tree's predictions
    np.testing.assert_allclose(m.predict(probe), m.values[theirs])
    if kind == "m5":
        np.testing.assert_allclose(m.predict(probe), m.tree.predict(probe))


def test_j48_targets_in_88_equal_width_classes_and_leaf_values_are_class_centres(data):
    x, y = data
    m = trees.fit_leaf_model("j48", x, y, seed=0, **OPTS)
    width = (y.max() - y.min()) / 88
    k = (m.values - y.min()) / width - 0.5  # a class centre sits at an integer
    np.testing.assert_allclose(k, np.round(k), atol=1e-6)
    assert set(np.round(k).astype(int)) <= set(range(88))
    assert np.mean(np.abs(m.predict(x) - y)) < 0.5  # close to the targets it classifies


def test_floor32_rounds_thresholds_down_so_float32_tests_agree():
    v = np.array([0.1, 1.0, 2.5000000001, -0.3])
    f = trees.floor32(v)
    assert f.dtype == np.float32 and np.all(f.astype(np.float64) <= v)
    assert np.all(np.nextafter(f, np.float32(np.inf)).astype(np.float64) > v)


def test_isql_propagates_the_reward_through_the_successor_state():
    """A chain: from s < 0.5 action 1 pays 1 and leads to s' = s + 0.5; from s >= 0.5 action 0
    pays 3 and ends; anything else pays 0 and ends. With γ = 1 the second iteration values
    action 1 at s < 0.5 at 1 + 3 = 4 (the first only knows its reward, 1)."""
    rng = np.random.default_rng(0)
    s = rng.uniform(0, 1, (2000, 1)).astype(np.float32)
    a = rng.integers(0, 2, 2000)
    low = s[:, 0] < 0.5
    go = low & (a == 1)
    r = np.where(go, 1.0, np.where(~low & (a == 0), 3.0, 0.0))
    tup = {"s": s, "a": a, "r": r, "s2": np.where(go[:, None], s + 0.5, s), "terminal": ~go}
    opts = dict(OPTS, min_samples_leaf=20)
    one = trees.isql(tup, 2, "m5", 1, 1.0, 1.0, **opts)
    two = trees.isql(tup, 2, "m5", 2, 1.0, 1.0, **opts)
    probe = np.array([[0.2]], np.float32)
    assert one[1].predict(probe)[0] == pytest.approx(1.0, abs=0.05)
    assert two[1].predict(probe)[0] == pytest.approx(4.0, abs=0.1)
    assert two[0].predict(np.array([[0.8]], np.float32))[0] == pytest.approx(3.0, abs=0.05)


def test_table_arrays_pad_with_empty_boxes_and_zero_values(data):
    x, y = data
    models = [
        trees.fit_leaf_model("m5", x, y, seed=0, **OPTS),
        trees.fit_leaf_model("m5", x[:8], y[:8], seed=0, **OPTS),
    ]
    lo, hi, q = trees.table_arrays(models, 40, 3)
    assert lo.shape == (2, 40, 3) and q.shape == (40, 2)
    n0 = len(models[0].values)
    np.testing.assert_allclose(q[:n0, 0], models[0].values, rtol=1e-6)
    assert len(models[1].values) == 1 and q[0, 1] == pytest.approx(np.mean(y[:8]))  # too few to split
    assert np.all(q[n0:, 0] == 0) and np.all(lo[0, n0:] > hi[0, n0:])  # padding: empty boxes
    with pytest.raises(ValueError, match="max_leaf_nodes"):
        trees.table_arrays(models, 2, 3)
