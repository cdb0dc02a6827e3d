"""Pixel mobile-robot envs: rendered pixels vs hand-placed scenes, Eq. 11 rewards, toolbox
constants, ground truth, jit vs no-jit and vmap vs single."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.pixel import MobileRobotState, scene
from envs_mjx.pixel.render import Camera, render

NAMES = ["MobileRobot1D", "MobileRobot2D", "MobileRobot2DTwoTargets", "MobileRobot2DLine"]


def _u8(colour):
    return np.round(np.asarray(colour) * 255).astype(np.uint8)


def _state(pos, targets, phase=0):
    return MobileRobotState(
        pos=jnp.asarray(pos, jnp.float32),
        targets=jnp.asarray(targets, jnp.float32),
        phase=jnp.asarray(phase, jnp.int32),
        time=jnp.zeros((), jnp.int32),
    )


@pytest.fixture(scope="module")
def env2d():
    env, params = envs_mjx.make("MobileRobot2D")
    return env, params, jax.jit(env.render), jax.jit(env.step)


def _points_at(cam, z):
    """World (x, y) where each pixel's ray crosses height ``z``, [size, size, 2]."""
    d = cam.ray_directions()
    xy = np.array([cam.x, cam.y]) + (cam.height - z) * d[:, :2]
    return xy.reshape(cam.size, cam.size, 2)


def test_hand_placed_scene_colours(env2d):
    env, _, render_fn, _ = env2d
    car, target = (1.0, 3.0), (3.0, 1.0)
    img = np.asarray(render_fn(_state(car, [target])))
    assert img.shape == (64, 64, 3) and img.dtype == np.uint8
    cam = env.camera
    np.testing.assert_array_equal(img[cam.pixel_of(*car)], _u8(scene.ROBOT))
    np.testing.assert_array_equal(img[cam.pixel_of(*target)], _u8(scene.YELLOW))
    np.testing.assert_array_equal(img[cam.pixel_of(2.0, 2.0)], _u8(scene.FLOOR))
    np.testing.assert_array_equal(img[cam.pixel_of(-0.4, 2.0)], _u8(scene.FLOOR))  # outside the arena
    # exactly the pixels whose ray meets the plane of the car's top (z = 0.2 m) inside the
    # car's footprint show the car's top colour (side faces are shaded, the rest is not the car)
    xy = _points_at(cam, scene.ROBOT_SIZE[2])
    off = np.abs(xy - np.array(car)) - np.array(scene.ROBOT_SIZE[:2]) / 2
    inside, outside = np.all(off < -1e-4, axis=-1), np.any(off > 1e-4, axis=-1)
    is_car = np.all(img == _u8(scene.ROBOT), axis=-1)
    assert inside.sum() >= 10 and is_car[inside].all() and not is_car[outside].any()
    # the four walls, each in its colour, at the middle of its side
    for point, colour in [((2, 0), scene.WALL_RED), ((2, 4), scene.WALL_GREEN), ((0, 2), scene.WALL_BLUE)]:
        row, col = cam.pixel_of(*point)
        patch = img[row - 1 : row + 2, col - 1 : col + 2].reshape(-1, 3)
        assert any((p == _u8(colour)).all() for p in patch), point
    row, col = cam.pixel_of(4, 2)
    assert (img[row, col - 1 : col + 2] == 0).all(axis=-1).any()  # the black wall


def test_moving_the_car_moves_its_pixels(env2d):
    env, params, render_fn, step = env2d
    s = _state((2.0, 2.0), [(3.5, 3.5)])
    cols = lambda img: np.flatnonzero(np.all(np.asarray(img) == _u8(scene.ROBOT), -1).any(0))
    before = cols(render_fn(s))
    for _ in range(8):  # eight steps of +x: 0.8 m, about ten pixels at 64 x 64
        _, s, *_ = step(jax.random.key(0), s, 1, params)
    after = cols(render_fn(s))
    shift = after.mean() - before.mean()
    assert abs(shift - 0.8 / (2 * 4.4 * np.tan(np.pi / 6) / 64)) < 1.5


def test_renderer_cylinder_side_and_box_shade():
    """A tall cylinder off-centre shows its side (shaded) between its top and the floor."""
    cam = Camera(x=0.0, y=0.0, height=4.0, size=32)
    boxes = (jnp.zeros((0, 3)), jnp.zeros((0, 3)), np.zeros((0, 3)))
    cyl = (jnp.array([[1.5, 0.0]]), jnp.array([0.3]), jnp.array([0.0]), jnp.array([1.0]), np.array([[0.0, 0.0, 1.0]]))
    img = np.asarray(jax.jit(lambda b, c: render(cam, b, c, (1.0, 1.0, 1.0)))(boxes, cyl))
    row = cam.pixel_of(0.0, 0.0)[0]
    colours = {tuple(c) for c in img[row]}
    assert (0, 0, 255) in colours and (0, 0, round(0.75 * 255)) in colours and (255, 255, 255) in colours


