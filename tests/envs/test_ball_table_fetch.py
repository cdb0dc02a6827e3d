"""BallTable(robot="fetch"): the bars held by Gymnasium-Robotics' Fetch arms (Haslum 2019 §4.2.2).

Fast tier: the scene built from the installed package's Fetch model (joints, limits, weld,
collisions), the settled rest pose, the Table 8.1 observation layout and the jitted reset.
Slow tier (one jitted single step and one jitted batched step, each compiled once for the
module; a Fetch step takes over a minute to compile on 2 CPU cores): vmap equals single,
the bar following its command through the arm, the weld holding the hanging board, a
random-action run staying finite with the ball on the board.
"""

import xml.etree.ElementTree as ET

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

import envs_mjx
from envs_mjx.ball_table import BallTable
from envs_mjx.ball_table import env as E
from envs_mjx.ball_table import fetch as FM
from envs_mjx.ball_table import fetch_scene as F
from envs_mjx.ball_table import observe as O
from envs_mjx.ball_table import scene as S

ON_TOP = S.BOARD_HALF_THICK + S.BALL_RADIUS
N_COMMON = O.N_COMMON


@pytest.fixture(scope="module")
def env():
    """6 DOF, full observation: both manipulators' 42 entries are observed."""
    return BallTable(dof=6, obs="full", robot="fetch")


@pytest.fixture(scope="module")
def still(env):
    """A human that does nothing (P = D = 0) and a fixed goal."""
    return env.default_params().replace(P_lo=0.0, P_hi=0.0, D_lo=0.0, D_hi=0.0, v_lo=0.0, v_hi=0.0)


@pytest.fixture(scope="module")
def step1(env):
    return jax.jit(env.step)


@pytest.fixture(scope="module")
def vstep(env):
    return jax.jit(jax.vmap(env.step, (0, 0, 0, None)))


def sensor(env, state, i):
    """(force, torque, grip position, grip velocity) of manipulator ``i``, each [3], as observed."""
    s = np.asarray(state.sensordata)[env.fetch.sensor_index[i]]
    force, torque = env.fetch.bar_wrench(state.qpos, state.sensordata, state.tension)
    return np.asarray(force[i]), np.asarray(torque[i]), s[6:9], s[9:12]


def c_engine_reads(env, state):
    """The C engine's force/torque sensors [2, 6] at ``state`` (mocaps at the commanded targets)."""
    m = env.mj_model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = np.asarray(state.qpos), np.asarray(state.qvel)
    pos, quat = env.mocap_pose(state.grip)
    d.mocap_pos[:], d.mocap_quat[:] = np.asarray(pos), np.asarray(quat)
    mujoco.mj_forward(m, d)
    return np.stack([d.sensordata[env.fetch.sensor_index[i][:6]] for i in range(2)])


def bar_pose_mj(env, state, i):
    """World position and quaternion of manipulator ``i``'s bar body (MuJoCo C forward)."""
    m = env.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = np.asarray(state.qpos)
    mujoco.mj_kinematics(m, d)
    return env.fetch.bar_pose(d.xpos, d.xquat, i)


def quat_angle(a, b):
    return 2 * np.arccos(min(1.0, abs(float(np.dot(a, b)))))


# -- scene ------------------------------------------------------------------------------
def test_scene_is_gyms_fetch_with_the_arm_only_active(env):
    m = env.mj_model
    assert (m.nq, m.nv, m.nmocap, m.neq, m.ntendon) == (14 + 14, 12 + 14, 2, 2, 4)
    gym = ET.parse(F.assets_dir() / "fetch" / "robot.xml").getroot()
    for p in F.PREFIXES:
        for j in F.ARM_JOINTS:
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}:{j}")
            assert jid >= 0
            src = gym.find(f".//joint[@name='robot0:{j}']")
            if src.get("range") is not None and src.get("limited") != "false":
                np.testing.assert_allclose(m.jnt_range[jid], np.array(src.get("range").split(), float))
                assert m.jnt_limited[jid]
            else:
                assert not m.jnt_limited[jid]
        for j in set(F.FETCH_JOINTS) - set(F.ARM_JOINTS):  # stationary: base, torso, head, fingers fixed
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{p}:{j}") == -1
    # Gym's weld between the mocap and the gripper, with its softness
    shared = ET.parse(F.assets_dir() / "fetch" / "shared.xml").getroot().find("equality/weld")
    for e in range(m.neq):
        assert m.eq_type[e] == mujoco.mjtEq.mjEQ_WELD
        assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.eq_obj2id[e]).endswith(":gripper_link")
        np.testing.assert_allclose(m.eq_solref[e], np.array(shared.get("solref").split(), float))
        np.testing.assert_allclose(m.eq_solimp[e][:3], np.array(shared.get("solimp").split(), float))


