"""Demonstrations (Curran et al. 2016 §5.1): kinds, episode-length criteria, save/load, cache."""

import json

import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc.algos.drrl import demos
from jaxrl_hrc.core.schema import ConfigError


@pytest.fixture(scope="module")
def mc3d():
    return envs_mjx.make("MountainCar3D")[0]


def _contiguous(d):
    """States of one episode are consecutive rows; a kept episode is whole (but the last)."""
    ids, starts, counts = np.unique(d.episode_id, return_index=True, return_counts=True)
    order = np.argsort(starts)
    for i in order[:-1]:
        assert counts[i] == d.episode_length[starts[i]], "a kept episode is cut"
    return ids


@pytest.mark.slow
def test_random_kind_and_roundtrip(mc3d, tmp_path):
    d = demos.collect(mc3d, {"kind": "random", "n_states": 1000, "seed": 3})
    assert d.states.shape == (1000, 4) and d.meta["kind"] == "random" and d.meta["count"] == 1000
    assert d.meta["seed"] == 3 and "MountainCar" in d.meta["env"]
    space = mc3d.observation_space(mc3d.default_params())
    assert np.all(d.states >= np.asarray(space.low) - 1e-6) and np.all(d.states <= np.asarray(space.high) + 1e-6)
    demos.save_demos(tmp_path / "r", d)
    back = demos.load_demos(tmp_path / "r.npz")
    np.testing.assert_array_equal(back.states, d.states)
    np.testing.assert_array_equal(back.episode_id, d.episode_id)
    assert back.meta == json.loads(json.dumps(d.meta))
    # same seed -> same states; other seed -> other states
    again = demos.collect(mc3d, {"kind": "random", "n_states": 1000, "seed": 3})
    np.testing.assert_array_equal(again.states, d.states)
    other = demos.collect(mc3d, {"kind": "random", "n_states": 1000, "seed": 4})
    assert not np.allclose(other.states, d.states)


@pytest.mark.slow
def test_good_and_bad_episode_lengths(mc3d):
    common = {"n_states": 150, "train_steps": 60_000, "n_learners": 2, "rollout_steps": 4000, "max_rollouts": 20}
    good = demos.collect(mc3d, dict(common, kind="good"))
    assert good.states.shape == (150, 4)
    assert np.all(good.episode_length <= 300) and np.all(good.episode_length >= 1)
    _contiguous(good)
    bad = demos.collect(mc3d, dict(common, kind="bad", n_states=100, rollout_steps=20_000))
    assert np.all((bad.episode_length >= 500) & (bad.episode_length <= 1000))
    _contiguous(bad)


def test_get_demos_cache_and_path(mc3d, tmp_path, monkeypatch):
    monkeypatch.setenv("JAXRL_HRC_CACHE", str(tmp_path / "cache"))
    spec = {"kind": "random", "n_states": 500, "seed": 1}
    first = demos.get_demos(mc3d, spec)
    files = list((tmp_path / "cache" / "demos").glob("*.npz"))
    assert len(files) == 1
    np.testing.assert_array_equal(demos.get_demos(mc3d, spec).states, first.states)
    from_file = demos.get_demos(mc3d, {"path": str(files[0]), "n_states": 200})
    np.testing.assert_array_equal(from_file.states, first.states[:200])
    with pytest.raises(ConfigError, match="fewer than n_states"):
        demos.get_demos(mc3d, {"path": str(files[0]), "n_states": 600})


def test_spec_validation():
    with pytest.raises(ConfigError, match="demos.kind"):
        demos.resolve_spec("demos", {"kind": "perfect"})
    with pytest.raises(ConfigError, match="bad_length"):
        demos.resolve_spec("demos", {"bad_length": [900, 500]})


@pytest.mark.slow
def test_best_kind_on_swimmer():
    env, _ = envs_mjx.make("Swimmer3", actions="discrete")
    spec = {
        "kind": "best",
        "n_states": 300,
        "train_steps": 2000,
        "n_learners": 2,
        "rollout_steps": 300,
        "q_static": {"low": [-3.1416, -4.0] * 3, "high": [3.1416, 4.0] * 3, "n_tilings": 4},
    }
    d = demos.collect(env, spec)
    assert d.states.shape == (300, 6)
    # only one learner's rollout is kept
    assert len({int(i) // 300 for i in d.episode_id}) == 1


def test_demo_backend_resolution(mc3d):
    """auto is XLA off a GPU (so CPU collections stay those of the XLA program); fused where asked;
    random and training-episode demonstrations are never fused; a bad name is a ConfigError."""
    spec = demos.resolve_spec("demos", {"kind": "good"})
    assert demos.demo_backend(mc3d, spec) == "xla"
    assert demos.demo_backend(mc3d, dict(spec, q_static={"backend": "fused"})) == "fused"
    rnd = demos.resolve_spec("demos", {"kind": "random", "q_static": {"backend": "fused"}})
    assert demos.demo_backend(mc3d, rnd) == "xla"
    with pytest.raises(ConfigError, match="backend"):
        demos.demo_backend(mc3d, dict(spec, q_static={"backend": "cuda"}))


@pytest.mark.slow
def test_fused_demonstrators_collect_and_cache_apart(mc3d, tmp_path, monkeypatch):
    """With q_static.backend fused (the kernel in Pallas' interpreter here) the demonstrators
    train on the fused Trainer, their rollouts qualify as the XLA collection's do, the metadata
    says which program trained them, and the cache keeps them apart from an XLA collection of
    the same spec."""
    q_static = {"backend": "fused", "n_tilings": 4, "tiles_per_dim": 4}
    spec = {"kind": "good", "n_states": 20, "train_steps": 300, "n_learners": 2, "q_static": q_static,
            "rollout_steps": 3000, "good_max_length": 2000, "max_rollouts": 2}  # fmt: skip
    monkeypatch.setenv("JAXRL_HRC_CACHE", str(tmp_path / "cache"))
    d = demos.get_demos(mc3d, spec)
    assert d.meta["backend"] == "fused" and d.states.shape == (20, 4)
    assert np.all(d.episode_length <= 2000) and np.all(np.isfinite(d.states))
    _contiguous(d)
    monkeypatch.setattr(demos, "demo_backend", lambda env, spec: "xla")  # the same spec, collected by XLA
    assert demos.get_demos(mc3d, spec).meta["backend"] == "xla"
    assert len(list((tmp_path / "cache" / "demos").glob("*.npz"))) == 2
