"""BallTable(robot="mocap") (Haslum 2019), the ablation without arms: model, API, physics probes, PD human, DOFs, observations.

CPU-sized: every jitted function is compiled once per module (fixtures), rollouts are a
few dozen steps except the one 400-step stability rollout over a small batch. Compiling the
MJX step takes over 10 s of CPU, so every test that steps the physics is in the slow tier;
the fast tier checks the model, options, spaces, the action map and the reset distribution.
"""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

import envs_mjx
from envs_mjx import AutoReset
from envs_mjx.ball_table import BallTable
from envs_mjx.ball_table import env as E
from envs_mjx.ball_table import observe as O
from envs_mjx.ball_table import pd_human as H
from envs_mjx.ball_table import scene as S

ON_TOP = S.BOARD_HALF_THICK + S.BALL_RADIUS


@pytest.fixture(scope="module")
def env2():
    return BallTable(robot="mocap", dof=2, collaborator="pd")


@pytest.fixture(scope="module")
def step2(env2):
    return jax.jit(env2.step)


@pytest.fixture(scope="module")
def vreset(env2):
    """A jitted reset over a batch of 256 keys: one compile for every reset test."""
    return jax.jit(jax.vmap(env2.reset, (0, None)))


@pytest.fixture(scope="module")
def still(env2):
    """Params with a human that does nothing (P = D = 0) and a fixed goal."""
    return env2.default_params().replace(P_lo=0.0, P_hi=0.0, D_lo=0.0, D_hi=0.0, v_lo=0.0, v_hi=0.0)


def place_ball(env, state, xy, vel=(0.0, 0.0)):
    """State with the ball resting at board-frame ``xy`` (board level, at rest) and velocity."""
    qpos = state.qpos.at[7:10].set(jnp.asarray(env._qpos0[0:3]) + jnp.array([xy[0], xy[1], ON_TOP]))
    qvel = jnp.zeros_like(state.qvel).at[6:8].set(jnp.asarray(vel))
    return state.replace(qpos=qpos, qvel=qvel)


def run(step, state, action, params, n):
    out = []
    for t in range(n):
        obs, state, r, term, trunc, info = step(jax.random.PRNGKey(t), state, jnp.asarray(action), params)
        out.append((obs, state, r, term, info))
    return out


# -- model and options -------------------------------------------------------------------
def test_model_compiles_and_hangs_level(env2):
    m = env2.mj_model
    assert (m.nq, m.nv, m.nmocap, m.ntendon) == (14, 12, 2, 4)
    qpos0 = env2._qpos0
    np.testing.assert_allclose(qpos0[3:7], [1, 0, 0, 0], atol=1e-6)  # level
    # four taut strings share the hanging weight
    weight = sum(m.body_mass) * S.GRAVITY
    np.testing.assert_allclose(env2._tension0, weight / 4, rtol=2e-3)


def test_registered_and_bad_options():
    env, params = envs_mjx.make("BallTable", dof=3, obs="full", robot="mocap")
    assert isinstance(env, BallTable) and env.dof == 3 and params.max_steps == 400
    for kwargs, name in [
        ({"dof": 7}, "dof"),
        ({"collaborator": "human"}, "collaborator"),
        ({"obs": "all"}, "obs"),
        ({"mode": "pair"}, "mode"),
        ({"mode": "robot_robot", "dof": 3}, "dof"),
        ({"mode": "robot_robot", "obs": "own"}, "obs"),
    ]:
        with pytest.raises(ValueError, match=name):
            BallTable(robot="mocap", **kwargs)


def test_action_and_observation_sizes():
    for dof in (2, 3, 4, 5, 6):
        env = BallTable(robot="mocap", dof=dof)
        assert env.action_space(env.default_params()).shape == (dof,)
        assert env.action_dims == tuple(f"robot_{d}" for d in E.DOF_DIMS[dof])
    key = jax.random.PRNGKey(0)
    for kwargs, n_obs, n_act in [({"obs": "own"}, 43, 5), ({"obs": "full"}, 67, 5), ({"mode": "robot_robot"}, 67, 10)]:
        env = BallTable(robot="mocap", **kwargs)
        params = env.default_params()
        obs, _ = env.reset(key, params)
        assert obs.shape == (n_obs,) == env.observation_space(params).shape
        assert env.action_space(params).shape == (n_act,)


