"""Demonstrations from the demonstrators' own training episodes (Curran et al. 2016 §5.1 and their
code): the qualifying rules, whole episodes in training order, the spec checks, stable cache keys."""

import hashlib
import json

import jax.numpy as jnp
import numpy as np
import pytest

from jaxrl_hrc.algos.drrl import demos
from jaxrl_hrc.algos.drrl.training_demos import qualifies
from jaxrl_hrc.core.schema import ConfigError
from tests.algos.test_qlearning import GOAL_R, STEP_R, Chain

Q_STATIC = {"n_tilings": 2, "tiles_per_dim": 6}


def test_qualifies_by_length_and_by_return():
    length = jnp.array([50, 150, 250, 400, 700])
    ret = jnp.array([-10.0, -150.0, -250.0, -600.0, -900.0])
    reached = jnp.array([True, True, True, False, True])
    spec = demos.resolve_spec("demos", {"kind": "good", "min_length": 100})
    assert list(np.asarray(qualifies(spec, length, ret, reached))) == [False, True, True, False, False]
    bad = demos.resolve_spec("demos", {"kind": "bad", "min_length": 100})
    assert list(np.asarray(qualifies(bad, length, ret, reached))) == [False, False, False, False, True]
    ret_spec = dict(spec, criterion="return", source="training")  # > -300: reaching the goal not needed
    assert list(np.asarray(qualifies(ret_spec, length, ret, reached))) == [False, True, True, False, False]
    ret_bad = dict(bad, criterion="return", source="training")  # -1000 < return < -500
    assert list(np.asarray(qualifies(ret_bad, length, ret, reached))) == [False, False, False, True, True]


@pytest.mark.slow
def test_training_source_keeps_whole_qualifying_episodes_in_order():
    # Chain: 6 states, episodes of at most 4 steps, -0.1 per step and +1 at the goal
    spec = {
        "kind": "good",
        "source": "training",
        "criterion": "return",
        "good_min_return": 0.75,
        "n_states": 40,
        "train_steps": 3000,
        "n_learners": 2,
        "q_static": Q_STATIC,
        "q_hparams": {"epsilon": 0.1},
    }
    d = demos.collect(Chain(), spec)
    assert d.states.shape == (40, 1) and d.meta["source"] == "training" and d.meta["qualifying_states"] >= 40
    ids, starts, counts = np.unique(d.episode_id, return_index=True, return_counts=True)
    assert np.all(np.diff(d.episode_id) >= 0)  # training order
    for i, c in zip(starts[:-1], counts[:-1]):
        assert c == d.episode_length[i]  # whole episodes (the last may be cut at n_states)
    # return > 0.75 means at most 3 steps: -0.1 * (L - 1) + 1 > 0.75
    assert np.all(d.episode_length <= 3) and np.all(STEP_R * (d.episode_length - 1) + GOAL_R > 0.75)
    assert np.all(d.states >= 0.5)  # observations of Chain states (s + 0.5)


def test_training_spec_errors():
    with pytest.raises(ConfigError, match="demos.kind"):
        demos.resolve_spec("demos", {"kind": "random", "source": "training"})
    with pytest.raises(ConfigError, match="demos.criterion"):
        demos.resolve_spec("demos", {"kind": "good", "criterion": "return"})
    with pytest.raises(ConfigError, match="demos.bad_return"):
        demos.resolve_spec("demos", {"bad_return": [-100.0, -500.0]})
    with pytest.raises(ConfigError, match="demos.env_params.gravity"):
        demos.demo_params(Chain(), demos.resolve_spec("demos", {"env_params": {"gravity": 1.0}}))
    assert demos.demo_params(Chain(), demos.resolve_spec("demos", {"env_params": {"max_steps": 9}})).max_steps == 9


def test_cache_key_of_a_default_spec_is_unchanged(tmp_path, monkeypatch):
    # caches written before the training-source keys existed must still be found
    monkeypatch.setenv("JAXRL_HRC_CACHE", str(tmp_path))
    env = Chain()
    spec = demos.resolve_spec("demos", {"kind": "random", "n_states": 10})
    old = {k: v for k, v in spec.items() if k not in demos._NEW_KEYS}
    blob = json.dumps({"env": demos.env_id(env), "spec": old, "dtype": "float32"}, sort_keys=True)
    name = f"random_10_{hashlib.sha256(blob.encode()).hexdigest()[:16]}"
    demos.save_demos(tmp_path / "demos" / name, demos.Demos(np.full((10, 1), 7.0), np.ones(10), np.arange(10), {}))
    assert np.all(demos.get_demos(env, spec).states == 7.0)  # found in the cache, not collected