def test_only_the_ball_collides_and_meshes_are_visual(env):
    m = env.mj_model
    mesh = m.geom_type == mujoco.mjtGeom.mjGEOM_MESH
    assert mesh.sum() >= 2 * 10  # the Fetch's link meshes, from the package's stl folder
    assert np.all(m.geom_contype[mesh] == 0) and np.all(m.geom_conaffinity[mesh] == 0)
    colliding = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in np.flatnonzero(m.geom_contype)]
    assert colliding == ["ball"]
    board_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "board")
    assert set(m.geom_bodyid[np.flatnonzero(m.geom_conaffinity)]) == {board_body}


def test_rest_pose_holds_the_bars_where_the_mocap_scene_has_them(env):
    """Settled at rest, each bar sits at its mocap-scene pose; the board hangs level at its
    height; each bar's force sensor carries half the hanging load plus the bar's weight."""
    _, s = env.reset(jax.random.PRNGKey(0), env.default_params())
    for i in range(2):
        pos, quat = bar_pose_mj(env, s, i)
        want_pos, want_quat, _ = O.grip_pose(jnp.zeros(6), i)
        np.testing.assert_allclose(pos, want_pos, atol=1e-3)
        assert quat_angle(quat, np.asarray(want_quat)) < 3e-3
        force, torque, grip_pos, grip_vel = sensor(env, s, i)
        np.testing.assert_allclose(grip_pos, want_pos, atol=1e-3)  # Gym's grip site is at the bar's centre
        hanging = (S.BOARD_MASS + 4 * S.RAIL_MASS + S.BALL_MASS) * S.GRAVITY / 2
        assert abs(np.linalg.norm(force) - (hanging + F.BAR_MASS * S.GRAVITY)) < 0.05
        assert np.linalg.norm(torque) < 0.02 and np.linalg.norm(grip_vel) < 1e-3
    np.testing.assert_allclose(np.asarray(s.qpos[3:7]), [1, 0, 0, 0], atol=1e-3)
    assert abs(float(s.qpos[2]) - S.BOARD_Z) < 2e-3


def test_gripper_target_composes_with_the_bar_in_the_gripper():
    """gripper_target(g) followed by the bar's fixed offset in the gripper is grip_pose(g)."""
    g = jnp.array([0.03, -0.02, 0.05, 0.2, -0.1, 0.15])
    for i in range(2):
        gp, gq = FM.gripper_target(g, i)
        r = np.asarray(O.K.quat_to_mat(gq))
        bar_pos = np.asarray(gp) + r @ np.array(F.BAR_IN_GRIPPER_POS)
        bar_quat = np.asarray(O.K.quat_mul(gq, jnp.asarray(F.BAR_IN_GRIPPER_QUAT)))
        want_pos, want_quat, _ = O.grip_pose(g, i)
        np.testing.assert_allclose(bar_pos, want_pos, atol=1e-6)
        assert quat_angle(bar_quat, np.asarray(want_quat)) < 1e-5