@pytest.mark.parametrize("dof", [2, 3, 4, 5, 6])
def test_action_maps_onto_table_4_2_dims(dof):
    env = BallTable(robot="mocap", dof=dof)
    params = env.default_params()
    delta = np.asarray(env.pose_delta(jnp.ones(dof), params))
    controlled = [E.DIMS.index(d) for d in E.DOF_DIMS[dof]]
    rate = np.array([params.pos_rate] * 3 + [params.rot_rate] * 3)
    expect = np.where(np.isin(np.arange(6), controlled), rate, 0.0)
    np.testing.assert_allclose(delta, expect, rtol=1e-6)


def test_pd_human_law_by_hand():
    """Haslum 2019 eqs. 4.1-4.4 as the env applies them: u = P e + D de/dt per board axis, u_x
    sets the human's bar height and u_y (negated) its roll, and the grip moves toward that
    target by at most the rate limit per axis."""
    err, prev = jnp.array([0.05, -0.02]), jnp.array([0.03, -0.02])
    u = np.asarray(H.pd_command(err, prev, 1.2, 0.4, 0.04))
    np.testing.assert_allclose(u, [1.2 * 0.05 + 0.4 * 0.02 / 0.04, 1.2 * -0.02], rtol=1e-6)
    target = np.asarray(H.pd_target(jnp.asarray(u), 0.5, 1.6))
    np.testing.assert_allclose(target, [0, 0, 0.5 * u[0], -1.6 * u[1], 0, 0], rtol=1e-6)
    grip = jnp.array([0.0, 0.0, 0.01, 0.2, 0.0, 0.0])
    rate = jnp.array([0.02] * 3 + [0.1] * 3)
    delta = np.asarray(H.pd_delta(grip, jnp.asarray(target), rate))
    # z: 0.13 - 0.01 clipped to 0.02; roll: 0.0384 - 0.2 clipped to -0.1
    np.testing.assert_allclose(delta, [0, 0, 0.02, -0.1, 0, 0], rtol=1e-6)
    small = np.asarray(H.pd_delta(grip, grip + 0.001, rate))
    np.testing.assert_allclose(small, 0.001, rtol=1e-4)  # inside the limit: the full step


# -- reset ------------------------------------------------------------------------------
def test_reset_distribution_and_goal_start(env2, vreset):
    params = env2.default_params()
    obs, state = vreset(jax.random.split(jax.random.PRNGKey(1), 256), params)
    ball, goal = obs[:, 2:4], obs[:, 0:2]
    r = np.linalg.norm(ball, axis=1)
    assert r.max() <= params.start_radius + 1e-6 and np.median(r) > 0.05  # uniform over the disc
    np.testing.assert_allclose(np.linalg.norm(goal, axis=1), params.goal_radius, rtol=1e-5)
    # goal starts at the circle point closest to the ball: same direction from the centre
    np.testing.assert_allclose(goal / params.goal_radius, ball / r[:, None], atol=1e-4)
    assert np.all(np.asarray(state.time) == 0)


def test_reset_samples_collaborator_ranges_and_jit_matches(env2, vreset):
    params = env2.default_params().replace(P_lo=0.1, P_hi=1.25, D_lo=0.1, D_hi=1.1, v_lo=-1.5, v_hi=1.5)
    keys = jax.random.split(jax.random.PRNGKey(2), 256)
    out = vreset(keys, params)
    s = out[1]
    for x, lo, hi in ((s.P, 0.1, 1.25), (s.D, 0.1, 1.1), (s.v, -1.5, 1.5)):
        assert lo <= float(x.min()) < lo + 0.1 * (hi - lo) and hi - 0.1 * (hi - lo) < float(x.max()) <= hi
    # the jitted, batched reset is the plain (eager) one of each key
    eager = env2.reset(keys[3], params)
    one = jax.tree_util.tree_map(lambda x: x[3], out)
    jax.tree_util.tree_map(lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-7), eager, one)


