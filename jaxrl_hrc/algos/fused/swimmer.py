"""Coulom's n-link swimmer with discrete torques as [block] vectors, for the fused kernels.

The env step of ``envs_mjx.make("SwimmerN", actions="discrete")`` that ``fused.envs.SwimmerLanes``
runs inside the kernel: actions are the torques {levels}^(n-1) of
``envs_mjx.wrappers.DiscreteTorques`` (first joint the most significant digit), one control
step is ``n_substeps`` explicit Euler steps of ``accelerations`` (the "scalar" solver of
``envs_mjx.swimmer_solvers``: every component a [block] vector, the linear solve unrolled
elimination; the same function, called here), angles are wrapped after each control step, the
reward is Δx of the centre of mass, episodes are truncated at ``max_steps`` and never terminate.
The observation is (θ_1, θ̇_1, …, θ_n, θ̇_n).

Differences from the env program, all of rounding: the angle wrap is θ - 2π floor((θ + π) / 2π)
(``jnp.mod``'s formula without its sign fix-ups, which cannot matter here), and a Pallas kernel
runs the float32 arithmetic in its own order. ``tests/algos/test_qlearning_fused_swimmer.py``
checks the env step against ``envs_mjx``.

``spec`` arguments need ``n_links``, ``n_substeps`` and ``levels`` (a ``SwimmerLanes``).
Width: a Swimmer6 has 243 actions (padded to 256), so a step gathers T x 256 weights; warps per
program are chosen in ``fused.trainer._warps``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.fused.spec import STREAM_RESET, hash_uniform

ENV_FIELDS = ("max_steps", "dt", "mass", "length", "viscosity", "max_torque", "init_angle")  # SwimmerParams


def env_vector(params):
    """float32[len(ENV_FIELDS)] of ``SwimmerParams`` (leaves may be traced)."""
    return jnp.stack([jnp.asarray(getattr(params, f), jnp.float32) for f in ENV_FIELDS])


class _Params(NamedTuple):  # the fields ``accelerations`` reads
    mass: jax.Array
    length: jax.Array
    viscosity: jax.Array


def _p(envp) -> dict:
    return {k: envp[i] for i, k in enumerate(ENV_FIELDS)}


def start_state(spec, key, counter, p):
    """Reset (Swimmer.reset_env): θ_i ~ U[-init_angle, init_angle], all velocities 0."""
    n = spec.n_links
    a = p["init_angle"]
    th = tuple(-a + (a + a) * hash_uniform(key, counter, STREAM_RESET * 8 + j) for j in range(n))
    zero = jnp.zeros_like(th[0])
    return (zero, zero), th, tuple(zero for _ in range(n))


def torques(spec, action, p):
    """DiscreteTorques.decode + the env's clip: n-1 joint torques [B] of ``action`` [B]."""
    L, n = len(spec.levels), spec.n_links
    out = []
    for j in range(n - 1):
        d = (action // (L ** (n - 2 - j))) % L
        u = jnp.full(action.shape, np.float32(spec.levels[-1]))
        for i in reversed(range(L - 1)):
            u = jnp.where(d == i, np.float32(spec.levels[i]), u)
        out.append(jnp.clip(u, -p["max_torque"], p["max_torque"]))
    return out


def wrap_angle(theta):
    two_pi = np.float32(2 * np.pi)
    return theta - two_pi * jnp.floor((theta + np.float32(np.pi)) / two_pi)


def env_step(spec, vg, th, om, action, p):
    """One control step (Swimmer.step_env, "scalar" solver) on [B] vectors: (vg, th, om, reward)."""
    from envs_mjx.swimmer_solvers import accelerations

    u = torques(spec, action, p)
    h = p["dt"] / np.float32(spec.n_substeps)
    params = _Params(p["mass"], p["length"], p["viscosity"])

    def substep(_, c):
        vgx, vgy, th, om, dx = c
        gx, gy, thdd = accelerations(vgx, vgy, list(th), list(om), u, params)
        return (
            vgx + h * gx,
            vgy + h * gy,
            tuple(t + h * w for t, w in zip(th, om)),
            tuple(w + h * a for w, a in zip(om, thdd)),
            dx + h * vgx,
        )

    c = (vg[0], vg[1], tuple(th), tuple(om), jnp.zeros_like(vg[0]))
    vgx, vgy, th, om, dx = jax.lax.fori_loop(0, spec.n_substeps, substep, c)
    return (vgx, vgy), tuple(wrap_angle(t) for t in th), om, dx


def obs_columns(th, om):
    """(θ_1, θ̇_1, …, θ_n, θ̇_n) as columns."""
    return [v for t, w in zip(th, om) for v in (t, w)]
