"""Keepaway's soccer-server physics (García et al. §7.1) against hand-computed cycles: kicks
and their decay, dashes, collisions, stamina, turns, motion noise."""

import math

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.keepaway import physics
from envs_mjx.keepaway.params import KeepawayParams

P = KeepawayParams()
P0 = P.replace(noise=0.0)  # deterministic server
KICK, DASH, TURN = physics.KIND_KICK, physics.KIND_DASH, physics.KIND_TURN


_step_objects = jax.jit(physics.step_objects)  # one compile serves every physics test


def one_player_cycle(pos, body, ball, ball_vel, kind, power, angle, params=P0, vel=(0.0, 0.0), key=0):
    out = _step_objects(
        jax.random.PRNGKey(key),
        jnp.asarray([pos], jnp.float32),
        jnp.asarray([vel], jnp.float32),
        jnp.asarray([body], jnp.float32),
        jnp.asarray(ball, jnp.float32),
        jnp.asarray(ball_vel, jnp.float32),
        jnp.asarray([kind], jnp.int32),
        jnp.asarray([power], jnp.float32),
        jnp.asarray([angle], jnp.float32),
        params,
    )
    return [np.asarray(x) for x in out]


# ------------------------------------------------------------------------------ physics
def test_full_power_kick_then_decay():
    """Ball touching the body straight ahead: 100 * 0.027 = 2.7 m/cycle, then x0.94 per cycle."""
    x0 = P.player_size + P.ball_size  # dist_ball = 0, dir_diff = 0: the full kick power rate
    pos, vel, body, ball, bvel = one_player_cycle((0, 0), 0.0, (x0, 0), (0, 0), KICK, 100.0, 0.0)
    np.testing.assert_allclose(ball, [x0 + 2.7, 0], atol=1e-5)
    np.testing.assert_allclose(bvel, [2.7 * 0.94, 0], atol=1e-5)
    for t in range(2, 8):  # no more kicks: x_t = x0 + 2.7 (1 - 0.94^t) / (1 - 0.94)
        _, _, _, ball, bvel = one_player_cycle((0, 0), 0.0, ball, bvel, TURN, 0.0, 0.0)
        np.testing.assert_allclose(ball[0], x0 + 2.7 * (1 - 0.94**t) / 0.06, rtol=1e-5)
        np.testing.assert_allclose(bvel[0], 2.7 * 0.94**t, rtol=1e-5)


def test_kick_power_rate_falls_with_angle_and_distance():
    """Ball 90 degrees to the side, 0.35 m past the body edge: rate 0.027 (1 - 0.125 - 0.125)."""
    d = P.player_size + P.ball_size + 0.35
    _, _, _, ball, bvel = one_player_cycle((0, 0), 0.0, (0, d), (0, 0), KICK, 100.0, 0.0)
    eff = 100 * 0.027 * (1 - 0.25 * 0.5 - 0.25 * 0.35 / 0.7)
    np.testing.assert_allclose(ball, [eff, d], atol=1e-5)  # pushed along the body direction
    np.testing.assert_allclose(bvel, [eff * 0.94, 0], atol=1e-5)


def test_ball_speed_is_capped_and_kick_needs_the_ball_in_reach():
    x0 = P.player_size + P.ball_size
    _, _, _, ball, bvel = one_player_cycle((0, 0), 0.0, (x0, 0), (2.0, 0), KICK, 100.0, 0.0)
    np.testing.assert_allclose(ball, [x0 + 3.0, 0], atol=1e-5)  # 2.0 + 2.7 capped at ball_speed_max
    np.testing.assert_allclose(bvel, [3.0 * 0.94, 0], atol=1e-5)
    far = P.kickable_area + 0.01
    _, _, _, ball, bvel = one_player_cycle((0, 0), 0.0, (far, 0), (0, 0), KICK, 100.0, 0.0)
    np.testing.assert_allclose(ball, [far, 0], atol=1e-6)  # a kick fault: the ball does not move
    assert bool(physics.kickable(jnp.zeros(2), jnp.array([1.085, 0.0]), P))
    assert not bool(physics.kickable(jnp.zeros(2), jnp.array([1.086, 0.0]), P))


def test_dash_accelerates_and_decays():
    """Dash 100: +0.6 m/cycle^2, velocity x0.4 after each move (no cap reached: 0.6 / 0.6 = 1.0)."""
    pos, vel, v_pre, x = (0.0, 0.0), (0.0, 0.0), 0.0, 0.0
    for _ in range(6):
        pos, vel, _, _, _ = one_player_cycle(pos, 0.0, (20, 20), (0, 0), DASH, 100.0, 0.0, vel=vel)
        v_pre = 0.4 * v_pre + 0.6
        x += v_pre
        np.testing.assert_allclose(pos, [[x, 0]], atol=1e-5)
        np.testing.assert_allclose(vel, [[0.4 * v_pre, 0]], atol=1e-5)
        pos, vel = tuple(pos[0]), tuple(vel[0])


def test_dash_respects_accel_and_speed_limits():
    params = P0.replace(dash_power_rate=0.02)  # dash 100 asks for 2.0 m/cycle^2
    pos, vel, _, _, _ = one_player_cycle((0, 0), 0.0, (20, 20), (0, 0), DASH, 100.0, 0.0, params)
    np.testing.assert_allclose(pos, [[1.0, 0]], atol=1e-6)  # accel capped at player_accel_max
    pos, vel, _, _, _ = one_player_cycle(tuple(pos[0]), 0.0, (20, 20), (0, 0), DASH, 100.0, 0.0, params, tuple(vel[0]))
    np.testing.assert_allclose(pos, [[1.0 + 1.05, 0]], atol=1e-5)  # 0.4 + 1.0 capped at 1.05
    np.testing.assert_allclose(vel, [[1.05 * 0.4, 0]], atol=1e-6)