# -- step: API, determinism, vmap -------------------------------------------------------
@pytest.mark.slow
def test_step_deterministic_and_vmap_over_collaborators(env2, step2):
    base = env2.default_params()
    keys = jax.random.split(jax.random.PRNGKey(4), 3)
    Ps, Ds, Vs = jnp.array([0.3, 1.0, 1.2]), jnp.array([0.1, 0.2, 0.9]), jnp.array([-1.0, 1.0, 1.5])
    batch = base.replace(P_lo=Ps, P_hi=Ps, D_lo=Ds, D_hi=Ds, v_lo=Vs, v_hi=Vs)
    axes = jax.tree_util.tree_map(lambda x: 0 if jnp.ndim(x) else None, batch)
    _, states = jax.vmap(env2.reset, (0, axes))(keys, batch)
    actions = jnp.full((3, 2), 0.5)
    vstep = jax.jit(jax.vmap(env2.step, (0, 0, 0, axes)))
    out_v = vstep(keys, states, actions, batch)
    for i in range(3):
        p = base.replace(
            P_lo=float(Ps[i]),
            P_hi=float(Ps[i]),
            D_lo=float(Ds[i]),
            D_hi=float(Ds[i]),
            v_lo=float(Vs[i]),
            v_hi=float(Vs[i]),
        )
        s_i = jax.tree_util.tree_map(lambda x: x[i], states)
        out_1 = step2(keys[i], s_i, actions[i], p)
        again = step2(keys[i], s_i, actions[i], p)
        jax.tree_util.tree_map(lambda x, y: np.testing.assert_array_equal(x, y), out_1, again)
        jax.tree_util.tree_map(lambda x, y: np.testing.assert_allclose(x[i], y, rtol=1e-4, atol=1e-5), out_v, out_1)
    assert np.all(np.asarray(out_v[1].time) == 1)


@pytest.mark.slow
def test_reward_formula_and_observed_distance(env2, step2):
    params = env2.default_params()
    _, s = env2.reset(jax.random.PRNGKey(5), params)
    for obs, _, r, _, info in run(step2, s, [0.3, -0.2], params, 5):
        d = float(np.linalg.norm(obs[0:2] - obs[2:4]))
        assert float(info["distance"]) == pytest.approx(d, abs=1e-6)
        assert float(r) == pytest.approx(1.0 / (1.0 + (10.0 * d) ** 2), rel=1e-5)


# -- physics probes ---------------------------------------------------------------------
@pytest.mark.slow
def test_level_still_board_keeps_centred_ball(env2, step2, still):
    _, s = env2.reset(jax.random.PRNGKey(0), still)
    s = place_ball(env2, s, (0.0, 0.0))
    out = run(step2, s, [0.0, 0.0], still, 25)
    ball = [np.asarray(O.ball_in_board(st.qpos, st.qvel)[0]) for _, st, _, _, _ in out]
    assert np.abs(np.array(ball)[:, :2]).max() < 1e-3
    assert not any(bool(t) for *_, t, _ in out)


@pytest.mark.slow
def test_tilted_board_rolls_ball_downhill(env2, step2, still):
    _, s = env2.reset(jax.random.PRNGKey(0), still)
    s = place_ball(env2, s, (0.0, 0.0))
    # robot (at +x) raises its bar: the board slopes down toward the human (-x)
    xy = np.asarray(run(step2, s, [1.0, 0.0], still, 12)[-1][0][2:4])
    assert xy[0] < -0.01 and abs(xy[1]) < 0.3 * abs(xy[0])
    # robot rolls its bar 0.1 rad (+roll about its forward axis, world -x): its world -y
    # end goes up; small enough that all four strings stay taut (larger rolls slacken one)
    _, s1, *_ = step2(jax.random.PRNGKey(0), s, jnp.array([0.0, 0.5]), still)
    xy = np.asarray(run(step2, s1, [0.0, 0.0], still, 12)[-1][0][2:4])
    assert xy[1] > 0.01 and abs(xy[0]) < 0.3 * abs(xy[1])