@pytest.mark.slow
def test_static_walls_render_as_moving_boxes_would():
    """The walls' precomputed hits give the image that casting rays at them in the step gives."""
    cam = Camera(x=2.0, y=2.0, size=24)
    lo, hi, colour = scene.walls(2)
    none = (jnp.zeros((0, 2)), jnp.zeros((0,)), jnp.zeros((0,)), jnp.zeros((0,)), np.zeros((0, 3)))
    car = (jnp.array([[1.0, 1.0, 0.0]]), jnp.array([[1.65, 1.2, 0.2]]), np.array([scene.ROBOT]))
    both = (
        jnp.concatenate([car[0], jnp.asarray(lo, jnp.float32)]),
        jnp.concatenate([car[1], jnp.asarray(hi, jnp.float32)]),
    )
    traced = jax.jit(lambda a, b: render(cam, (a, b, np.concatenate([car[2], colour])), none, scene.FLOOR))(*both)
    static = jax.jit(lambda a, b: render(cam, (a, b, car[2]), none, scene.FLOOR, static_boxes=(lo, hi, colour)))(
        *car[:2]
    )
    np.testing.assert_array_equal(static, traced)
    assert len(np.unique(np.asarray(static).reshape(-1, 3), axis=0)) >= 5  # floor, car and several walls


def test_rewards_and_bumps_eq11(env2d):
    env, params, _, step = env2d
    key = jax.random.key(0)
    # at the target: +1, no bump
    _, _, r, term, trunc, info = step(key, _state((2.0, 2.0), [(2.2, 2.0)]), 1, params)
    assert float(r) == 1.0 and not bool(info["bumped"]) and not bool(term) and not bool(trunc)
    # a move past x = 0.425 (margin 0.1 + half the car's 0.65 m) bumps: -1 and the car stays
    s = _state((0.45, 2.0), [(0.6, 2.0)])
    _, s2, r, *_, info = step(key, s, 0, params)
    assert float(r) == -1.0 and bool(info["bumped"])
    np.testing.assert_allclose(s2.pos, s.pos)
    # y margin is 0.1 + 0.1 (half the car's width): 0.25 -> 0.15 bumps, 0.35 -> 0.25 does not
    assert float(step(key, _state((2.0, 0.25), [(3.5, 3.5)]), 2, params)[2]) == -1.0
    assert float(step(key, _state((2.0, 0.35), [(3.5, 3.5)]), 2, params)[2]) == 0.0
    # far from everything: 0
    assert float(step(key, _state((2.0, 2.0), [(3.5, 3.5)]), 3, params)[2]) == 0.0


def test_two_targets_phase_and_line_target():
    key = jax.random.key(0)
    env, params = envs_mjx.make("MobileRobot2DTwoTargets", obs="state")
    s = _state((1.0, 1.0), [(1.2, 1.0), (3.0, 3.0)])
    _, s, r, *_ = env.step(key, s, 1, params)
    assert float(r) == 1.0 and int(s.phase) == 1  # first target reached -> the second is current
    _, s, r, *_ = env.step(key, s, 0, params)
    assert float(r) == 0.0  # still at the first target, but it no longer pays
    assert env.ground_truth(s).shape == (7,) and float(env.ground_truth(s)[-1]) == 1.0
    env, params = envs_mjx.make("MobileRobot2DLine", obs="state")
    assert params.reward_radius == 0.1
    s = _state((1.0, 0.5), [(1.15, 2.0)])
    assert float(env.step(key, s, 1, params)[2]) == 1.0  # |1.1 - 1.15| <= 0.1, any y
    assert float(env.step(key, s, 0, params)[2]) == 0.0  # |0.9 - 1.15| > 0.1


@pytest.mark.parametrize(
    "name, k, k_fixed, n_actions",
    [
        pytest.param("MobileRobot1D", 2, 1, 2, marks=pytest.mark.slow),
        ("MobileRobot2D", 4, 2, 4),
        pytest.param("MobileRobot2DTwoTargets", 7, 3, 4, marks=pytest.mark.slow),
        pytest.param("MobileRobot2DLine", 3, 2, 4, marks=pytest.mark.slow),
    ],
)
def test_ground_truth_state_obs_and_spaces(name, k, k_fixed, n_actions):
    env, params = envs_mjx.make(name, obs="state")
    obs, state = jax.jit(env.reset)(jax.random.key(3), params)
    assert obs.shape == (k,) and obs.dtype == jnp.float32 and env.ground_truth_dim == k
    np.testing.assert_array_equal(obs, env.ground_truth(state))
    assert env.action_space(params).n == n_actions and env.observation_space(params).shape == (k,)
    fixed, _ = envs_mjx.make(name, obs="state", random_target=False)
    assert jax.eval_shape(fixed.reset, jax.random.key(3), params)[0].shape == (k_fixed,) == (fixed.ground_truth_dim,)
    pix, _ = envs_mjx.make(name, image_size=16)
    assert pix.observation_space(params).shape == (16, 16, 3)
    assert pix.observation_space(params).contains(np.asarray(jax.jit(pix.reset)(jax.random.key(3), params)[0]))


