r"""Coulom's n-link viscous swimmer (Coulom 2002, thesis App. B; Curran et al. 2016 §4.2, §5.2).

n segments of length l and mass m in a viscous fluid, driven by n−1 joint torques. The
equations of motion (their derivation, the linear system for the accelerations and its
solvers) are ``envs_mjx.swimmer_solvers``; ``dynamics`` is re-exported here.

Solvers (one physics; they differ in float rounding only): ``"lu"`` (``jnp.linalg.solve``),
``"gauss"`` (unrolled elimination on the assembled arrays: 3.3x faster than LU at batch 65,536
on an H100, docs/benchmarks.md), ``"unrolled"`` (every component a separate scalar, all 8
substeps of a control step traced as one elementwise graph: XLA:GPU then fuses a Swimmer6
control step into 4 kernels instead of gauss's 105 at batch 20, compiled for an H100, but
compiles it several times slower, and XLA:CPU also runs it slower) and ``"scalar"`` (the same
scalar arithmetic with the substeps in a ``fori_loop``: one fused kernel per substep plus 7 per
step for a Swimmer6 at batch 20, compiled in 4 s instead of unrolled's 50 s; on XLA:CPU as fast
as gauss); docs/benchmarks.md. The env default ``"auto"`` picks gauss on a CPU and unrolled
elsewhere when the program is compiled (``jax.lax.platform_dependent``): on an H100 unrolled
ran Swimmer6 1.07x as fast as scalar at batch 65,536 and 2.5x at 20 (6.5x / 3.4x gauss).
``"auto_scalar"`` picks gauss on a CPU and scalar elsewhere: ``for_evaluation``'s form of "auto"
(evaluations are a few percent of a run's steps, but an unrolled evaluation loop doubles the
compile).

Env (Curran et al. 2016 §4.2): internal state x = (Ẋ_G, Ẏ_G, θ_1, θ̇_1, …, θ_n, θ̇_n) plus G's
position; one control step of ``params.dt`` = 0.02 s is ``n_substeps`` = 8 explicit
Euler steps with constant torque; angles are wrapped to [−π, π) after each control step
(the dynamics are 2π-periodic in every θ_i). Reset: θ_i ~ U[−1, 1], all velocities 0,
G at the origin. Reward (static ``reward``): ``"dx"`` (default) Δx of G over the step, the
paper's "(Δx)"; ``"velocity"`` Ẋ_G at the end of the step, what Curran et al.'s C++ returns
(``Swimmers::get_reward`` reads the state's first entry, G's x-velocity): about Δx / dt, 50x
larger at dt = 0.02 s. Their episodes are 1,500 steps and start from θ_i ~ U[−π, π]
(``max_steps`` 1500, ``init_angle`` π in the params). Never terminated. Episode limit
``max_steps`` (the paper gives none): 1000 control steps = 20 s of swimming, our choice.
Observation: (θ_1, θ̇_1, …, θ_n, θ̇_n), 2n values (the paper's "angular position and
velocity"), or x itself with ``obs="full"``. Actions: n−1 joint torques clipped to
|u| ≤ ``max_torque`` = 5, or with ``actions="discrete"`` the paper's {−3, 0, 3}^(n−1) via
``envs_mjx.wrappers.DiscreteTorques`` (9 actions for 3 links, 243 for 6).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx import spaces
from envs_mjx.core import Environment
from envs_mjx.swimmer_solvers import accelerations, dynamics, unit_matrices
from envs_mjx.wrappers import DiscreteTorques

__all__ = ["SOLVERS", "Swimmer", "SwimmerParams", "SwimmerState", "dynamics", "make_swimmer"]

SOLVERS = ("auto", "lu", "gauss", "unrolled", "scalar", "auto_scalar")
# for_evaluation's solver for each training solver: the substeps rolled into a loop where they
# were unrolled (compiles in a fraction of the time; the same per-component arithmetic)
_EVAL_SOLVER = {"auto": "auto_scalar", "unrolled": "scalar"}


@struct.dataclass
class SwimmerParams:
    max_steps: int = 1000
    dt: float = 0.02  # control step (s); split into n_substeps explicit Euler steps
    mass: float = 1.0  # m, per segment
    length: float = 1.0  # l, per segment
    viscosity: float = 10.0  # k
    max_torque: float = 5.0  # continuous actions are clipped to ±max_torque
    init_angle: float = 1.0  # reset θ_i ~ U[-init_angle, init_angle]


@struct.dataclass
class SwimmerState:
    pos: jax.Array  # [2] position of the centre of mass G
    x: jax.Array  # [2n+2] (Ẋ_G, Ẏ_G, θ_1, θ̇_1, ..., θ_n, θ̇_n)
    time: jax.Array  # int32 scalar


_unit_matrices = unit_matrices  # B/l and C/l (``envs_mjx.swimmer_solvers``)


def _wrap_angle(theta):
    """θ wrapped to [−π, π) (after each control step; the dynamics are 2π-periodic)."""
    return jnp.mod(theta + jnp.pi, 2 * jnp.pi) - jnp.pi


class Swimmer(Environment):
    """Coulom's swimmer with ``n_links`` segments (static), continuous joint torques."""

    REWARDS = ("dx", "velocity")

    def __init__(
        self, n_links: int = 3, obs: str = "angles", n_substeps: int = 8, solver: str = "auto", reward: str = "dx"
    ):
        if int(n_links) != n_links or n_links < 2:
            raise ValueError(f"n_links must be an integer >= 2, got {n_links!r}")
        if obs not in ("angles", "full"):
            raise ValueError(f"obs must be 'angles' or 'full', got {obs!r}")
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if int(n_substeps) < 1:
            raise ValueError(f"n_substeps must be >= 1, got {n_substeps!r}")
        if reward not in self.REWARDS:
            raise ValueError(f"reward must be one of {self.REWARDS}, got {reward!r}")
        self.reward = reward
        self.n_links, self.obs, self.n_substeps, self.solver = int(n_links), obs, int(n_substeps), solver
        self.name = f"Swimmer{self.n_links}"

    def default_params(self) -> SwimmerParams:
        return SwimmerParams()

    def reset_env(self, key, params):
        dtype = jnp.zeros(()).dtype
        n = self.n_links
        th = jax.random.uniform(key, (n,), dtype, -params.init_angle, params.init_angle)
        # (0, 0, θ_1, 0, …, θ_n, 0) interleaved by a stack, not a scatter: AutoReset builds the
        # reset state every step, and on a GPU a scatter is a kernel of its own
        x = jnp.concatenate([jnp.zeros((2,), dtype), jnp.stack([th, jnp.zeros_like(th)], axis=-1).reshape(-1)])
        state = SwimmerState(pos=jnp.zeros((2,), dtype), x=x, time=jnp.zeros((), jnp.int32))
        return self._obs(state), state

    def step_env(self, key, state, action, params):
        dtype = state.x.dtype
        u = jnp.clip(jnp.asarray(action, dtype), -params.max_torque, params.max_torque)
        h = jnp.asarray(params.dt, dtype) / self.n_substeps
        args = (state.pos, state.x, u, params, h)
        if self.solver in ("auto", "auto_scalar"):  # chosen when the program is compiled, for its platform
            pos, x, reward = jax.lax.platform_dependent(
                *args,
                cpu=functools.partial(self._substeps_arrays, solver="gauss"),
                default=functools.partial(self._substeps_scalar, unroll=self.solver == "auto"),
            )
        elif self.solver in ("unrolled", "scalar"):
            pos, x, reward = self._substeps_scalar(*args, unroll=self.solver == "unrolled")
        else:
            pos, x, reward = self._substeps_arrays(*args, solver=self.solver)
        state = state.replace(pos=pos, x=x)
        if self.reward == "velocity":
            reward = x[0]
        return self._obs(state), state, reward, jnp.zeros((), bool), {}

    def for_evaluation(self) -> Swimmer:
        """The same swimmer with its substeps in a loop where they were unrolled ("auto" ->
        "auto_scalar", "unrolled" -> "scalar"; on a CPU both autos are gauss, so unchanged).
        A Swimmer3 IDRRL update of 20 seeds, compiled for an H100 on the dev CPU, took 57-73 s
        with an unrolled evaluation and 33-36 s with this one (docs/benchmarks.md)."""
        solver = _EVAL_SOLVER.get(self.solver)
        return self if solver is None else Swimmer(self.n_links, self.obs, self.n_substeps, solver, self.reward)

    def _substeps_arrays(self, pos, x, u, params, h, solver):
        """``step_env``'s ``n_substeps`` explicit Euler steps on the state arrays ("lu", "gauss").

        Returns (pos, x with wrapped angles, Δx of G)."""

        def substep(_, carry):
            pos, x, dx = carry
            # explicit Euler on (pos, x): both advance with the derivative at the old x.
            # Δx is summed separately so that the reward keeps float32 precision far
            # from the origin (pos[0] - old pos[0] would cancel digits).
            return pos + h * x[:2], x + h * dynamics(x, u, params, solver), dx + h * x[0]

        init = (pos, x, jnp.zeros((), x.dtype))
        pos, x, dx = jax.lax.fori_loop(0, self.n_substeps, substep, init, unroll=True)
        return pos, x.at[2::2].set(_wrap_angle(x[2::2])), dx

    def _substeps_scalar(self, pos, x, u, params, h, unroll: bool):
        """``step_env``'s Euler substeps on per-component values ("unrolled", "scalar"): the
        state is stacked into an array only once per control step. ``unroll`` traces all
        substeps as one elementwise graph (fewest GPU kernels, slowest compile); otherwise they
        run in a ``fori_loop``, one loop iteration (one fused kernel on a GPU) per substep."""
        n = self.n_links
        u = [u[j] for j in range(n - 1)]

        def substep(_, carry):
            vgx, vgy, th, om, px, py, dx = carry
            gx, gy, thdd = accelerations(vgx, vgy, th, om, u, params)
            return (
                vgx + h * gx,
                vgy + h * gy,
                [t + h * w for t, w in zip(th, om)],
                [w + h * a for w, a in zip(om, thdd)],
                px + h * vgx,
                py + h * vgy,
                dx + h * vgx,
            )

        carry = (
            x[0],
            x[1],
            [x[2 + 2 * i] for i in range(n)],
            [x[3 + 2 * i] for i in range(n)],
            pos[0],
            pos[1],
            jnp.zeros((), x.dtype),
        )
        if unroll:
            for i in range(self.n_substeps):
                carry = substep(i, carry)
        else:
            carry = jax.lax.fori_loop(0, self.n_substeps, substep, carry)
        vgx, vgy, th, om, px, py, dx = carry
        x = jnp.stack([vgx, vgy] + [v for i in range(n) for v in (_wrap_angle(th[i]), om[i])], axis=-1)
        return jnp.stack([px, py], axis=-1), x, dx

    def _obs(self, state):
        return state.x if self.obs == "full" else state.x[2:]

    def observation_space(self, params):
        n = self.n_links
        # angles are wrapped; velocities are unbounded (viscosity keeps them moderate)
        ang = np.tile([np.pi, np.inf], n)
        high = ang if self.obs == "angles" else np.concatenate([[np.inf, np.inf], ang])
        return spaces.Box.of(-high, high)

    def action_space(self, params):
        t = float(params.max_torque)
        return spaces.Box.of(np.full(self.n_links - 1, -t), np.full(self.n_links - 1, t))

    def __repr__(self):
        # the default reward prints nothing, so demonstration cache keys stay as they were
        extra = "" if self.reward == "dx" else f", reward={self.reward!r}"
        return (
            f"Swimmer(n_links={self.n_links}, obs={self.obs!r}, n_substeps={self.n_substeps}, "
            f"solver={self.solver!r}{extra})"
        )


def make_swimmer(
    n_links: int = 3,
    obs: str = "angles",
    actions: str = "continuous",
    n_substeps: int = 8,
    solver: str = "auto",
    levels=(-3.0, 0.0, 3.0),
    reward: str = "dx",
):
    """Registry constructor: ``actions="discrete"`` wraps in ``DiscreteTorques(levels)``."""
    env = Swimmer(n_links, obs=obs, n_substeps=n_substeps, solver=solver, reward=reward)
    if actions == "continuous":
        return env
    if actions == "discrete":
        return DiscreteTorques(env, levels)
    raise ValueError(f"actions must be 'continuous' or 'discrete', got {actions!r}")
