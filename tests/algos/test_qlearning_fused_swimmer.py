"""Fused Q-learning on the discrete-action swimmer: the kernel's env step is the library's
(``envs_mjx`` Swimmer, "scalar" solver, DiscreteTorques), and the kernel (in Pallas'
interpreter) equals its plain-JAX reference over hundreds of steps with resets inside."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc.algos import qlearning as ql
from jaxrl_hrc.algos.fused import swimmer as fs
from jaxrl_hrc.algos.fused import trainer as fqt
from jaxrl_hrc.algos.fused.envs import lanes_for
from jaxrl_hrc.algos.fused.program import stage_rows

HP = dict(alpha=0.1, gamma=0.99, epsilon=0.1)


def _static(n, **kw):
    box = [np.pi, 4.0] * n
    return dict(
        dict(
            total_steps=240,
            steps_per_update=80,
            n_tilings=8,
            tiles_per_dim=6,
            table_size=256,
            low=[-x for x in box],
            high=box,
            n_eval_episodes=1,
            eval_max_steps=10,
            max_episodes=8,
            backend="fused",
        ),
        **kw,
    )


@pytest.mark.parametrize("n", [3, pytest.param(6, marks=pytest.mark.slow)])
def test_env_step_matches_the_library(n):
    env, params = envs_mjx.make(f"Swimmer{n}", actions="discrete", solver="scalar")
    lanes = lanes_for(env)
    B = 16
    keys = jax.random.split(jax.random.key(0), B)
    _, states = jax.vmap(lambda k: env.reset(k, params))(keys)
    # random velocities too, so every term of the dynamics is exercised
    x = states.x.at[:, 3::2].set(jax.random.uniform(jax.random.key(1), (B, n), minval=-2, maxval=2))
    x = x.at[:, :2].set(jax.random.uniform(jax.random.key(2), (B, 2), minval=-0.5, maxval=0.5))
    states = states.replace(x=x)
    actions = jax.random.randint(jax.random.key(3), (B,), 0, lanes.n_actions)
    obs, nxt, reward, _, _, _ = jax.vmap(lambda s, a: env.step(jax.random.key(0), s, a, params))(states, actions)
    p = fs._p(fs.env_vector(params))
    lane_state = (x[:, 0], x[:, 1], *[x[:, 2 + 2 * i] for i in range(n)], *[x[:, 3 + 2 * i] for i in range(n)])
    s, r, term = lanes.step(lane_state, actions, p)
    assert term is None  # never terminates
    ours = np.stack([s[0], s[1]] + [v for i in range(n) for v in (s[2 + i], s[2 + n + i])], axis=1)
    np.testing.assert_allclose(ours, np.asarray(nxt.x), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(np.asarray(r), np.asarray(reward), rtol=1e-4, atol=1e-6)
    # the tile coder of the kernel is the library's on the observation
    cfg = ql.resolve_static(_static(n))
    prog = fqt.q_program(cfg, env)
    lib = jax.vmap(ql.make_tile_coder(cfg, env).active_tiles)(obs)
    np.testing.assert_array_equal(np.asarray(stage_rows(prog, lanes.obs(s))[0]), np.asarray(lib))


@pytest.mark.slow
def test_velocity_reward_is_the_library_s():
    """``reward="velocity"`` (Curran et al.'s code): Ẋ_G at the end of the step, as the env."""
    env, params = envs_mjx.make("Swimmer3", actions="discrete", reward="velocity")
    lanes = lanes_for(env)
    assert lanes.reward == "velocity"

    def both(key, a):
        _, state = env.reset(key, params)
        _, nxt, reward, _, _, _ = env.step(jax.random.key(0), state, a[0], params)
        x = state.x[None]
        s = (x[:, 0], x[:, 1], *[x[:, 2 + 2 * i] for i in range(3)], *[x[:, 3 + 2 * i] for i in range(3)])
        return reward, nxt.x[0], lanes.step(s, a, fs._p(fs.env_vector(params)))[1][0]

    reward, vx, r = jax.jit(both)(jax.random.key(4), jnp.array([5]))
    np.testing.assert_allclose(float(r), float(reward), rtol=1e-4, atol=1e-6)
    assert abs(float(reward) - float(vx)) < 1e-6 and abs(float(reward)) > 0


def _run(impl, n, learners=2):
    env, p = envs_mjx.make(f"Swimmer{n}", actions="discrete")
    p = p.replace(max_steps=35)  # episodes end inside every launch
    tr = fqt.make_fused_trainer(ql.resolve_static(_static(n)), env, impl=impl)
    train = jax.jit(jax.vmap(ql.train_from_trainer(tr), (0, None, None)))
    return train(jax.random.split(jax.random.key(5), learners), HP, p)


def _same(a, b):
    if jnp.issubdtype(a.dtype, jax.dtypes.prng_key):
        a, b = jax.random.key_data(a), jax.random.key_data(b)
    a, b = np.asarray(a), np.asarray(b)
    if np.issubdtype(a.dtype, np.floating):
        return np.allclose(a, b, rtol=1e-4, atol=1e-5)
    return np.array_equal(a, b)


@pytest.mark.slow
@pytest.mark.parametrize("n", [3, 6])
def test_kernel_matches_reference(n):
    ref_c, ref_m = _run("reference", n)
    ker_c, ker_m = _run("interpret", n)
    leaves = jax.tree_util.tree_leaves_with_path
    for (path, a), (_, b) in zip(leaves(ref_c), leaves(ker_c)):
        assert _same(a, b), jax.tree_util.keystr(path)
    for k in ref_m:
        assert _same(ref_m[k], ker_m[k]), k
    n_ep = np.asarray(ref_m["n_episodes"])
    assert (n_ep == 240 // 35).all()  # truncated episodes only
    lengths = np.asarray(ref_m["episode_length"])
    assert (lengths[:, : n_ep[0]] == 35).all()
    np.testing.assert_array_equal(np.asarray(ref_m["episode_end_step"])[0, :6], 35 * np.arange(1, 7))
    assert np.abs(np.asarray(ref_c.weights)).sum() > 0


def test_lowers_to_triton_under_vmap():
    env, p = envs_mjx.make("Swimmer6", actions="discrete")
    tr = fqt.make_fused_trainer(ql.resolve_static(_static(6, n_eval_episodes=0)), env, impl="kernel")
    c = jax.vmap(tr.init, (0, None, None))(jax.random.split(jax.random.key(0), 4), HP, p)
    exp = jax.export.export(
        jax.jit(jax.vmap(tr.update, (0, None, None))),
        platforms=["cuda"],
        disabled_checks=[jax.export.DisabledSafetyCheck.custom_call("__gpu$xla.gpu.triton")],
    )(c, HP, p)
    assert exp.mlir_module().count("xla.gpu.triton") == 1


def test_swimmer_configs_resolve_to_fused():
    env, _ = envs_mjx.make("Swimmer6", actions="discrete")
    assert ql.resolve_backend(ql.resolve_static(_static(6)), env) == "fused"
    full, _ = envs_mjx.make("Swimmer3", actions="discrete", obs="full")
    assert "angles" in fqt.unsupported(ql.resolve_static(_static(3)), full)
    assert "low/high" in fqt.unsupported(ql.resolve_static(_static(3, low=[], high=[])), env)