def test_collisions_separate_objects_and_bounce_them():
    """A ball rolled into a standing player: both pushed apart about their midpoint, ball vel x -0.1."""
    _, _, _, ball, bvel = one_player_cycle((0, 0), 0.0, (-1.0, 0), (0.9, 0), TURN, 0.0, 0.0)
    pos, vel, _, _, _ = one_player_cycle((0, 0), 0.0, (-1.0, 0), (0.9, 0), TURN, 0.0, 0.0)
    mid, half = -0.05, (0.3 + 0.085) / 2  # after the move the ball is at -0.1, 0.1 m from the player
    np.testing.assert_allclose(ball, [mid - half, 0], atol=1e-5)
    np.testing.assert_allclose(pos, [[mid + half, 0]], atol=1e-5)
    np.testing.assert_allclose(bvel, [-0.1 * 0.9 * 0.94, 0], atol=1e-6)
    _, _, _, ball, bvel = one_player_cycle(
        (0, 0), 0.0, (-1.0, 0), (0.9, 0), TURN, 0.0, 0.0, P0.replace(collisions=False)
    )
    np.testing.assert_allclose(ball, [-0.1, 0], atol=1e-6)  # switched off: the ball rolls through
    two = jax.jit(physics.collide)(
        jnp.array([[0.0, 0.0], [0.4, 0.0]]), jnp.array([[0.5, 0.0], [0.0, 0.0]]), jnp.array([0.3, 0.3])
    )
    np.testing.assert_allclose(np.asarray(two[0]), [[-0.1, 0], [0.5, 0]], atol=1e-5)  # 0.6 apart about x = 0.2
    np.testing.assert_allclose(np.asarray(two[1]), [[-0.05, 0], [0, 0]], atol=1e-7)


def test_stamina_limits_dashes_and_recovers_as_the_server_does():
    power, left = physics.dash_stamina(jnp.float32(100.0), jnp.float32(8000.0), P)
    assert (float(power), float(left)) == (100.0, 7900.0)
    power, left = physics.dash_stamina(jnp.float32(100.0), jnp.float32(20.0), P)
    assert (float(power), float(left)) == (70.0, 0.0)  # stamina + extra_stamina 50
    cases = [  # (stamina, effort, recovery) -> after Player::updateStamina
        ((7900.0, 1.0, 1.0), (7945.0, 1.0, 1.0)),
        ((7990.0, 1.0, 1.0), (8000.0, 1.0, 1.0)),  # capped at stamina_max
        ((2000.0, 1.0, 1.0), (2000.0 + 0.998 * 45, 0.995, 0.998)),  # <= 30%: effort, recovery fall
        ((5000.0, 0.7, 0.9), (5000.0 + 0.9 * 45, 0.71, 0.9)),  # >= 60%: effort recovers
        ((100.0, 0.6, 0.5), (100.0 + 0.5 * 45, 0.6, 0.5)),  # at their minimums
    ]
    server = P.replace(stamina_inc_max=45.0)  # the server's default (keepaway.sh sets 3500)
    for before, after in cases:
        got = physics.recover(*(jnp.float32(x) for x in before), server)
        np.testing.assert_allclose([float(x) for x in got], after, rtol=1e-6)
    off = P.replace(model_stamina=False)
    assert float(physics.dash_stamina(jnp.float32(100.0), jnp.float32(0.0), off)[0]) == 100.0
    np.testing.assert_allclose([float(x) for x in physics.recover(0.0, 0.6, 0.5, off)], [8000.0, 1.0, 1.0])
    # with the framework's stamina_inc_max = 3500 a full-power dash costs nothing lasting
    np.testing.assert_allclose([float(x) for x in physics.recover(7900.0, 1.0, 1.0, P)], [8000.0, 1.0, 1.0])


def test_turn_is_slowed_by_inertia():
    _, _, body, _, _ = one_player_cycle((0, 0), 0.0, (20, 20), (0, 0), TURN, 0.0, math.pi / 2)
    np.testing.assert_allclose(body, [math.pi / 2], atol=1e-6)
    _, _, body, _, _ = one_player_cycle((0, 0), 0.0, (20, 20), (0, 0), TURN, 0.0, math.pi / 2, vel=(0.2, 0))
    np.testing.assert_allclose(body, [math.pi / 4], atol=1e-6)  # 90 / (1 + 5 * 0.2)


def test_motion_noise_is_bounded_by_rand_times_speed():
    keys = jax.random.split(jax.random.PRNGKey(0), 256)

    def roll(key):
        return _step_objects(
            key,
            jnp.array([[20.0, 20.0]]),
            jnp.zeros((1, 2)),
            jnp.zeros(1),
            jnp.zeros(2),
            jnp.array([2.0, 0.0]),
            jnp.array([TURN]),
            jnp.zeros(1),
            jnp.zeros(1),
            P,
        )[3]

    ball = np.asarray(jax.jit(jax.vmap(roll))(keys))
    dev = np.linalg.norm(ball - [2.0, 0.0], axis=1)
    assert dev.max() <= 0.05 * 2.0 + 1e-6  # ball_rand * |v|
    assert dev.max() > 0.05  # and it is there
