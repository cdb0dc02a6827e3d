"""Mountain Car with k position axes: MountainCar2D (k=1), 3D (k=2), 4D (k=3).

k=1 is Gymnasium's MountainCar-v0 exactly (same update order, bounds, termination);
k=2, 3 are Taylor et al.'s 3D Mountain Car and Curran et al.'s 4D variant (§4.1): the same
per-axis physics on every axis, actions "coast, -x, +x, -y, +y[, -z, +z]".

Per axis i:  v_i += push_i * force + cos(3 x_i) * (-gravity);  v_i clipped to ±max_speed;
x_i += v_i;  x_i clipped to [min_position, max_position];  v_i = 0 when x_i is clipped
at the lower bound moving left (and, for k >= 2, at the upper bound moving right, where
the goal does not end the episode on that axis alone). Static ``walls="clip"`` keeps the
velocity at the walls (only the position is clipped), as Curran et al.'s C++ domains do
(``MountainCar3D::step``); the default ``"stop"`` is the zeroing above.
Terminated when every x_i >= goal_position and every v_i >= goal_velocity.
Reward: ``step_reward`` per step, ``goal_reward`` instead on the step reaching the goal
(Curran et al. 2016 §4.1: -1 per step and +100 at the goal; Gymnasium: -1 on every step).

Start distribution (traced ``start_mode``): 0 = Gymnasium's (x ~ U[-0.6, -0.4], v = 0);
1 = Curran et al.'s "random position at a random velocity", uniform over the whole
position × velocity box. Curran et al. print the velocity range as ±.007; we read it as the
standard ±0.07 (the car's actual speed bound) and document that choice here.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx import spaces
from envs_mjx.core import Environment


@struct.dataclass
class MountainCarParams:
    max_steps: int = 200
    step_reward: float = -1.0
    goal_reward: float = -1.0
    start_mode: int = 0  # 0: Gymnasium start, 1: uniform over the whole state box
    goal_velocity: float = 0.0
    force: float = 0.001
    gravity: float = 0.0025
    min_position: float = -1.2
    max_position: float = 0.6
    max_speed: float = 0.07
    goal_position: float = 0.5


@struct.dataclass
class MountainCarState:
    position: jax.Array  # [k]; a scalar for one axis (MountainCar2D)
    velocity: jax.Array  # [k]; a scalar for one axis
    time: jax.Array  # int32 scalar


class MountainCar(Environment):
    """Mountain Car with ``n_axes`` position axes (static).

    ``push`` (static) picks how an action becomes its per-axis push: "gather" indexes the action
    table, which keeps float64 steps bit-exact with Gymnasium on XLA:CPU; "compare" computes
    the same -1/0/+1 from two compares, with no gather. Both give the same push, but XLA:CPU
    compiles the float64 step differently: 23 of 2,000 test transitions differ from Gymnasium's
    by up to 5.6e-17. "auto" (default) is "gather" where the program is compiled for a CPU and
    "compare" elsewhere (``jax.lax.platform_dependent``): on an H100 (docs/benchmarks.md)
    the compare step ran 1.01-1.07x gymnax at batch 64-65,536 in 10 of 11
    measurements (0.93x once, at 1,024) and 1.03-1.05x the gather step at 65,536, where the gather
    step ran 0.98x gymnax; in a second set of calls the "auto" default ran 0.99-1.05x gymnax on an H100
    and 0.97-1.12x on an H200 (>= 1.0x in 6 of 10 on each): at parity, not cleanly above.

    With one axis the state's position and velocity are scalars, as Gymnasium's and gymnax's
    are, not shape-(1,) arrays: batched, every array of the step is then ``[batch]``. Mixed
    ``[batch, 1]`` / ``[batch]`` shapes put bitcasts between the car's state and its
    termination flag, and XLA:GPU's fusion cost model counts each bitcast-separated path as
    another copy of the fused code; with the action draw's gather that priced the one-kernel
    step over its IR budget (docs/benchmarks.md, "Mountain Car"; scripts/bench/hlo_ir_budget.py);
    compiled for an H100 (without one), the auto-reset step loop is 6 kernels, gymnax's count (7 with mixed shapes).
    A shape-(1,) state still steps correctly (everything broadcasts), as the tests check.
    """

    PUSH_FORMS = ("auto", "gather", "compare")
    WALLS = ("stop", "clip")

    def __init__(self, n_axes: int = 1, push: str = "auto", walls: str = "stop"):
        if int(n_axes) not in (1, 2, 3):
            raise ValueError(f"n_axes must be 1, 2 or 3, got {n_axes!r}")
        if push not in self.PUSH_FORMS:
            raise ValueError(f"push must be one of {self.PUSH_FORMS}, got {push!r}")
        if walls not in self.WALLS:
            raise ValueError(f"walls must be one of {self.WALLS}, got {walls!r}")
        self.push, self.walls = push, walls
        self.n_axes = int(n_axes)
        self.name = f"MountainCar{self.n_axes + 1}D"
        # push per action and axis, in {-1, 0, +1}
        if self.n_axes == 1:
            table = np.array([[-1.0], [0.0], [1.0]])  # Gymnasium: 0 left, 1 none, 2 right
        else:
            table = np.zeros((1 + 2 * self.n_axes, self.n_axes))
            for i in range(self.n_axes):
                table[1 + 2 * i, i] = -1.0
                table[2 + 2 * i, i] = 1.0
        # per axis, the action that pushes it left and the one that pushes it right ("compare")
        left = np.array([np.flatnonzero(table[:, i] == -1.0)[0] for i in range(self.n_axes)], np.int32)
        right = np.array([np.flatnonzero(table[:, i] == 1.0)[0] for i in range(self.n_axes)], np.int32)
        # one axis: scalar state (see the class docstring), so a scalar push per action
        self._shape = () if self.n_axes == 1 else (self.n_axes,)
        self._push = table.reshape((len(table),) + self._shape)
        self._left, self._right = left.reshape(self._shape), right.reshape(self._shape)

    def default_params(self) -> MountainCarParams:
        if self.n_axes == 1:
            return MountainCarParams()
        # Curran et al. 2016 §4.1: -1 per step, +100 at the goal, random start; long episodes
        return MountainCarParams(max_steps=2000, goal_reward=100.0, start_mode=1, goal_velocity=-np.inf)

    @property
    def n_actions(self) -> int:
        return len(self._push)

    def reset_env(self, key, params):
        dtype = jnp.zeros(()).dtype
        shape = self._shape
        # RNG is the costly part of a reset, and auto-reset computes a reset on every step:
        # a static Gymnasium start draws the k positions only (as gymnax does); otherwise one
        # draw of 2k serves both modes. One axis draws shape () and (2,): the numbers of a
        # (1,) and a (2, 1) draw (threefry fills any shape from the same flat counter stream)
        if isinstance(params.start_mode, int) and params.start_mode == 0:
            x = -0.6 + 0.2 * jax.random.uniform(key, shape, dtype)
            state = MountainCarState(position=x, velocity=jnp.zeros(shape, dtype), time=jnp.zeros((), jnp.int32))
            return self._obs(state), state
        u = jax.random.uniform(key, (2,) + shape, dtype)
        uniform = params.start_mode == 1
        lo = jnp.where(uniform, params.min_position, -0.6)
        hi = jnp.where(uniform, params.max_position, -0.4)
        x = lo + (hi - lo) * u[0]
        v = params.max_speed * (2 * u[1] - 1)
        state = MountainCarState(
            position=x,
            velocity=jnp.where(uniform, v, jnp.zeros(shape, dtype)),
            time=jnp.zeros((), jnp.int32),
        )
        return self._obs(state), state

    def push_of(self, action, dtype):
        """Per-axis push in {-1, 0, +1} of ``action`` (int scalar), shape [n_axes] (one axis: a scalar)."""
        if self.push == "auto":  # chosen when the program is compiled, for its platform
            return jax.lax.platform_dependent(
                action,
                cpu=functools.partial(self._gathered_push, dtype=dtype),
                default=functools.partial(self._compared_push, dtype=dtype),
            )
        if self.push == "compare":
            return self._compared_push(action, dtype)
        return self._gathered_push(action, dtype)

    def _compared_push(self, action, dtype):
        return (action == self._right).astype(dtype) - (action == self._left).astype(dtype)

    def _gathered_push(self, action, dtype):
        # a table gather, not arithmetic on the action: the arithmetic form changes how XLA:CPU
        # vectorises the step (cos included) and loses float64 bit-exactness with Gymnasium
        return jnp.asarray(self._push, dtype)[action]

    def step_env(self, key, state, action, params):
        push = self.push_of(action, state.velocity.dtype)
        x, v = state.position, state.velocity
        # same operation order as Gymnasium's ``velocity += (a-1)*force + cos(3x)*(-gravity)``
        # (right-hand side summed first), for bit-exactness in float64
        v = v + (push * params.force + jnp.cos(3 * x) * (-params.gravity))
        v = jnp.clip(v, -params.max_speed, params.max_speed)
        x = x + v
        x = jnp.clip(x, params.min_position, params.max_position)
        if self.walls == "stop":
            at_low = (x == params.min_position) & (v < 0)
            at_high = (x == params.max_position) & (v > 0) & (self.n_axes > 1)
            v = jnp.where(at_low | at_high, jnp.zeros_like(v), v)
        terminated = jnp.all(x >= params.goal_position) & jnp.all(v >= params.goal_velocity)
        goal_r, step_r = params.goal_reward, params.step_reward
        if isinstance(goal_r, (int, float)) and isinstance(step_r, (int, float)) and goal_r == step_r:
            # equal Python constants (Gymnasium's -1 per step): a constant reward, so that XLA
            # can fold what consumes it; it does not fold select(p, c, c) of broadcasts
            reward = jnp.full(terminated.shape, step_r, v.dtype)
        else:
            reward = jnp.where(terminated, goal_r, step_r).astype(v.dtype)
        state = state.replace(position=x, velocity=v)
        return self._obs(state), state, reward, terminated, {}

    def _obs(self, state):
        if jnp.ndim(state.position) == 0:
            return jnp.stack([state.position, state.velocity])
        return jnp.concatenate([state.position, state.velocity])

    def observation_space(self, params):
        k = self.n_axes
        low = [params.min_position] * k + [-params.max_speed] * k
        high = [params.max_position] * k + [params.max_speed] * k
        return spaces.Box.of(np.asarray(low, np.float64), np.asarray(high, np.float64))

    def action_space(self, params):
        return spaces.Discrete(self.n_actions)

    def __repr__(self):
        # the default prints nothing, so demonstration cache keys (jaxrl_hrc.algos.drrl.demos) stay as they were
        extra = "" if self.push == "auto" else f", push={self.push!r}"
        extra += "" if self.walls == "stop" else f", walls={self.walls!r}"
        return f"MountainCar(n_axes={self.n_axes}{extra})"
