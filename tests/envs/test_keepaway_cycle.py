"""One Keepaway server cycle: the hand-coded players' choices on constructed positions (pass,
hold, intercept, get open, takers) and the referee's possession and episode-end rules."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envs_mjx.keepaway import Keepaway, physics, policies
from envs_mjx.keepaway.params import KeepawayParams

P = KeepawayParams()
P0 = P.replace(noise=0.0)  # deterministic server
KICK, DASH, TURN = physics.KIND_KICK, physics.KIND_DASH, physics.KIND_TURN


def _state(env, keepers, takers, ball, body=None, ball_vel=(0.0, 0.0), params=P0):
    s = env.initial_state(jax.random.PRNGKey(0), params)
    pos = jnp.asarray(list(keepers) + list(takers), jnp.float32)
    body = physics.angle_of(jnp.asarray(ball) - pos) if body is None else jnp.asarray(body, jnp.float32)
    s = s.replace(pos=pos, body=body, ball_pos=jnp.asarray(ball, jnp.float32), ball_vel=jnp.asarray(ball_vel))
    h, _ = env.holder(s, params)
    return s.replace(decider=h)


@pytest.fixture(scope="module")
def env3():
    return Keepaway(3, 2)


@pytest.fixture(scope="module")
def probe3(env3):
    """One compiled cycle that also reports the players' commands and what they saw."""

    @jax.jit
    def probe(key, s, params, holder, has, action):
        w = policies.World(s.pos, s.vel, s.body, s.ball_pos, s.ball_vel, 3, params)
        return {
            "next": env3.cycle(key, s, params, holder, has, action),
            "commands": policies.all_commands(w, holder, has, action),
            "fastest": w.fastest_keeper,
            "pass_from": w.pass_from,
            "open": jax.vmap(lambda i: policies.open_point(i, w))(jnp.arange(3)),
        }

    return probe


@pytest.fixture(scope="module")
def cycle3(probe3):
    return lambda key, s, params, holder, has, action: probe3(key, s, params, holder, has, action)["next"]


@pytest.fixture(scope="module")
def commands3(probe3):
    return lambda s, holder, has, action: probe3(jax.random.PRNGKey(0), s, P0, holder, has, action)["commands"]


PASS_SCENE = dict(keepers=[(0, 0), (8, 3), (-10, -8)], takers=[(10, -10), (11, -11)], ball=(0.5, 0))


@pytest.mark.parametrize("action,mate", [(1, 1), (2, 2)])
def test_pass_kicks_ball_toward_the_kth_closest_teammate(env3, cycle3, action, mate):
    s = _state(env3, **PASS_SCENE, body=[0, 0, 0, 0, 0])
    s2 = cycle3(jax.random.PRNGKey(0), s, P0, jnp.int32(0), True, jnp.int32(action))
    v = np.asarray(s2.ball_vel)
    target = np.asarray(PASS_SCENE["keepers"][mate], float) - np.asarray(PASS_SCENE["ball"])
    assert abs(math.degrees(math.atan2(v[1], v[0]) - math.atan2(target[1], target[0]))) < 0.5
    want = float(policies.kick_speed_to_travel(np.linalg.norm(target), P.pass_end_speed, P.ball_decay))
    rate = P.kick_power_rate * (1 - 0.25 * (0.5 - 0.385) / 0.7)
    assert np.linalg.norm(v) == pytest.approx(min(want, 100 * rate) * 0.94, rel=2e-3)


def test_hold_keeps_the_ball_and_shields_it(env3, cycle3):
    # no taker within 5 m: the ball stays within kickable distance, cycle after cycle
    s = _state(env3, keepers=[(0, 0), (8, 3), (-10, -8)], takers=[(10, -10), (11, -11)], ball=(0.6, 0.2))
    for t in range(12):
        s = cycle3(jax.random.PRNGKey(t), s, P0, jnp.int32(0), True, jnp.int32(0))
        assert np.linalg.norm(np.asarray(s.ball_pos - s.pos[0])) <= P.kickable_area
    # a taker 3 m away: the ball ends up on the keeper's far side from it
    s = _state(env3, keepers=[(0, 0), (8, 3), (-10, -8)], takers=[(3, 0), (11, -11)], ball=(0.6, 0.0))
    s = s.replace(pos=s.pos.at[3].set(jnp.array([3.0, 0.0])), body=s.body.at[3].set(math.pi))
    side = []
    for t in range(3):
        s = cycle3(
            jax.random.PRNGKey(t),
            s.replace(pos=s.pos.at[3].set(jnp.array([3.0, 0.0]))),
            P0,
            jnp.int32(0),
            True,
            jnp.int32(0),
        )
        rel = np.asarray(s.ball_pos - s.pos[0])
        side.append(float(rel @ (np.array([3.0, 0.0]) - np.asarray(s.pos[0]))))
        assert np.linalg.norm(rel) <= P.kickable_area
    assert side[-1] < 0