def test_observation_layout_and_option_checks(env):
    params = env.default_params()
    key = jax.random.PRNGKey(1)
    for kwargs, n_obs, n_act in [
        ({"obs": "own"}, N_COMMON + 42, 5),
        ({"obs": "full"}, N_COMMON + 84, 5),
        ({"mode": "robot_robot"}, N_COMMON + 84, 10),
    ]:
        e = BallTable(robot="fetch", **kwargs)
        obs, _ = e.reset(key, params)
        assert obs.shape == (n_obs,) == e.observation_space(params).shape
        assert e.action_space(params).shape == (n_act,)
    with pytest.raises(ValueError, match="robot"):
        BallTable(robot="ur5")
    obs, s = env.reset(key, params)
    obs = np.asarray(obs)
    for k, i in enumerate((1, 0)):  # full: robot, then human
        block = obs[N_COMMON + 42 * k : N_COMMON + 42 * (k + 1)]
        joints, vels = block[:15], block[15:30]
        locked = np.setdiff1d(np.arange(15), FM.ARM_SLOTS)
        assert np.all(joints[locked] == 0) and np.all(vels[locked] == 0)
        np.testing.assert_allclose(joints, 0.0, atol=1e-6)  # at rest: joints relative to the rest pose
        force, torque, grip_pos, grip_vel = sensor(env, s, i)
        np.testing.assert_allclose(block[30:33], grip_pos)
        np.testing.assert_allclose(block[33:36], grip_vel)
        np.testing.assert_allclose(block[36:39], force)
        np.testing.assert_allclose(block[39:42], torque)


def test_fetch_is_the_default_model_with_its_calibrated_constants():
    e, params = envs_mjx.make("BallTable", dof=2)
    assert e.robot == "fetch" and BallTable().robot == "fetch"
    assert e.obs_size == N_COMMON + 42  # Table 8.1: 15 joints, 15 velocities, grip, force, torque
    for name, value in E.FETCH_PARAMS.items():
        assert float(getattr(params, name)) == pytest.approx(value), name
    # the mocap ablation keeps its own constants: no reaction delay, an exact reading of the ball
    mocap = BallTable(dof=2, robot="mocap").default_params()
    assert mocap.pd_delay == 0 and mocap.pd_noise == 0.0 and mocap.height_gain == 0.5


def test_jitted_batched_reset_is_the_eager_one(env):
    params = env.default_params().replace(P_lo=0.1, P_hi=1.25, D_lo=0.1, D_hi=1.1)
    keys = jax.random.split(jax.random.PRNGKey(2), 8)
    out = jax.jit(jax.vmap(env.reset, (0, None)))(keys, params)
    eager = env.reset(keys[5], params)
    one = jax.tree_util.tree_map(lambda x: x[5], out)
    jax.tree_util.tree_map(lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-6), eager, one)
    assert out[0].shape == (8, env.obs_size)


# -- stepping (slow: MJX compiles) ------------------------------------------------------
@pytest.mark.slow
def test_vmap_equals_single_and_deterministic(env, step1, vstep):
    params = env.default_params()
    keys = jax.random.split(jax.random.PRNGKey(3), 3)
    _, states = jax.vmap(env.reset, (0, None))(keys, params)
    actions = jax.random.uniform(jax.random.PRNGKey(4), (3, 6), minval=-1, maxval=1)
    out_v = vstep(keys, states, actions, params)
    for i in range(3):
        s_i = jax.tree_util.tree_map(lambda x: x[i], states)
        out_1 = step1(keys[i], s_i, actions[i], params)
        again = step1(keys[i], s_i, actions[i], params)
        jax.tree_util.tree_map(lambda x, y: np.testing.assert_array_equal(x, y), out_1, again)
        # batched and single XLA programs round differently: the solver state (warm start,
        # entries up to ~60) agrees to 1e-3, the physical state and observation tighter
        jax.tree_util.tree_map(lambda x, y: np.testing.assert_allclose(x[i], y, rtol=1e-3, atol=1e-3), out_v, out_1)
        np.testing.assert_allclose(out_v[1].qpos[i], out_1[1].qpos, atol=1e-5)
        np.testing.assert_allclose(out_v[0][i], out_1[0], rtol=1e-4, atol=1e-4)
    assert out_v[0].shape == (3, env.obs_size) and np.all(np.asarray(out_v[1].time) == 1)


