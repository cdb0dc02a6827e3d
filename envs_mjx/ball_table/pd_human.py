"""The PD "human" collaborator (Haslum 2019 §4.2.3, eqs. 4.1–4.4).

e_x = x_goal − x_ball, e_y = y_goal − y_ball in the board frame; per axis
u = K_p e + K_d ė with K_i = 0 and equal gains on both axes (K_p = P, K_d = D).
u_x drives the height of the human's bar, u_y its roll. ė is the backward difference
of e over one env step divided by its 0.04 s, i.e. de/dt in 1/s as eq. 4.3 writes it; it
is 0 on the first step. (Taken per step, without the division, the D term is 25 times
weaker: D = 0.2 is then a derivative time of 8 ms, and on the Fetch model's coarse grid
every cell scored 13-61 of 400: docs/results/ball_table_pd_baseline.md.)

What the human sees (``perceived_error``): the ball position with Gaussian noise of
``BallTableParams.pd_noise`` m per axis, drawn from the step key, and (``delayed``) as it
was ``pd_delay`` env steps ago. The noise is what makes a large D poor, as for a person:
the derivative of a noisy reading is noisier by D·√2/dt, so a high-D human shakes the table.

The thesis does not give the scale from u to the arm's motion; u is a pose *target*
relative to the human's rest pose (stable with PD, unlike a velocity command, which
would make the ball a triple integrator that no PD can stabilise):

    z_target    = height_gain · u_x            (m; raising the human's side rolls the
                                                ball toward the robot, +x)
    roll_target = −roll_gain · u_y             (rad; the bar's +y end goes down, the
                                                ball rolls toward +y)

(``pd_target``). The human reaches it through the robot's end-effector interface: a
pose change of at most the robot's action limit (``pos_rate``, ``rot_rate``) per step
(``pd_delta``), in the same workspace. The constants are calibrated on the PD-alone grid
(``env.FETCH_PARAMS``, scripts/ball_table_pd_baseline.py).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

MAX_DELAY = 8  # env steps (0.32 s) of reaction delay the state's error history can hold


def perceived_error(goal, ball_xy, noise, key):
    """e = goal − ball [2] (board frame, m) as the human reads it: ball position + N(0, noise²) per axis."""
    return goal - (ball_xy + noise * jax.random.normal(key, ball_xy.shape, ball_xy.dtype))


def delayed(err, err_prev, hist, delay):
    """(e, e_prev) the PD human sees with a reaction delay of ``delay`` env steps.

    The error sequence, newest first, is ``err`` (this step), ``err_prev`` (the last step),
    then ``hist`` [MAX_DELAY, 2]; the human sees entry ``delay`` and the one after it
    (for ė). ``delay`` is clipped to [0, MAX_DELAY]; 0 gives (err, err_prev).
    """
    seq = jnp.concatenate([err[None], err_prev[None], hist])
    d = jnp.clip(jnp.asarray(delay, jnp.int32), 0, MAX_DELAY)
    return seq[d], seq[d + 1]


def pd_command(err, err_prev, kp, kd, dt):
    """u = K_p e + K_d ė per axis; ``err``, ``err_prev`` [2] (m), ``dt`` (s) -> u [2]."""
    return kp * err + kd * (err - err_prev) / dt


def pd_target(u, height_gain, roll_gain):
    """Target pose offset [6] (x, y, z, roll, pitch, yaw) of the human's grip for command u [2]."""
    zero = jnp.zeros_like(u[0])
    return jnp.stack([zero, zero, height_gain * u[0], -roll_gain * u[1], zero, zero])


def pd_delta(grip, target, rate):
    """This step's pose change [6] toward ``target``, each axis clipped to ±``rate`` [6]."""
    return jnp.clip(target - grip, -rate, rate)
