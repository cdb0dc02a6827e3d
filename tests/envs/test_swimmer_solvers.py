"""Coulom swimmer env steps: jit vs no-jit, vmap over keys and params, the solvers' forms and the
evaluation form (``Swimmer.for_evaluation``)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx import swimmer
from envs_mjx.swimmer import Swimmer, SwimmerParams
from tests.envs.test_swimmer_physics import random_states

P = SwimmerParams()


@pytest.mark.slow
def test_env_step_jit_vs_nojit_and_vmap():
    key = jax.random.PRNGKey(0)
    small = Swimmer(3, n_substeps=2)  # eager (no-jit) dispatch is slow: keep it small
    obs, state = small.reset(key, P)
    act = jnp.array([-6.0, 4.0])  # beyond ±5: clipped
    out_j = jax.jit(small.step)(key, state, act, P)
    out_n = small.step(key, state, act, P)
    for a, b in zip(jax.tree_util.tree_leaves(out_j), jax.tree_util.tree_leaves(out_n)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    clipped = jax.jit(small.step)(key, state, jnp.clip(act, -5, 5), P)
    np.testing.assert_allclose(out_j[1].x, clipped[1].x)
    env, params = envs_mjx.make("Swimmer6")
    act = jnp.linspace(-6, 6, 5)
    obs, state = env.reset(key, params)
    assert obs.shape == (12,) and state.x.shape == (14,)
    assert np.all(np.abs(obs[0::2]) <= 1) and np.all(obs[1::2] == 0)
    # vmap over keys and over params (viscosity) equals the per-element calls
    keys = jax.random.split(key, 3)
    obs_b, states = jax.vmap(env.reset, (0, None))(keys, params)
    ps = jax.tree_util.tree_map(lambda v: jnp.stack([v] * 3), params)
    ps = ps.replace(viscosity=jnp.array([5.0, 10.0, 20.0]))
    step_b = jax.jit(jax.vmap(env.step, (0, 0, None, 0)))
    out_b = step_b(keys, states, act, ps)
    step = jax.jit(env.step)
    for i in range(3):
        s_i = jax.tree_util.tree_map(lambda v: v[i], states)
        p_i = jax.tree_util.tree_map(lambda v: v[i], ps)
        o, s, r, *_ = step(keys[i], s_i, act, p_i)
        np.testing.assert_allclose(out_b[0][i], o, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(out_b[2][i], r, rtol=1e-4, atol=1e-8)


@pytest.mark.slow
def test_solvers_step_alike_and_auto_is_gauss_on_cpu():
    # the scalar control steps ("unrolled": all substeps as one graph, the GPU default;
    # "scalar": one substep per loop iteration) follow the array form; with other params too
    # (traced m, l, k, dt) and torques beyond the clip
    rng = np.random.default_rng(5)
    n, batch = 3, 16  # 6 links: the same code, 4x the CPU compile time
    x0 = jnp.asarray(random_states(rng, n, batch, vel=1.0), jnp.float32)
    states = jax.vmap(lambda x: swimmer.SwimmerState(jnp.zeros(2), x, jnp.zeros((), jnp.int32)))(x0)
    us = jnp.asarray(rng.uniform(-6, 6, (10, batch, n - 1)), jnp.float32)
    q = SwimmerParams(mass=1.5, length=0.8, viscosity=7.0, dt=0.03)
    runs = {}
    for solver in ("gauss", "unrolled", "scalar", "auto"):
        env = Swimmer(n, obs="full", solver=solver)

        def roll(s, u, env=env):
            _, s, r, *_ = jax.vmap(env.step_env, (None, 0, 0, None))(None, s, u, q)
            return s, (s.x, s.pos, r)

        runs[solver] = [np.asarray(v) for v in jax.jit(lambda s: jax.lax.scan(roll, s, us)[1])(states)]
    for solver in ("unrolled", "scalar"):
        for a, b in zip(runs[solver], runs["gauss"]):
            np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * np.abs(b).max())
        assert np.all(np.abs(runs[solver][0][..., 2::2]) <= np.pi)  # angles wrapped
        assert not np.array_equal(runs[solver][0], runs["gauss"][0])  # a different float graph
    # "scalar" keeps its substeps in a loop, "unrolled" traces them out (the trade of kernels
    # per step against compile time, docs/benchmarks.md)
    one_state = jax.tree.map(lambda v: v[0], states)

    def n_loops(solver):  # fori_loop with static bounds traces to a scan
        jaxpr = str(jax.make_jaxpr(Swimmer(n, obs="full", solver=solver).step_env)(None, one_state, us[0, 0], q))
        return jaxpr.count("scan[") + jaxpr.count("while[")

    assert n_loops("scalar") == 1 and n_loops("unrolled") == 0
    # "auto" compiles the gauss form on a CPU: one step is bit-equal to it
    one = {
        s: jax.jit(jax.vmap(Swimmer(n, obs="full", solver=s).step_env, (None, 0, 0, None)))(None, states, us[0], q)[1].x
        for s in ("gauss", "auto")
    }
    np.testing.assert_array_equal(one["auto"], one["gauss"])
    assert Swimmer(n).solver == "auto" and envs_mjx.make("Swimmer6")[0].solver == "auto"
    with pytest.raises(ValueError, match="solver must be one of"):
        Swimmer(n, solver="cholesky")


@pytest.mark.slow
def test_evaluation_form_rolls_unrolled_substeps_and_keeps_the_cpu_result(monkeypatch):
    from envs_mjx.wrappers import AutoReset, DiscreteTorques
    from jaxrl_hrc.algos import qlearning

    assert Swimmer(3).for_evaluation().solver == "auto_scalar"
    assert Swimmer(3, solver="unrolled").for_evaluation().solver == "scalar"
    for solver in ("gauss", "lu", "scalar", "auto_scalar"):
        env = Swimmer(3, solver=solver)
        assert env.for_evaluation() is env
    ev = Swimmer(6, obs="full", n_substeps=4).for_evaluation()
    assert (ev.n_links, ev.obs, ev.n_substeps) == (6, "full", 4)
    # wrappers keep themselves (and their levels) around the inner env's evaluation form
    disc = envs_mjx.make("Swimmer3", actions="discrete", levels=(-2.0, 2.0))[0]
    d_ev = disc.for_evaluation()
    assert isinstance(d_ev, DiscreteTorques) and d_ev.levels == (-2.0, 2.0) and d_ev.env.solver == "auto_scalar"
    auto = AutoReset(disc).for_evaluation()
    assert isinstance(auto, AutoReset) and auto.env.env.solver == "auto_scalar"
    mc = envs_mjx.make("MountainCar3D")[0]
    assert mc.for_evaluation() is mc and AutoReset(mc).for_evaluation().env is mc
    # "auto_scalar" traces the scalar form in a loop for the GPU and gauss for a CPU ...
    rng = np.random.default_rng(2)
    x0 = jnp.asarray(random_states(rng, 3, 4, vel=1.0), jnp.float32)
    states = jax.vmap(lambda x: swimmer.SwimmerState(jnp.zeros(2), x, jnp.zeros((), jnp.int32)))(x0)
    u = jnp.asarray(rng.uniform(-3, 3, (4, 2)), jnp.float32)
    one = jax.tree.map(lambda v: v[0], states)
    jaxpr = lambda s: str(jax.make_jaxpr(Swimmer(3, solver=s).step_env)(None, one, u[0], P))  # noqa: E731
    loops = {s: jaxpr(s).count("scan[") + jaxpr(s).count("while[") for s in ("auto", "auto_scalar", "gauss")}
    assert loops["auto_scalar"] == loops["auto"] + 1 == loops["gauss"] + 1  # gauss's fori_loop, + scalar's
    # ... so on a CPU its steps, and a greedy evaluation through it, equal gauss's bit for bit
    step = {
        s: jax.jit(jax.vmap(Swimmer(3, solver=s).step_env, (None, 0, 0, None)))(None, states, u, P)[1].x
        for s in ("gauss", "auto_scalar")
    }
    np.testing.assert_array_equal(step["auto_scalar"], step["gauss"])
    cfg = qlearning.resolve_static(
        dict(
            n_tilings=4,
            tiles_per_dim=4,
            table_size=4096,
            low=[-3.2, -4.0] * 3,
            high=[3.2, 4.0] * 3,
            total_steps=10,
            steps_per_update=10,
        )
    )
    coder = qlearning.make_tile_coder(cfg, Swimmer(3))
    qf = qlearning.LinearQ(coder.active_tiles, None, 1.0 / coder.n_active)
    w = jnp.asarray(rng.normal(size=(coder.n_features, 9)), jnp.float32)
    env, params = envs_mjx.make("Swimmer3", actions="discrete")
    run = jax.jit(lambda k: qlearning.evaluate(qf, env, k, w, params, 3, 30))
    new = np.asarray(run(jax.random.PRNGKey(1)))
    monkeypatch.setattr(Swimmer, "for_evaluation", lambda self: self)  # evaluate in the training form
    old = np.asarray(jax.jit(lambda k: qlearning.evaluate(qf, env, k, w, params, 3, 30))(jax.random.PRNGKey(1)))
    np.testing.assert_array_equal(new, old)
    assert new.shape == (3,) and np.all(new != 0)