@pytest.mark.slow
def test_bar_follows_its_command_through_the_arm(env, step1, still):
    """The robot raises its bar 5 cm and rolls it 0.2 rad over 5 steps, then holds: the arm
    lags the command while moving (inertia, weld compliance) and settles on it within 3 mm
    and 0.02 rad; its joints move and the grip velocity sensor sees the motion."""
    _, s = env.reset(jax.random.PRNGKey(0), still)
    assert (still.pos_rate, still.rot_rate) == (0.05, 0.1)  # the fetch defaults (Gym's 0.05 m)
    action = jnp.array([0.0, 0.0, 0.2, 0.4, 0.0, 0.0])  # z 0.01 m, roll 0.04 rad per step
    lag, speed = [], []
    for t in range(5):
        obs, s, *_ = step1(jax.random.PRNGKey(t), s, action, still)
        pos, _ = bar_pose_mj(env, s, 1)
        lag.append(np.linalg.norm(pos - np.asarray(O.grip_pose(s.grip[1], 1)[0])))
        speed.append(np.linalg.norm(sensor(env, s, 1)[3]))
    np.testing.assert_allclose(np.asarray(s.grip[1]), [0, 0, 0.05, 0.2, 0, 0], atol=1e-6)
    assert max(lag) > 1e-3  # not a teleport: the arm trails the moving target
    assert max(speed) > 0.1  # m/s, the grip sensor reads the motion (0.25 m/s commanded)
    for t in range(25):
        obs, s, *_ = step1(jax.random.PRNGKey(10 + t), s, jnp.zeros(6), still)
    pos, quat = bar_pose_mj(env, s, 1)
    want_pos, want_quat, _ = O.grip_pose(s.grip[1], 1)
    assert np.linalg.norm(pos - np.asarray(want_pos)) < 3e-3
    assert quat_angle(quat, np.asarray(want_quat)) < 0.02
    joints = np.asarray(obs[N_COMMON : N_COMMON + 15])
    assert np.abs(joints).max() > 0.05  # the arm's joints carried it there
    human_pos, _ = bar_pose_mj(env, s, 0)  # the still human's bar stayed put
    assert np.linalg.norm(human_pos - np.asarray(O.grip_pose(jnp.zeros(6), 0)[0])) < 3e-3


@pytest.mark.slow
def test_weld_holds_the_bar_under_the_board(env, vstep, still):
    """Commands held still for 40 steps (1.6 s) from several starts: the board's weight hangs
    on the arms through the welds, no bar sags or drifts by more than 2 mm, and the observed
    force/torque (MJX's sensors plus the strings' pull, ``bar_wrench``) is what the C
    engine's sensors read in the same state."""
    keys = jax.random.split(jax.random.PRNGKey(5), 2)
    _, s = jax.vmap(env.reset, (0, None))(keys, still)
    zero = jnp.zeros((2, 6))
    for t in range(40):
        _, s, *_ = vstep(jax.random.split(jax.random.PRNGKey(t), 2), s, zero, still)
    for b in range(2):
        sb = jax.tree_util.tree_map(lambda x: x[b], s)
        for i in range(2):
            pos, _ = bar_pose_mj(env, sb, i)
            assert np.linalg.norm(pos - np.asarray(O.grip_pose(jnp.zeros(6), i)[0])) < 2e-3
            assert np.linalg.norm(sensor(env, sb, i)[0]) > 3.0  # still carrying its share of the load
        c = c_engine_reads(env, sb)
        for i in range(2):
            force, torque, *_ = sensor(env, sb, i)
            np.testing.assert_allclose(force, c[i, :3], atol=0.05)
            np.testing.assert_allclose(torque, c[i, 3:], atol=0.01)


@pytest.mark.slow
def test_random_actions_stay_finite_and_ball_stays_on_board(env, vstep):
    params = env.default_params().replace(P_lo=0.1, P_hi=1.25, D_lo=0.1, D_hi=1.1)
    keys = jax.random.split(jax.random.PRNGKey(6), 2)
    _, s = jax.vmap(env.reset, (0, None))(keys, params)
    heights, ends = [], 0
    for t in range(60):
        k = jax.random.split(jax.random.PRNGKey(100 + t), 3)
        a = jax.random.uniform(k[0], (2, 6), minval=-1, maxval=1)
        obs, s, r, term, _, info = vstep(k[1:], s, a, params)
        assert np.isfinite(np.asarray(obs)).all() and np.isfinite(np.asarray(r)).all()
        heights.append(np.asarray(info["ball_height"]))
        if bool(term.any()):
            ends += 1
            _, fresh = jax.vmap(env.reset, (0, None))(k[1:], params)
            s = jax.tree_util.tree_map(
                lambda a, b: jnp.where(term.reshape((-1,) + (1,) * (a.ndim - 1)), b, a), s, fresh
            )
    assert (np.array(heights) - ON_TOP).min() > -0.005  # the ball never sinks into the board
