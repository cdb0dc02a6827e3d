"""The Keepaway SMDP env: the server's reset, decision points and rewards, truncation, spaces
and registry, jit == no jit, vmap over games == single games, general N vs M."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.keepaway import Keepaway, physics, policies
from envs_mjx.keepaway.params import KeepawayParams

P = KeepawayParams()
P0 = P.replace(noise=0.0)  # deterministic server
KICK, DASH, TURN = physics.KIND_KICK, physics.KIND_DASH, physics.KIND_TURN


@pytest.fixture(scope="module")
def env3():
    return Keepaway(3, 2)


@pytest.fixture(scope="module")
def jitted(env3):
    # unjitted wrappers around the env's one compiled cycle loop (shared by reset and step)
    return env3.reset, env3.step


def test_reset_places_players_as_the_server_does(env3):
    init = jax.jit(env3.initial_state)
    firsts = set()
    for seed in range(6):
        s = init(jax.random.PRNGKey(seed), P)
        pos = np.asarray(s.pos)
        corners = np.array([[-1, -1], [1, -1], [1, 1]]) * 12.5
        d = np.linalg.norm(pos[:3, None] - corners[None], axis=-1)  # keeper x corner
        assert sorted(np.argmin(d, axis=1).tolist()) == [0, 1, 2] and d.min(axis=1).max() <= 3 * math.sqrt(2)
        assert np.all(np.linalg.norm(pos[3:] - [-12.5, 12.5], axis=1) <= 3 * math.sqrt(2))
        np.testing.assert_allclose(np.asarray(s.ball_pos), [-8.5, -8.5])
        firsts.add(int(np.argmin(d[:, 0])))
    assert len(firsts) > 1  # which keeper starts by the ball is random


def test_smdp_step_rewards_and_decision_points(env3, jitted):
    reset, step = jitted
    obs, s = reset(jax.random.PRNGKey(1), P)
    assert int(s.cycle) > 0  # the first keeper ran to the ball before the first decision
    total, start_cycle, last = 0.0, int(s.cycle), {}
    for t in range(400):
        d = int(s.decider)
        kd = np.linalg.norm(np.asarray(s.pos[:3] - s.ball_pos), axis=1)
        assert d == int(np.argmin(kd)) and kd[d] <= P.kickable_area  # the keeper with the ball decides
        # hand-coded keepers, then random ones (which soon lose the ball)
        action = policies.hand_coded(None, obs, 3) if t < 40 else policies.random_policy(jax.random.PRNGKey(t), obs, 3)
        last[d] = int(s.cycle)
        obs, s, r, term, trunc, info = step(jax.random.PRNGKey(100 + t), s, action, P)
        assert float(r) == pytest.approx(int(info["cycles"]) * 0.1, abs=1e-5) and int(info["cycles"]) >= 1
        total += float(r)
        for k, c in last.items():  # each keeper's reward: time since its own last decision
            assert float(info["keeper_rewards"][k]) == pytest.approx((int(s.cycle) - c) * 0.1, abs=1e-4)
        assert set(np.flatnonzero(np.asarray(info["keeper_started"])).tolist()) == set(last)
        if term:
            break
    assert bool(term) and not bool(trunc)
    assert total + start_cycle * 0.1 == pytest.approx(float(info["episode_seconds"]), abs=1e-3)
    # after the end, steps change nothing
    obs2, s2, r2, term2, _, _ = step(jax.random.PRNGKey(0), s, 0, P)
    assert bool(term2) and float(r2) == 0.0 and int(s2.cycle) == int(s.cycle)


def test_hold_is_one_cycle_and_a_pass_hands_the_decision_on(env3, jitted):
    reset, step = jitted
    obs, s = reset(jax.random.PRNGKey(2), P0)
    for t in range(5):  # takers are far: holding keeps the ball, a decision every cycle
        obs, s, r, term, _, info = step(jax.random.PRNGKey(t), s, 0, P0)
        assert float(r) == pytest.approx(0.1) and not bool(term)
    passer = int(s.decider)
    order = np.argsort(np.linalg.norm(np.asarray(s.pos[:3] - s.pos[passer]), axis=1), stable=True)
    obs, s, r, term, _, info = step(jax.random.PRNGKey(9), s, 1, P0)
    assert not bool(term) and int(s.decider) == int(order[1])  # the closest teammate receives
    assert float(r) > 0.5  # the ball travelled for several cycles
    assert float(info["keeper_rewards"][passer]) == pytest.approx(float(r))


def test_truncation_at_max_cycles(env3, jitted):
    reset, step = jitted
    params = P0.replace(max_cycles=20)
    obs, s = reset(jax.random.PRNGKey(2), params)
    for t in range(40):
        obs, s, r, term, trunc, info = step(jax.random.PRNGKey(t), s, 0, params)
        if trunc or term:
            break
    assert bool(trunc) and not bool(term) and int(s.cycle) == 20


def test_spaces_and_registry(env3, jitted):
    reset, _ = jitted
    env, params = envs_mjx.make("Keepaway", n_keepers=3, n_takers=2)
    assert "Keepaway" in envs_mjx.registered()
    obs, s = reset(jax.random.PRNGKey(0), params)
    space = env.observation_space(params)
    assert space.shape == (13,) and space.contains(np.asarray(obs))
    assert env.action_space(params).n == 3 and env.action_space(params).contains(np.int32(2))
    assert env.observation_space(params).to_gymnasium().shape == (13,)
    env4, p4 = envs_mjx.make("Keepaway", n_keepers=4, n_takers=3)
    assert env4.observation_space(p4).shape == (19,) and env4.action_space(p4).n == 4
    with pytest.raises(envs_mjx.registry.EnvOptionError):
        envs_mjx.make("Keepaway", n_players=5)


def _episode(reset, step, seeds, actions, params):
    obs, s = reset(jax.random.PRNGKey(seeds), params)
    out = [obs]
    for t, a in enumerate(actions):
        obs, s, r, term, trunc, info = step(jax.random.PRNGKey(1000 * seeds + t), s, a, params)
        out += [obs, r]
    return out, s


@pytest.mark.slow
def test_jit_equals_no_jit(env3):
    reset, step = jax.jit(env3.reset), jax.jit(env3.step)
    actions = [0, 1, 0]
    got, s = _episode(reset, step, 3, actions, P)
    with jax.disable_jit():
        want, s_ref = _episode(env3.reset, env3.step, 3, actions, P)
    for a, b in zip(got, want):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), atol=1e-4)
    assert int(s.cycle) == int(s_ref.cycle)


@pytest.mark.slow
def test_vmap_over_games_equals_single_games(env3, jitted):
    reset, step = jitted
    seeds = [4, 5, 6]
    actions = [[0, 1, 2], [1, 0, 0], [2, 2, 1]]
    v_reset = jax.jit(jax.vmap(env3.reset, in_axes=(0, None)))
    v_step = jax.jit(jax.vmap(env3.step, in_axes=(0, 0, 0, None)))
    obs, s = v_reset(jnp.stack([jax.random.PRNGKey(i) for i in seeds]), P)
    batched = [obs]
    for t in range(3):
        keys = jnp.stack([jax.random.PRNGKey(1000 * i + t) for i in seeds])
        obs, s, r, term, trunc, info = v_step(keys, s, jnp.asarray([a[t] for a in actions]), P)
        batched += [obs, r]
    for g, seed in enumerate(seeds):
        single, _ = _episode(reset, step, seed, actions[g], P)
        for a, b in zip(single, batched):
            np.testing.assert_allclose(np.asarray(a), np.asarray(b)[g], atol=1e-4)


@pytest.mark.slow
def test_general_n_vs_m_runs_and_hand_coded_beats_random():
    """4 vs 3 plays; on 3 vs 2, the hand-coded keepers keep the ball longer than random ones."""
    env, params = envs_mjx.make("Keepaway", n_keepers=4, n_takers=3)
    obs, s = jax.jit(env.reset)(jax.random.PRNGKey(0), params)
    obs, s, r, term, trunc, info = jax.jit(env.step)(jax.random.PRNGKey(1), s, 0, params)
    assert obs.shape == (19,) and float(r) > 0

    env3 = Keepaway(3, 2)

    def episode(key, policy):
        k0, k1 = jax.random.split(key)
        obs, s = env3.reset(k0, P)

        def body(c):
            obs, s, k, _ = c
            k, ka, ks = jax.random.split(k, 3)
            obs, s, r, term, trunc, info = env3.step(ks, s, policy(ka, obs, 3), P)
            return obs, s, k, term | trunc

        _, s, _, _ = jax.lax.while_loop(lambda c: ~c[3], body, (obs, s, k1, jnp.zeros((), bool)))
        return s.cycle * P.seconds_per_cycle

    keys = jax.random.split(jax.random.PRNGKey(7), 32)
    dur = {
        name: float(jnp.mean(jax.jit(jax.vmap(lambda k, f=f: episode(k, f)))(keys)))
        for name, f in [("random", policies.random_policy), ("hand", policies.hand_coded)]
    }
    assert dur["hand"] > dur["random"] > 2.0