@pytest.mark.slow
def test_touching_railing_terminates(env2, step2, still):
    _, s = env2.reset(jax.random.PRNGKey(0), still)
    s = place_ball(env2, s, (S.INNER_HALF - 0.004, 0.0), vel=(0.5, 0.0))
    terms = [bool(t) for *_, t, _ in run(step2, s, [0.0, 0.0], still, 3)]
    assert terms[0] or terms[1]
    assert bool(BallTable.touches_railing(jnp.array([0.0, -S.INNER_HALF, ON_TOP])))
    assert not bool(BallTable.touches_railing(jnp.array([0.2, 0.2, ON_TOP])))


@pytest.mark.slow
def test_pd_human_response_sign(env2, step2):
    """Goal to the +x / +y of a centred ball: the human tilts the board so the ball goes there."""
    params = env2.default_params().replace(v_lo=0.0, v_hi=0.0)
    _, s = env2.reset(jax.random.PRNGKey(0), params)
    s = place_ball(env2, s, (0.0, 0.0))
    for angle, axis in ((0.0, 0), (np.pi / 2, 1)):
        st = s.replace(
            goal_angle=jnp.asarray(angle, jnp.float32),
            pd_err=O.goal_xy(jnp.asarray(angle), params.goal_radius).astype(jnp.float32),
        )
        out = run(step2, st, [0.0, 0.0], params, 10)
        grip = np.asarray(out[0][1].grip[E.HUMAN])
        if axis == 0:
            assert grip[2] > 0 and grip[3] == 0  # raises its side (at -x)
        else:
            assert grip[3] < 0 and abs(grip[2]) < 1e-6  # lowers its +y end
        # mostly along the error; a large roll slackens a string and also lifts the
        # human's side a little (docs/ball_table.md), hence no tighter bound on the other axis
        xy = np.asarray(out[-1][0][2:4])
        assert xy[axis] > 0.01 and abs(xy[1 - axis]) < 0.7 * xy[axis]


@pytest.mark.slow
def test_matches_mujoco_c_engine(env2, step2):
    """Same mocap motion in MuJoCo's C engine gives the same board, ball and string pulls."""
    params = env2.default_params()
    _, s = env2.reset(jax.random.PRNGKey(6), params)
    states = [s] + [st for _, st, *_ in run(step2, s, [0.6, -0.4], params, 8)]
    m, d = env2.mj_model, mujoco.MjData(env2.mj_model)
    d.qpos[:] = np.asarray(s.qpos)
    for a, b in zip(states[:-1], states[1:]):
        for k in range(1, env2.n_substeps + 1):
            g = np.asarray(a.grip) + k / env2.n_substeps * (np.asarray(b.grip) - np.asarray(a.grip))
            for i in range(2):
                pos, quat, _ = O.grip_pose(jnp.asarray(g[i]), i)
                d.mocap_pos[i], d.mocap_quat[i] = np.asarray(pos), np.asarray(quat)
            mujoco.mj_step(m, d)
    last = states[-1]
    np.testing.assert_allclose(np.asarray(last.qpos), d.qpos, atol=2e-4)
    np.testing.assert_allclose(np.asarray(last.tension), env2._tension_np(d.ten_length, d.ten_velocity), atol=5e-3)


