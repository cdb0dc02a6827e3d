"""Tile-coded Q-learning on Mountain Car with many env steps fused into one GPU kernel.

The algorithm is ``jaxrl_hrc.algos.qlearning`` (Curran et al. 2016 §2.1 eqs. 1-2, §5.1 tiling) on
``envs_mjx.MountainCar`` with auto-reset: ε-greedy with random tie-breaking, the
update θ ← θ + α/T (r + γ(1 - terminated) max_a Q(s', a) - Q(s, a)) on the T active tiles,
bootstrapping through truncation. What differs is the program, not the maths: the XLA
version is a ``lax.scan`` whose every step is several kernels, so at ≤ 16,384 seeds a GPU
step costs its launches (25-35 µs on an H100, ``docs/benchmarks.md``). Here one Pallas
(Triton) kernel runs ``steps`` steps for a block of seeds with the env state, RNG and
Q(s, ·) in registers; per step it gathers the T rows of s' from the table in HBM and adds
the update to the T weights of (s, a) (atomic adds: no old value needs to be held).

Choices, each tested in ``tests/algos/test_qlearning_fused.py``:
- RNG: a counter-based 32-bit hash (``hash_uniform``: the step, the seed's key and a
  stream number mixed by the "lowbias32" finaliser) instead of threefry, which has no
  in-kernel form. Streams: explore, random action, tie noise (one per action), reset.
  So runs are not bit-identical to ``qlearning.make_train`` (different random numbers);
  ``reference_run`` is the same program in plain JAX (``lax.fori_loop``) and the kernel
  matches it in interpret mode (integers exactly, floats to a rounding).
- Q(s) is carried, not re-gathered: Q(s_{t+1}, ·) is the Q(s', ·) gathered at step t plus
  the update's effect, inc · (number of tilings where s' and s share a tile) on action
  a_t; it equals the sum over the updated table up to float rounding. After a reset the
  start state's rows are gathered instead (a gather masked to the seeds that reset).
- Power-of-two shapes (Triton): actions are padded to the next power of two (masked),
  each position and velocity axis is its own [B] array, T must be a power of two.
- Episode statistics per seed: completed episodes, the sum of their returns, steps.

``make_fused(...)`` returns ``run(carry, hparams) -> carry`` (jittable) that advances
every seed ``steps`` steps; ``init_carry`` builds the carry from per-seed keys.

The kernel is the generic fused learner (``fused.program.block_step`` launched by
``fused.launch``) with one stage over the observation box: ``make_fused`` only converts this
API's ``FusedCarry`` to and from the launch's state (its per-seed episode logs are one row
deep and dropped: this API keeps per-seed episode counts and return sums). Configs reach the
same kernel through ``qlearning``'s ``backend: fused`` (``fused.trainer``).

Modules: this one is the public API; ``fused.spec`` the layout (``FusedSpec``, ``make_spec``,
``FusedCarry``), the RNG and the traffic estimate; ``fused.step`` the Mountain Car env step,
tile indices and ``init_carry``.
"""

from __future__ import annotations

import jax.numpy as jnp

from jaxrl_hrc.algos.fused.envs import MountainCarLanes
from jaxrl_hrc.algos.fused.launch import FusedState, launch_kernel, launch_reference
from jaxrl_hrc.algos.fused.program import Lanes, Program, Stage
from jaxrl_hrc.algos.fused.spec import (
    STREAM_EXPLORE,
    STREAM_RANDOM_ACTION,
    STREAM_RESET,
    STREAM_TIE,
    FusedCarry,
    FusedSpec,
    bytes_per_step,
    hash_uniform,
    lowbias32,
    make_spec,
)
from jaxrl_hrc.algos.fused.step import active_tiles, env_step, hparams_f32, init_carry

# the step's tile coding and env step under the names the fused-kernel tests use
_tiles, _env_step = active_tiles, env_step


def program_of(spec: FusedSpec) -> Program:
    """The generic fused learner of ``spec``: one stage, the spec's tile coder, one log row per seed."""
    coder = spec.coder()
    return Program(
        MountainCarLanes(spec.n_axes), (Stage(coder, 0),), coder.n_features, spec.steps, cap=1,
        n_seeds=spec.n_seeds, block=spec.block, num_warps=spec.num_warps,
    )  # fmt: skip


def _state(carry: FusedCarry) -> FusedState:
    lanes = Lanes(
        (*carry.position, *carry.velocity), carry.time, carry.key, carry.ep_return, carry.n_episodes,
        carry.return_sum, (), carry.q, carry.tiles,
    )  # fmt: skip
    return FusedState(carry.weights, lanes, carry.counter)


def _carry(spec: FusedSpec, st: FusedState) -> FusedCarry:
    b, k = st.lanes, spec.n_axes
    return FusedCarry(
        st.weights, b.env[:k], b.env[k:], b.time, b.q, b.tiles, b.key, b.ep_return, b.n_episodes,
        b.return_sum, st.counter,
    )  # fmt: skip


def _runner(spec: FusedSpec, launch):
    S = spec.n_seeds
    envp = jnp.asarray([v for _, v in spec.env], jnp.float32)  # fused.step.ENV_FIELDS order

    def run(carry: FusedCarry, hparams) -> FusedCarry:
        hp = jnp.stack([*hparams_f32(hparams), jnp.float32(0.0)])
        logs = (jnp.zeros((S,), jnp.float32), jnp.zeros((S,), jnp.int32), jnp.zeros((S,), jnp.int32))
        st, _ = launch(_state(carry), hp, envp, logs)
        return _carry(spec, st)

    return run


def make_fused(spec: FusedSpec, interpret: bool = False):
    """``run(carry, hparams) -> carry``: ``spec.steps`` steps per seed in one Pallas kernel.

    ``interpret=True`` runs the kernel in Pallas' interpreter (CPU tests).
    """
    return _runner(spec, launch_kernel(program_of(spec), interpret))


def reference_run(spec: FusedSpec, carry: FusedCarry, hparams) -> FusedCarry:
    """``spec.steps`` steps of every seed in plain JAX (the kernel's specification)."""
    return _runner(spec, launch_reference(program_of(spec)))(carry, hparams)


__all__ = [
    "STREAM_EXPLORE",
    "STREAM_RANDOM_ACTION",
    "STREAM_RESET",
    "STREAM_TIE",
    "FusedSpec",
    "FusedCarry",
    "make_spec",
    "init_carry",
    "make_fused",
    "reference_run",
    "hash_uniform",
    "lowbias32",
    "bytes_per_step",
]