def test_reset_distribution_matches_the_toolbox():
    env, params = envs_mjx.make("MobileRobot2D", obs="state")
    gt = np.asarray(jax.jit(jax.vmap(lambda k: env.reset(k, params)[0]))(jax.random.split(jax.random.key(0), 2000)))
    car, target = gt[:, :2], gt[:, 2:]
    assert car.min() >= 2 - 4 / 3 and car.max() <= 2 + 4 / 3 and car.min() < 0.75 and car.max() > 3.25
    assert target.min() >= 0.4 and target.max() <= 3.6 and target.min() < 0.45 and target.max() > 3.55
    env1, _ = envs_mjx.make("MobileRobot1D", obs="state", random_target=False)
    np.testing.assert_allclose(env1.reset(jax.random.key(0), params)[1].targets, [[3.6, 0.0]])


def test_time_limit_is_251_steps_and_auto_reset_ground_truth():
    env, params = envs_mjx.make("MobileRobot1D", obs="state")
    wrapped = envs_mjx.AutoReset(env)
    _, state = wrapped.reset(jax.random.key(0), params)

    def body(s, key):
        obs, s, _, term, trunc, info = wrapped.step(key, s, 1, params)
        return s, (term, trunc, obs, env.ground_truth(s))

    _, (term, trunc, obs, gt) = jax.lax.scan(body, state, jax.random.split(jax.random.key(1), 260))
    assert not term.any() and np.flatnonzero(trunc).tolist() == [250]
    np.testing.assert_array_equal(obs, gt)  # after a reset, obs pairs with ground_truth(state)


@pytest.fixture(scope="module")
def small_envs():
    return {name: envs_mjx.make(name, image_size=12) for name in NAMES}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["MobileRobot1D", "MobileRobot2DTwoTargets", "MobileRobot2DLine"])
def test_jit_matches_no_jit_and_vmap_matches_single(small_envs, name):
    env, params = small_envs[name]

    def rollout(key):
        obs, s = env.reset(key, params)
        outs = [obs]
        for i, a in enumerate([1, 2]):
            obs, s, r, *_ = env.step(jax.random.fold_in(key, i), s, a % env.action_space(params).n, params)
            outs.append(obs)
        return jnp.stack(outs), env.ground_truth(s)

    keys = jax.random.split(jax.random.key(5), 2)
    with jax.disable_jit():
        ref_obs, ref_gt = rollout(keys[0])
    obs, gt = jax.jit(rollout)(keys[0])
    np.testing.assert_array_equal(obs, ref_obs)
    np.testing.assert_allclose(gt, ref_gt, atol=1e-6)
    v_obs, v_gt = jax.jit(jax.vmap(rollout))(keys)
    np.testing.assert_array_equal(v_obs[0], obs)
    np.testing.assert_allclose(v_gt[0], gt, atol=1e-6)
    assert obs.shape == (3, 12, 12, 3)


@pytest.mark.slow
def test_vmap_matches_single_steps(small_envs):
    env, params = small_envs["MobileRobot2DTwoTargets"]

    def one(key, action):
        obs, s = env.reset(key, params)
        obs, s, r, *_ = env.step(key, s, action, params)
        return obs, r, env.ground_truth(s)

    keys, actions = jax.random.split(jax.random.key(2), 3), jnp.array([0, 1, 3])
    batched = jax.jit(jax.vmap(one))(keys, actions)
    single = jax.jit(one)
    for i in range(3):
        for a, b in zip(batched, single(keys[i], actions[i])):
            np.testing.assert_array_equal(a[i], b)


def test_bad_options_are_rejected_before_building():
    with pytest.raises(ValueError, match="obs must be one of"):
        envs_mjx.make("MobileRobot2D", obs="rgb")
    with pytest.raises(ValueError, match="image_size"):
        envs_mjx.make("MobileRobot2D", image_size=4)
    with pytest.raises(ValueError, match="random_target"):
        envs_mjx.make("MobileRobot1D", random_target="yes")
    with pytest.raises(TypeError, match="options: image_size, obs, random_target"):
        envs_mjx.make("MobileRobot1D", size=32)
