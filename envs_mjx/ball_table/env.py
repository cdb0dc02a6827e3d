"""``BallTable``: collaborative ball balancing with a PD "human" (Haslum 2019 §4.1–4.3).

A board hangs by four strings from two bars; the "human" holds one bar, the "robot" (the
agent) the other. The goal point runs around the 0.13 m circle; reward per step
``r = 1 / (1 + (10 d)²)`` with d the ball–goal distance (m, board frame, eq. 4.5).
Terminated when the ball touches the railing, truncated after ``max_steps`` = 400.

Static options (they fix shapes or the program):
- ``dof`` ∈ {2, …, 6}: the robot's controlled dimensions, Table 4.2 (2: z, roll; 3: +y;
  4: +x; 5: +pitch; 6: +yaw); action entries follow the order x, y, z, roll, pitch, yaw
  restricted to those (``env.action_dims`` names them); the rest are held at rest.
- ``collaborator`` ∈ {"pd", "static"}: the PD human (``pd_human``) or a human holding still.
- ``obs`` ∈ {"own", "full"}: common entries plus the robot's own manipulator, or plus the
  human's too (``observe`` gives the layout; 43 and 67 entries).
- ``mode`` ∈ {"single", "robot_robot"}: robot_robot is §4.3.3 — one agent drives both
  manipulators at 5 DOF each (action = robot's 5 then human's 5), full observation.
- ``robot`` ∈ {"fetch", "mocap"}: "fetch" (the default, §4.2.2) holds each bar in a Fetch
  arm of Gymnasium-Robotics, whose gripper follows a welded mocap target as in Gym's Fetch
  envs (``fetch``, ``fetch_scene``), and observes Table 8.1's 15 joints, grip and bar
  force/torque sensors (61 and 103 entries); "mocap" (an ablation without arms) moves each
  bar directly as a mocap body (43 and 67 entries).

Goal (§4.3.1): it starts at the circle point closest to the ball's start and moves at
angular speed v in **rad/s** (counter-clockwise seen from above for v > 0).
Each action moves the grip by ``action · rate`` (clipped to [-1, 1] first), then the pose
offset is clipped to the workspace; during the env step the mocap pose is interpolated
linearly over the physics substeps so the strings never jerk.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct
from mujoco import mjx

from envs_mjx import spaces
from envs_mjx.ball_table import fetch as FM
from envs_mjx.ball_table import observe as O
from envs_mjx.ball_table import pd_human
from envs_mjx.ball_table import scene as S
from envs_mjx.core import Environment

DIMS = ("x", "y", "z", "roll", "pitch", "yaw")
DOF_DIMS = {  # Table 4.2
    2: ("z", "roll"),
    3: ("y", "z", "roll"),
    4: ("x", "y", "z", "roll"),
    5: ("x", "y", "z", "roll", "pitch"),
    6: DIMS,
}
COLLABORATORS = ("pd", "static")
OBS_MODES = ("own", "full")
MODES = ("single", "robot_robot")
ROBOTS = ("fetch", "mocap")
# robot="fetch" defaults, calibrated on the PD-alone grid only (Haslum 2019 §5.1's 10 x 10 P x D
# grid, v = 1; docs/results/ball_table_pd_baseline.md lists every setting tried and its grid):
# - pos_rate 0.05 m per step: Gym's Fetch action scale (fetch_env._set_action), which the
#   arm's inertia smooths (the mocap variant needs 0.02); rot_rate stays 0.1 rad
# - height_gain 0.75 m per unit of u_x, roll_gain = height_gain / 0.3 (a bar end moves as far
#   under roll as the bar under height, so both axes tilt the board alike): at 0.4 the loop is
#   so soft that D only adds damping and the best D is >= 0.4; at 1.0 a large D term turns
#   the arm's and the strings' lag into an instability (D >= 0.6 cells fail within 2-4 s). A
#   softer roll (height_gain / 0.4) lifts the D >= 0.77 partners but moves the best D to 0.32
#   (full grid: 49-347, D = 0.32 column 297 against 286 at 0.21)
# - pd_delay 1 env step (0.04 s of reaction on top of the arm's and the board's own lag): at
#   2 the low-D and high-P cells go unstable too
# - pd_noise 0.005 m: a person's reading of a ball's position on a table an arm's length away
#   is a few mm off; the derivative term amplifies it (D * sqrt(2) / dt), which is what makes
#   D >= 0.6 gradually poor and keeps even the best partner near 350 rather than 380-390
FETCH_PARAMS = {"pos_rate": 0.05, "height_gain": 0.75, "roll_gain": 0.75 / 0.3, "pd_delay": 1, "pd_noise": 0.005}
HUMAN, ROBOT = 0, 1  # manipulator index (scene.MANIPULATORS order, mocap order)


@struct.dataclass
class BallTableParams:
    max_steps: int = 400
    # collaborator ranges, sampled per episode (thesis "One collaborator": P=1, D=0.2, v=1)
    P_lo: float = 1.0
    P_hi: float = 1.0
    D_lo: float = 0.2
    D_hi: float = 0.2
    v_lo: float = 1.0  # goal angular speed, rad/s
    v_hi: float = 1.0
    goal_radius: float = 0.13  # m, §4.3.1
    start_radius: float = 0.1  # m, ball starts uniformly in this disc
    reward_scale: float = 10.0  # the 10 of eq. 4.5, 1/m
    # Fetch allows 0.05 m per step, but its arm's inertia smooths that; a mocap grip does
    # not, and random actions at 0.05 m/step shake the ball off the board. 0.02 m/step
    # (0.5 m/s, a brisk hand); a 0.1 rad roll moves a bar end (0.3 m out) 0.03 m, alike
    pos_rate: float = 0.02  # m per env step at |action| = 1
    rot_rate: float = 0.1  # rad per env step at |action| = 1 (2.5 rad/s)
    pos_range: float = 0.1  # m, workspace half-width per axis about the rest pose
    rot_range: float = 0.5  # rad, workspace half-width per angle
    # PD output scale (calibrated, docs/ball_table.md): roll_gain = height_gain / 0.3 moves a
    # bar end as far as height_gain moves the bar, so both axes tilt the board alike
    height_gain: float = 0.5  # m of human bar height per unit of u_x
    roll_gain: float = 0.5 / 0.3  # rad of human bar roll per unit of u_y
    # the PD human's reaction delay, env steps (0 .. pd_human.MAX_DELAY): it acts on the error
    # it saw that many steps ago; 0 (the mocap variant's calibration) reacts at once
    pd_delay: int = 0
    # the PD human's reading of the ball position (board frame) carries Gaussian noise of this
    # standard deviation (m), drawn per env step from the step key; 0 reads it exactly
    pd_noise: float = 0.0


@struct.dataclass
class BallTableState:
    qpos: jax.Array  # [14] board free joint, ball free joint (fetch: + 2 x 7 arm joints, [28])
    qvel: jax.Array  # [12] (fetch: [26])
    qacc_warmstart: jax.Array  # [nv] solver warm start carried between env steps
    grip: jax.Array  # [2, 6] pose offsets (x, y, z, roll, pitch, yaw) of human, robot
    grip_vel: jax.Array  # [2, 6] their rate over the last env step, per second
    tension: jax.Array  # [4] string pulls (N) after the last physics step, tendon order
    sensordata: jax.Array  # [nsensordata] after the last physics step (fetch: 38; mocap: none, [0])
    goal_angle: jax.Array  # rad
    pd_err: jax.Array  # [2] the PD human's last error (board frame, m)
    pd_hist: jax.Array  # [MAX_DELAY, 2] the errors before it, newest first (for pd_delay)
    P: jax.Array
    D: jax.Array
    v: jax.Array
    time: jax.Array  # int32


def _check(name, value, allowed):
    if value not in allowed:
        raise ValueError(f"BallTable: {name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")


def _select(dims):
    """[len(dims), 6] matrix putting action entries into the 6-D pose delta."""
    m = np.zeros((len(dims), 6))
    for row, name in enumerate(dims):
        m[row, DIMS.index(name)] = 1.0
    return m


class BallTable(Environment):
    """Ball table (see module docstring). Physics: ``n_substeps`` × ``timestep`` per env step."""

    def __init__(
        self,
        dof=5,
        collaborator="pd",
        obs=None,
        mode="single",
        n_substeps=S.N_SUBSTEPS,
        timestep=S.TIMESTEP,
        iterations=4,
        ls_iterations=8,
        robot="fetch",
    ):
        _check("robot", robot, ROBOTS)
        _check("mode", mode, MODES)
        _check("dof", dof, tuple(DOF_DIMS))
        _check("collaborator", collaborator, COLLABORATORS)
        if mode == "robot_robot":
            _check("obs (robot_robot observes both manipulators)", obs, (None, "full"))
            _check("dof (robot_robot drives 5 per manipulator)", dof, (5,))
        else:
            _check("obs", obs, (None,) + OBS_MODES)
        if int(n_substeps) < 1:
            raise ValueError(f"BallTable: n_substeps must be an int >= 1; got {n_substeps!r}")
        self.dof, self.collaborator, self.mode, self.robot = int(dof), collaborator, mode, robot
        self.obs_mode = "full" if mode == "robot_robot" else (obs or "own")
        self.n_substeps, self.timestep = int(n_substeps), float(timestep)
        self.dt = self.n_substeps * self.timestep  # s per env step
        self.name = "BallTable"
        dims = DOF_DIMS[self.dof]
        self._robot_map = _select(dims)
        self.action_dims = tuple(f"robot_{d}" for d in dims)
        if mode == "robot_robot":
            self.action_dims += tuple(f"human_{d}" for d in dims)
        self._obs_manips = (ROBOT,) if self.obs_mode == "own" else (ROBOT, HUMAN)

        if robot == "fetch":
            # the arms hold the bars at rest and the board hangs settled (ball at the centre)
            self.fetch = FM.fetch_model(self.timestep, int(iterations), int(ls_iterations))
            self.mj_model = self.fetch.mj_model
            d = mujoco.MjData(self.mj_model)
            d.qpos[:] = self.fetch.qpos0
            mujoco.mj_forward(self.mj_model, d)
            self._sensordata0 = self.fetch.sensordata0
        else:
            self.fetch = None
            self.mj_model = mujoco.MjModel.from_xml_string(S.scene_xml(self.timestep, iterations, ls_iterations))
            # settle the hanging board once (ball at the centre) so reset needs no physics
            d = mujoco.MjData(self.mj_model)
            for _ in range(int(round(3.0 / self.timestep))):
                mujoco.mj_step(self.mj_model, d)
            self._sensordata0 = np.zeros(0)
        self._qpos0 = np.array(d.qpos)
        self._tension0 = self._tension_np(d.ten_length, d.ten_velocity)
        self._mx = mjx.put_model(self.mj_model)
        self._d0 = mjx.make_data(self.mj_model)

    def default_params(self) -> BallTableParams:
        if self.robot == "fetch":
            return BallTableParams(**FETCH_PARAMS)
        return BallTableParams()

    # -- spaces -----------------------------------------------------------------------
    @property
    def obs_size(self) -> int:
        per = FM.N_MANIP if self.robot == "fetch" else O.N_MANIP
        return O.N_COMMON + per * len(self._obs_manips)

    def observation_space(self, params):
        return spaces.Box.of(np.full(self.obs_size, -np.inf), np.full(self.obs_size, np.inf))

    def action_space(self, params):
        n = len(self.action_dims)
        return spaces.Box.of(-np.ones(n), np.ones(n))

    # -- reset / step -----------------------------------------------------------------
    def reset_env(self, key, params):
        dtype = jnp.zeros(()).dtype
        k_r, k_a, k_p, k_d, k_v = jax.random.split(key, 5)
        # the ball's start is drawn from its own keys, so equal keys give equal starts
        # whatever the collaborator's ranges (the PD baseline relies on this)
        radius = params.start_radius * jnp.sqrt(jax.random.uniform(k_r, (), dtype))
        angle = jax.random.uniform(k_a, (), dtype, 0.0, 2 * jnp.pi)
        ball_xy = radius * jnp.stack([jnp.cos(angle), jnp.sin(angle)])
        qpos = jnp.asarray(self._qpos0, dtype)
        p_board, r_board = O.board_frame(qpos)
        ball = p_board + r_board @ jnp.stack(
            [ball_xy[0], ball_xy[1], jnp.asarray(S.BOARD_HALF_THICK + S.BALL_RADIUS, dtype)]
        )
        qpos = qpos.at[7:10].set(ball).at[10:14].set(jnp.array([1.0, 0.0, 0.0, 0.0], dtype))
        u = lambda k, lo, hi: lo + jax.random.uniform(k, (), dtype) * (hi - lo)
        goal_angle = jnp.arctan2(ball_xy[1], ball_xy[0])
        state = BallTableState(
            qpos=qpos,
            qvel=jnp.zeros(self.mj_model.nv, dtype),
            qacc_warmstart=jnp.zeros(self.mj_model.nv, dtype),
            grip=jnp.zeros((2, 6), dtype),
            grip_vel=jnp.zeros((2, 6), dtype),
            tension=jnp.asarray(self._tension0, dtype),
            sensordata=jnp.asarray(self._sensordata0, dtype),
            goal_angle=goal_angle,
            pd_err=O.goal_xy(goal_angle, params.goal_radius) - ball_xy,
            pd_hist=jnp.tile(O.goal_xy(goal_angle, params.goal_radius) - ball_xy, (pd_human.MAX_DELAY, 1)),
            P=u(k_p, params.P_lo, params.P_hi),
            D=u(k_d, params.D_lo, params.D_hi),
            v=u(k_v, params.v_lo, params.v_hi),
            time=jnp.zeros((), jnp.int32),
        )
        return self._obs(state, params), state

    def step_env(self, key, state, action, params):
        dtype = state.qpos.dtype
        action = jnp.clip(jnp.asarray(action, dtype), -1.0, 1.0)
        rate = self._rate(params, dtype)
        limit = jnp.stack([params.pos_range] * 3 + [params.rot_range] * 3).astype(dtype)
        n = self._robot_map.shape[0]
        robot_delta = self.pose_delta(action[:n], params)
        pd_err, pd_hist = state.pd_err, state.pd_hist
        if self.mode == "robot_robot":
            human_delta = self.pose_delta(action[n:], params)
        elif self.collaborator == "pd":
            ball, _ = O.ball_in_board(state.qpos, state.qvel)
            goal = O.goal_xy(state.goal_angle, params.goal_radius)
            pd_err = pd_human.perceived_error(goal, ball[:2], params.pd_noise, key)
            seen, seen_prev = pd_human.delayed(pd_err, state.pd_err, state.pd_hist, params.pd_delay)
            pd_hist = jnp.concatenate([state.pd_err[None], state.pd_hist[:-1]])
            u = pd_human.pd_command(seen, seen_prev, state.P, state.D, self.dt)
            target = pd_human.pd_target(u, params.height_gain, params.roll_gain)
            human_delta = pd_human.pd_delta(state.grip[HUMAN], target, rate)
        else:
            human_delta = jnp.zeros(6, dtype)
        grip = jnp.clip(state.grip + jnp.stack([human_delta, robot_delta]), -limit, limit)
        qpos, qvel, warm, tension, sensordata = self._simulate(state, state.grip, grip)
        state = state.replace(
            qpos=qpos,
            qvel=qvel,
            qacc_warmstart=warm,
            tension=tension,
            sensordata=sensordata,
            grip=grip,
            grip_vel=(grip - state.grip) / self.dt,
            pd_err=pd_err,
            pd_hist=pd_hist,
            goal_angle=state.goal_angle + state.v * self.dt,
        )
        ball, _ = O.ball_in_board(qpos, qvel)
        goal = O.goal_xy(state.goal_angle, params.goal_radius)
        dist = jnp.linalg.norm(goal - ball[:2])
        reward = 1.0 / (1.0 + (params.reward_scale * dist) ** 2)
        terminated = self.touches_railing(ball)
        info = {"distance": dist, "ball_height": ball[2]}  # ball centre above the board's mid-plane, m
        return self._obs(state, params), state, reward.astype(dtype), terminated, info

    @staticmethod
    def _rate(params, dtype):
        return jnp.stack([params.pos_rate] * 3 + [params.rot_rate] * 3).astype(dtype)

    def pose_delta(self, action, params):
        """6-D grip pose change (x, y, z, roll, pitch, yaw) of one manipulator's ``action``."""
        dtype = jnp.asarray(action).dtype
        return (action @ jnp.asarray(self._robot_map, dtype)) * self._rate(params, dtype)

    @staticmethod
    def touches_railing(ball):
        """Ball (board-frame position [3]) touches a rail (or is below the board's top).

        Geometric, not a contact query: the ball centre within one radius of a rail's inner
        face. A ball shaken into the air may land again; one that sinks below the top has
        gone through the board, which the physics must never do (tested), so it ends too.
        """
        edge = jnp.max(jnp.abs(ball[:2])) >= S.INNER_HALF
        return edge | (ball[2] < S.BOARD_HALF_THICK)

    def mocap_pose(self, grips):
        """Mocap positions [2, 3] and quaternions [2, 4] for the bar pose offsets ``grips`` [2, 6].

        mocap: the bars themselves; fetch: the grippers' weld targets (``fetch.gripper_target``).
        """
        if self.robot == "fetch":
            return FM.mocap_targets(grips)
        poses = [O.grip_pose(grips[i], i) for i in range(2)]
        return jnp.stack([p[0] for p in poses]), jnp.stack([p[1] for p in poses])

    def _simulate(self, state, grip_from, grip_to):
        """Run the physics substeps.

        mocap: the bars move linearly between the two poses over the substeps. fetch: as in
        Gym's Fetch envs, the mocap targets jump to the new command at the start of the env
        step and the weld, the arm's inertia and its damping carry the bars there.
        """
        d = self._d0.replace(qpos=state.qpos, qvel=state.qvel, qacc_warmstart=state.qacc_warmstart)
        if self.robot == "fetch":
            pos, quat = FM.mocap_targets(grip_to)
            d = d.replace(mocap_pos=pos.astype(d.qpos.dtype), mocap_quat=quat.astype(d.qpos.dtype))

            def fstep(d, _):
                return mjx.step(self._mx, d), None

            d, _ = jax.lax.scan(fstep, d, None, length=self.n_substeps)
            tension = self.string_tension(d.ten_length, d._impl.ten_velocity)
            return d.qpos, d.qvel, d.qacc_warmstart, tension, d.sensordata
        fracs = jnp.arange(1, self.n_substeps + 1, dtype=state.qpos.dtype) / self.n_substeps

        def substep(d, frac):
            g = grip_from + frac * (grip_to - grip_from)
            poses = [O.grip_pose(g[i], i) for i in range(2)]
            d = d.replace(mocap_pos=jnp.stack([p[0] for p in poses]), mocap_quat=jnp.stack([p[1] for p in poses]))
            return mjx.step(self._mx, d), None

        d, _ = jax.lax.scan(substep, d, fracs)
        tension = self.string_tension(d.ten_length, d._impl.ten_velocity)
        return d.qpos, d.qvel, d.qacc_warmstart, tension, state.sensordata

    def string_tension(self, length, velocity):
        """Pull (N) of each string: dead-band spring beyond 0.2 m plus the cord's damping."""
        m = self.mj_model
        stretch = jnp.maximum(length - jnp.asarray(m.tendon_lengthspring[:, 1], length.dtype), 0.0)
        return (
            jnp.asarray(m.tendon_stiffness, length.dtype) * stretch
            + jnp.asarray(m.tendon_damping, length.dtype) * velocity
        )

    def _tension_np(self, length, velocity):
        return np.asarray(self.string_tension(jnp.asarray(length), jnp.asarray(velocity)))

    # -- observation ------------------------------------------------------------------
    def _obs(self, state, params):
        goal = O.goal_xy(state.goal_angle, params.goal_radius)
        parts = [O.common_obs(state.qpos, state.qvel, goal)]
        if self.robot == "fetch":
            force, torque = self.fetch.bar_wrench(state.qpos, state.sensordata, state.tension)
            for i in self._obs_manips:
                parts.append(
                    self.fetch.manipulator_obs(state.qpos, state.qvel, state.sensordata, i, force[i], torque[i])
                )
            return jnp.concatenate(parts)
        force, torque = O.grip_wrench(state.qpos, state.grip, state.tension)
        for i in self._obs_manips:
            parts.append(O.manipulator_obs(state.grip[i], state.grip_vel[i], i, force[i], torque[i]))
        return jnp.concatenate(parts)

    def __repr__(self):
        return (
            f"BallTable(dof={self.dof}, collaborator={self.collaborator!r}, obs={self.obs_mode!r}, mode={self.mode!r}, "
            f"robot={self.robot!r})"
        )
