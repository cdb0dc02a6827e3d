"""IDRRL options for Curran et al.'s code: strict transfer threshold, the frozen stages' majority
action and its reward shaping, projected-stage ranges from the state box, every option in a run."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc.algos.drrl import demos as demos_mod
from jaxrl_hrc.algos.drrl import idrrl, stages
from jaxrl_hrc.algos.drrl.transfer import transfer_init, transfer_step
from jaxrl_hrc.approx.projection import box_range


def _episode(n_updates, n_unchanged, strict):
    t = transfer_init()
    rule = dict(n_stages=3, threshold=0.95, patience=1, min_episodes=1, strict=strict)
    for i in range(n_updates):
        t, frac, adv = transfer_step(t, jnp.asarray(i < n_unchanged), jnp.asarray(i == n_updates - 1), **rule)
    return float(frac), bool(adv)


def test_strict_threshold_needs_more_than_it():
    frac, adv = _episode(20, 19, strict=False)
    assert frac == pytest.approx(0.95) and adv  # exactly 95 %: converged with >=
    assert not _episode(20, 19, strict=True)[1]  # but not with Curran et al.'s >
    assert _episode(40, 39, strict=True)[1]


def test_majority_action_of_frozen_stages():
    # 3 stages of one row each; stage k's Q is weights[k]; the current stage (2) does not vote
    rows = jnp.arange(3)[:, None]
    w = jnp.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 2.0, 0.0], [9.0, 0.0, 0.0, 0.0]])
    assert int(idrrl.majority_action(w, rows, 2)) == 2
    w = w.at[1].set(jnp.array([0.0, 5.0, 0.0, 0.0]))  # a 1-1 tie between actions 2 and 1: lowest wins
    assert int(idrrl.majority_action(w, rows, 2)) == 1
    assert int(idrrl.majority_action(w, rows, 1)) == 2  # only stage 0 frozen


@pytest.fixture(scope="module")
def mc3d_stages():
    env, _ = envs_mjx.make("MountainCar3D")
    rng = np.random.default_rng(0)
    states = rng.uniform([-1.2, -1.2, -0.07, -0.07], [0.6, 0.6, 0.07, 0.07], (300, 4)).astype(np.float32)
    fake = demos_mod.Demos(states, np.full(300, 300), np.arange(300) // 300, {"count": 300})
    cfg = idrrl.resolve_static(
        {
            "n_tilings": 4,
            "tiles_per_dim": 5,
            "stage_range": "box",
            "pca_scale": False,
            "diag_samples": 0,
            "tiles_per_var": [10, 10, 3, 3],
        }
    )
    orig = demos_mod.get_demos
    demos_mod.get_demos = lambda env, spec: fake
    try:
        st = stages.build_stages(cfg, env, [1, 2, 3], full=True)
    finally:
        demos_mod.get_demos = orig
    return env, cfg, st


@pytest.mark.slow
def test_box_stage_range_and_full_stage_tiles(mc3d_stages):
    env, cfg, st = mc3d_stages
    space = env.observation_space(env.default_params())
    low, high = np.asarray(space.low, float), np.asarray(space.high, float)
    for k, d in enumerate((1, 2, 3)):
        lo, hi = box_range(st.pca, low, high, d)
        np.testing.assert_allclose(st.coders[k].low, lo, rtol=1e-5)
        np.testing.assert_allclose(st.coders[k].high, hi, rtol=1e-5)
        assert st.coders[k].tiles_per_dim == (5,) * d  # projected stages: tiles_per_dim
    assert st.coders[-1].tiles_per_dim == (10, 10, 3, 3)  # the full state: tiles_per_var
    # corners of the box project at least as far as any state does
    z = np.asarray(jax.vmap(lambda s: st.features(s, 1))(jnp.asarray(low + 0.3 * (high - low), jnp.float32)))
    assert np.all(z >= np.asarray(st.coders[1].low) - 1e-6) and np.all(z <= np.asarray(st.coders[1].high) + 1e-6)


@pytest.mark.slow
def test_every_option_in_one_run(mc3d_stages, monkeypatch):
    env, _, _ = mc3d_stages
    rng = np.random.default_rng(1)
    states = rng.uniform([-1.2, -1.2, -0.07, -0.07], [0.6, 0.6, 0.07, 0.07], (300, 4)).astype(np.float32)
    monkeypatch.setattr(
        demos_mod, "get_demos", lambda env, spec: demos_mod.Demos(states, states[:, 0], states[:, 0], {})
    )
    static = {
        "n_tilings": 4,
        "tiles_per_dim": 5,
        "total_steps": 6000,
        "steps_per_update": 3000,
        "n_eval_episodes": 0,
        "max_episodes": 32,
        "episode_budget": 6,
        "initial_weight_noise": 0.01,
        "terminal_bootstrap": True,
        "strict_threshold": True,
        "reuse_shaping": -0.1,
        "patience": 1,
        "min_stage_episodes": 1,
        "max_stage_episodes": 2,
        "table_size": 500,
        "table_layout": "shared",
        "dims": [2, 3],
    }
    tr = idrrl.make_trainer(static, env)
    params = env.default_params().replace(max_steps=200)
    c = jax.jit(tr.init)(jax.random.PRNGKey(0), None, params)
    w0 = np.asarray(c.weights)
    # d = 2, 3 stay dense (4 x 6^d < 500 slots); the full state hashes into one shared table of 500
    assert w0.shape == (4 * 36 + 4 * 216 + 500, 5) and tr.n_updates == 2
    assert w0.min() >= 0 and w0.max() < 0.01 and w0[-500:].min() > 0 and w0[:144].min() > 0  # noise in every stage
    update = jax.jit(lambda c: tr.update(c, None, params))
    c = update(update(c))
    m = tr.metrics(c)
    assert int(m["n_episodes"]) == 6 and int(c.log.steps) == int(m["episode_end_step"][5])
    assert list(np.asarray(m["episode_stage"][:6])) == [0, 0, 1, 1, 2, 2]  # forced by max_stage_episodes
