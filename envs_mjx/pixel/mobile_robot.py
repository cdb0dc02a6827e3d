"""The S-RL Toolbox's mobile-robot navigation tasks (Raffin et al. 2018), rendered in JAX.

The tasks of Ren et al. 2021 (vision-based SRL study), §3.1, reward Eq. 11: a car on a 4 m x 4 m floor
moves 0.1 m per discrete action; +1 on every step within ``reward_radius`` of the (current)
target, -1 on a step that bumps a wall (the car then stays where it was), else 0. Nothing
ends an episode but the time limit. Constants the paper leaves out follow the toolbox's
``environments/mobile_robot/*.py``:

- arena [0, 4]^2; walls 0.1 m thick and high along its four sides (1D: the y = 0 wall only);
- car 0.65 m (x) by 0.2 m (y); a move is a bump when the car's centre would come within
  ``collision_margin`` + half its size of the arena's edge: x in [0.425, 3.575], y in [0.2, 3.8];
- start uniform in [2 - 4/3, 2 + 4/3] per axis; random targets uniform in [0.4, 3.6] per axis
  (fixed targets: (3.6, 3.0), the second one of two targets (0.4, 3.0), the line at x = 3.6);
- reward radius 0.4 m (line target: |x - line_x| <= 0.1 m);
- episodes of 251 steps: the toolbox ends an episode when its step counter exceeds
  MAX_STEPS = 250 (the two-target file's 1500 never reaches the base constructor);
- two targets: reaching the first (yellow) makes the second (red) the current target for
  the rest of the episode; which one is current is not visible in the image, as in the toolbox.

Actions: 1D 0 = -x, 1 = +x; 2D 0 = -x, 1 = +x, 2 = -y, 3 = +y (the toolbox's order).
Ground truth (``env.ground_truth(state)``, ``info["ground_truth"]``): the car's position,
then each target's position where targets are random (two targets: then the phase 0/1);
the paper's 1D and 2D tasks have 2 and 4 ground-truth dimensions.
Rendering: ``envs_mjx.pixel.scene`` (top-down camera, 60 degree field of view, 4.4 m up).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx import spaces
from envs_mjx.core import Environment
from envs_mjx.pixel import scene
from envs_mjx.pixel.spaces import ImageBox

ARENA = scene.ARENA
TASKS = ("1d", "2d", "two_targets", "line")
OBS_MODES = ("pixels", "state")


@struct.dataclass
class MobileRobotParams:
    max_steps: int = 251
    step_size: float = 0.1  # metres per action (toolbox DELTA_POS)
    reward_radius: float = 0.4  # toolbox REWARD_DIST_THRESHOLD (0.1 for the line target)
    collision_margin: float = 0.1
    start_spread: float = ARENA / 3  # start uniform in centre +- this, per axis
    target_margin: float = 0.1 * ARENA  # random targets uniform in [margin, ARENA - margin]


@struct.dataclass
class MobileRobotState:
    pos: jax.Array  # [d] car centre, metres (d = 1 or 2)
    targets: jax.Array  # [n_targets, 2] target centres (line: [1, 2] with y = ARENA / 2)
    phase: jax.Array  # int32: index of the current target
    time: jax.Array  # int32


class MobileRobot(Environment):
    """One of ``TASKS``; static options ``image_size``, ``obs``, ``random_target``."""

    def __init__(self, task: str = "2d", image_size: int = 64, obs: str = "pixels", random_target: bool = True):
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {task!r}")
        if obs not in OBS_MODES:
            raise ValueError(f"obs must be one of {OBS_MODES}, got {obs!r}")
        if not isinstance(image_size, (int, np.integer)) or isinstance(image_size, bool) or not 8 <= image_size <= 512:
            raise ValueError(f"image_size must be an int in [8, 512], got {image_size!r}")
        if not isinstance(random_target, bool):
            raise ValueError(f"random_target must be True or False, got {random_target!r}")
        self.task, self.obs_mode, self.random_target = task, obs, random_target
        self.image_size = int(image_size)
        self.n_dims = 1 if task == "1d" else 2
        self.n_targets = 2 if task == "two_targets" else 1
        self.camera = scene.camera(self.n_dims, self.image_size)
        self.name = {"1d": "MobileRobot1D", "2d": "MobileRobot2D", "two_targets": "MobileRobot2DTwoTargets"}.get(
            task, "MobileRobot2DLine"
        )
        self._moves = np.array([[-1.0], [1.0]]) if self.n_dims == 1 else np.array([[-1, 0], [1, 0], [0, -1], [0, 1.0]])
        half = np.array(scene.ROBOT_SIZE[: self.n_dims]) / 2
        self._half_size = half  # the car's half extent per axis

    def default_params(self) -> MobileRobotParams:
        return MobileRobotParams(reward_radius=0.1) if self.task == "line" else MobileRobotParams()

    @property
    def ground_truth_dim(self) -> int:
        """k, the length of ``ground_truth(state)``."""
        per_target = {"1d": 1, "2d": 2, "two_targets": 2, "line": 1}[self.task]
        k = self.n_dims + (per_target * self.n_targets if self.random_target else 0)
        return k + (self.task == "two_targets")

    def _fixed_targets(self):
        if self.task == "two_targets":
            return np.array([[0.9 * ARENA, 0.75 * ARENA], [0.1 * ARENA, 0.75 * ARENA]])
        if self.task == "1d":
            return np.array([[0.9 * ARENA, 0.0]])
        if self.task == "line":
            return np.array([[0.9 * ARENA, ARENA / 2]])
        return np.array([[0.9 * ARENA, 0.75 * ARENA]])

    def reset_env(self, key, params):
        dtype = jnp.zeros(()).dtype
        k_start, k_target = jax.random.split(key)
        centre = ARENA / 2
        pos = centre + jax.random.uniform(k_start, (self.n_dims,), dtype, -params.start_spread, params.start_spread)
        targets = jnp.asarray(self._fixed_targets(), dtype)
        if self.random_target:
            lo, hi = params.target_margin, ARENA - params.target_margin
            drawn = jax.random.uniform(k_target, targets.shape, dtype, lo, hi)
            # only the axes the task varies: 1D and line targets move along x only
            vary = np.ones(targets.shape, bool) if self.task in ("2d", "two_targets") else np.array([[True, False]])
            targets = jnp.where(vary, drawn, targets)
        state = MobileRobotState(
            pos=pos, targets=targets, phase=jnp.zeros((), jnp.int32), time=jnp.zeros((), jnp.int32)
        )
        return self._obs(state), state

    def step_env(self, key, state, action, params):
        move = jnp.asarray(self._moves, state.pos.dtype)[action] * params.step_size
        new = state.pos + move
        margin = params.collision_margin + jnp.asarray(self._half_size, state.pos.dtype)
        bumped = jnp.any((new < margin) | (new > ARENA - margin))
        pos = jnp.where(bumped, state.pos, new)
        target = state.targets[state.phase]
        if self.task == "line":
            distance = jnp.abs(pos[0] - target[0])
        else:
            distance = jnp.linalg.norm(pos - target[: self.n_dims])
        reached = distance <= params.reward_radius
        reward = jnp.where(bumped, -1.0, jnp.where(reached, 1.0, 0.0)).astype(jnp.float32)
        phase = jnp.where(reached, jnp.minimum(state.phase + 1, self.n_targets - 1), state.phase)
        state = state.replace(pos=pos, phase=phase.astype(jnp.int32))
        info = {"ground_truth": self.ground_truth(state), "bumped": bumped}
        return self._obs(state), state, reward, jnp.zeros((), bool), info

    def ground_truth(self, state) -> jax.Array:
        """float32[k]: car position, then random targets' positions (two targets: then the phase)."""
        parts = [state.pos]
        if self.random_target:
            if self.task in ("1d", "line"):
                parts.append(state.targets[:, 0])
            else:
                parts.append(state.targets.reshape(-1))
        if self.task == "two_targets":
            parts.append(state.phase[None].astype(state.pos.dtype))
        return jnp.concatenate(parts).astype(jnp.float32)

    def render(self, state) -> jax.Array:
        """uint8[image_size, image_size, 3]: the fixed camera's view of ``state``."""
        return scene.render_mobile_robot(self.camera, self.task, state.pos, state.targets)

    def _obs(self, state):
        return self.render(state) if self.obs_mode == "pixels" else self.ground_truth(state)

    def observation_space(self, params):
        if self.obs_mode == "pixels":
            return ImageBox(self.image_size, self.image_size, 3)
        return spaces.Box.of(np.full(self.ground_truth_dim, -np.inf), np.full(self.ground_truth_dim, np.inf))

    def action_space(self, params):
        return spaces.Discrete(len(self._moves))

    def __repr__(self):
        return f"{self.name}(image_size={self.image_size}, obs={self.obs_mode!r}, random_target={self.random_target})"


def _task_class(task: str, name: str):
    """A registered env class for ``task`` whose options are exactly the static options."""

    def __init__(self, image_size: int = 64, obs: str = "pixels", random_target: bool = True):
        MobileRobot.__init__(self, task, image_size=image_size, obs=obs, random_target=random_target)

    return type(name, (MobileRobot,), {"__init__": __init__, "__doc__": f"MobileRobot task {task!r}."})


MobileRobot1D = _task_class("1d", "MobileRobot1D")
MobileRobot2D = _task_class("2d", "MobileRobot2D")
MobileRobot2DTwoTargets = _task_class("two_targets", "MobileRobot2DTwoTargets")
MobileRobot2DLine = _task_class("line", "MobileRobot2DLine")