def test_fastest_keeper_intercepts_and_the_others_get_open(probe3, env3):
    s = _state(env3, keepers=[(3, 0), (10, 10), (-10, -10)], takers=[(-12, 12), (-11, 12)], ball=(0, 0))
    out = probe3(jax.random.PRNGKey(0), s, P0, jnp.int32(0), False, jnp.int32(0))
    kind, power, angle = (np.asarray(x) for x in out["commands"])
    assert kind[0] == DASH and power[0] > 50  # facing the ball: runs at it
    fastest, pass_from, spots = out["fastest"], out["pass_from"], out["open"]
    assert int(fastest) == 0
    # the get-open spot against a NumPy transcription of leastCongestedPointForPassInRectangle
    pos, start = np.asarray(s.pos, float), np.asarray(pass_from, float)
    xs = np.linspace(-0.35, 0.35, 5) * 25
    for i in (1, 2):
        best, best_c = None, 1000.0
        for x in xs:
            for y in xs:
                pt = np.array([x, y])
                c = sum(1 / np.linalg.norm(pos[j] - pt) for j in range(5) if j != i)
                span = np.linalg.norm(pt - start)
                u = (pt - start) / span if span > 0 else np.zeros(2)
                blocked = False
                for tk in pos[3:]:
                    proj = start + ((tk - start) @ u) * u
                    blocked |= (
                        np.linalg.norm(tk - proj) < 0.3 * np.linalg.norm(proj - start)
                        and 0 <= (tk - start) @ u <= np.linalg.norm(pt - start)
                        and np.linalg.norm(start - tk) < np.linalg.norm(start - pt)
                    )
                if c < best_c and not blocked:
                    best, best_c = pt, c
        np.testing.assert_allclose(np.asarray(spots[i]), best, atol=1e-4)
        assert kind[i] in (DASH, TURN)


def test_takers_intercept_hold_and_leave_a_teammates_ball(commands3, env3):
    # a free ball: both takers (facing it) run at it
    s = _state(env3, keepers=[(10, 10), (11, -10), (-10, -10)], takers=[(4, 0), (0, 6)], ball=(0, 0))
    kind, power, _ = (np.asarray(x) for x in commands3(s, jnp.int32(0), False, jnp.int32(0)))
    assert kind[3] == DASH and kind[4] == DASH
    # T1 controls the ball: it holds (kicks it 0.3 of the margin in front), T2 waits facing it
    s = _state(env3, keepers=[(10, 10), (11, -10), (-10, -10)], takers=[(1.0, 0), (0, 6)], ball=(0, 0))
    kind, _, _ = (np.asarray(x) for x in commands3(s, jnp.int32(0), False, jnp.int32(0)))
    assert kind[3] == KICK and kind[4] == TURN
    # ... and once the ball sits there (0.595 m in front, still), holdBall leaves it
    s = _state(env3, keepers=[(10, 10), (11, -10), (-10, -10)], takers=[(0.595, 0), (0, 6)], ball=(0, 0))
    kind, _, _ = (np.asarray(x) for x in commands3(s, jnp.int32(0), False, jnp.int32(0)))
    assert kind[3] == TURN


# ------------------------------------------------------------- possession and episode end
def test_ball_leaving_the_region_ends_the_episode(env3, cycle3):
    s = _state(env3, keepers=[(0, 0), (8, 3), (-10, -8)], takers=[(10, -10), (11, -11)], ball=(12.0, 0.0))
    s = s.replace(ball_vel=jnp.array([1.0, 0.0]))
    s = cycle3(jax.random.PRNGKey(0), s, P0, jnp.int32(0), False, jnp.int32(0))
    assert bool(s.terminal) and float(s.ball_pos[0]) > 12.5


def test_taker_possession_for_four_cycles_ends_the_episode(env3, cycle3):
    s = _state(env3, keepers=[(10, 10), (11, -10), (-10, -10)], takers=[(0.7, 0), (0, 6)], ball=(0, 0))
    seen = []
    for t in range(5):
        assert not bool(s.terminal)
        s = cycle3(jax.random.PRNGKey(t), s, P0, jnp.int32(0), False, jnp.int32(0))
        seen.append(int(s.take_time))
    assert seen[:4] == [1, 2, 3, 4] and bool(s.terminal)  # KeepawayRef: take_time >= 4 -> over


def test_keeper_control_resets_the_taker_count_but_a_taker_beside_it_does_not(env3, cycle3):
    far = [(10, -10), (11, -11)]
    s = _state(env3, keepers=[(0, 0), (8, 3), (-10, -8)], takers=far, ball=(0.6, 0)).replace(take_time=jnp.int32(3))
    s = cycle3(jax.random.PRNGKey(0), s, P0, jnp.int32(0), True, jnp.int32(0))
    assert int(s.take_time) == 0
    s = _state(env3, keepers=[(0, 0), (8, 3), (-10, -8)], takers=[(1.2, 0), (11, -11)], ball=(0.6, 0))
    s = cycle3(jax.random.PRNGKey(0), s.replace(take_time=jnp.int32(2)), P0, jnp.int32(0), True, jnp.int32(0))
    assert int(s.take_time) == 3