# -- dof, collaborators, robot_robot ---------------------------------------------------
@pytest.mark.slow
def test_uncontrolled_dofs_stay_fixed_and_workspace_holds(env2, step2):
    params = env2.default_params()
    _, s = env2.reset(jax.random.PRNGKey(7), params)
    acts = jax.random.uniform(jax.random.PRNGKey(8), (20, 2), minval=-1, maxval=1)
    grips = []
    for t in range(20):
        _, s, *_ = step2(jax.random.PRNGKey(t), s, acts[t], params)
        grips.append(np.asarray(s.grip))
    grips = np.array(grips)
    robot = grips[:, E.ROBOT]
    assert np.all(robot[:, [0, 1, 4, 5]] == 0.0) and np.abs(robot[:, [2, 3]]).max() > 0
    assert np.all(grips[:, E.HUMAN, [0, 1, 4, 5]] == 0.0)  # the PD human only moves z and roll
    assert np.abs(grips[..., :3]).max() <= params.pos_range + 1e-6
    assert np.abs(grips[..., 3:]).max() <= params.rot_range + 1e-6


@pytest.mark.slow
def test_static_collaborator_and_robot_robot_drive_the_right_grips():
    static = BallTable(robot="mocap", dof=2, collaborator="static")
    p = static.default_params()
    _, s = static.reset(jax.random.PRNGKey(0), p)
    _, s, *_ = jax.jit(static.step)(jax.random.PRNGKey(1), s, jnp.array([1.0, 1.0]), p)
    assert np.all(np.asarray(s.grip[E.HUMAN]) == 0) and np.asarray(s.grip[E.ROBOT])[[2, 3]].min() > 0

    rr = BallTable(robot="mocap", mode="robot_robot")
    p = rr.default_params()
    _, s = rr.reset(jax.random.PRNGKey(0), p)
    action = jnp.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.5, 0.0, 0.0])  # robot still; human x, y, z
    obs, s, *_ = jax.jit(rr.step)(jax.random.PRNGKey(1), s, action, p)
    np.testing.assert_allclose(np.asarray(s.grip[E.ROBOT]), 0.0)
    np.testing.assert_allclose(
        np.asarray(s.grip[E.HUMAN]), [p.pos_rate, -p.pos_rate, 0.5 * p.pos_rate, 0, 0, 0], rtol=1e-6
    )
    assert obs.shape == (67,)


@pytest.mark.slow
def test_400_random_steps_stable_at_every_dof():
    """A batch per DOF under random actions with auto-reset: finite, ball never leaves the top.

    One compile serves all DOFs: a 6-DOF env with actions masked to each DOF's Table 4.2
    dims is exactly that DOF's env (``test_action_maps_onto_table_4_2_dims``).
    """
    env = BallTable(robot="mocap", dof=6, collaborator="pd")
    wrapped = AutoReset(env)
    params = env.default_params().replace(P_lo=0.1, P_hi=1.25, D_lo=0.1, D_hi=1.1, v_lo=-1.5, v_hi=1.5)
    masks = np.array([[float(d in E.DOF_DIMS[dof]) for d in E.DIMS] for dof in (2, 3, 4, 5, 6) for _ in range(2)])

    def rollout(key, mask):
        _, state = wrapped.reset(key, params)

        def body(state, k):
            ka, ks = jax.random.split(k)
            a = jax.random.uniform(ka, (6,), minval=-1, maxval=1) * mask
            obs, state, r, term, trunc, info = wrapped.step(ks, state, a, params)
            edge = jnp.max(jnp.abs(info["final_obs"][2:4]))
            return state, (jnp.all(jnp.isfinite(obs)) & jnp.isfinite(r), term, info["ball_height"], edge)

        _, out = jax.lax.scan(body, state, jax.random.split(key, 400))
        return out

    finite, term, height, edge = jax.jit(jax.vmap(rollout))(jax.random.split(jax.random.PRNGKey(9), len(masks)), masks)
    finite, term, height, edge = map(np.asarray, (finite, term, height, edge))
    assert finite.all()
    # shaken hard the ball may hop, but it never sinks far into the board, let alone through
    assert (height - ON_TOP).min() > -0.005
    assert term.sum() > 0 and np.all(edge[term] >= S.INNER_HALF)  # episodes end at the rail
    assert np.all(edge[term] < S.BOARD_HALF)  # ... and the centre never gets past a rail
