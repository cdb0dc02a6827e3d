"""The environments of the fused kernels as lanes: a state of [block] vectors, one per variable.

``MountainCarLanes`` (``envs_mjx.MountainCar``, the step of ``fused.step``) and ``SwimmerLanes``
(``DiscreteTorques(Swimmer(obs="angles"))``, the step of ``fused.swimmer``) give the generic
step of ``fused.program`` the same five things: ``start`` (a reset from the counter-based RNG),
``step`` (one control step: state, reward, terminated or None where the env never
terminates), ``obs`` (the observation's columns, in the env's order), ``fields`` (the env
params the kernel reads, as one float32 vector: traced, so sweeps over env params work) and
``n_actions``. ``lanes_for(env)`` picks the adapter, or None where no kernel covers the env.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp

from jaxrl_hrc.algos.fused import step as mc
from jaxrl_hrc.algos.fused import swimmer as sw


def env_dict(fields: tuple, envp) -> dict:
    """The env params vector ``envp`` (float32[len(fields)], or a list of scalars) by name."""
    return {k: envp[i] for i, k in enumerate(fields)}


def vector_of(fields: tuple, params):
    """float32[len(fields)] of an env params dataclass (leaves may be traced)."""
    return jnp.stack([jnp.asarray(getattr(params, f), jnp.float32) for f in fields])


@dataclass(frozen=True)
class MountainCarLanes:
    """Mountain Car with ``n_axes`` position axes; state (x_1..x_k, v_1..v_k) as 2k vectors."""

    n_axes: int
    walls: str = "stop"  # envs_mjx.MountainCar's static ``walls`` (fused.step.env_step reads it)
    fields: tuple = mc.ENV_FIELDS

    @property
    def n_actions(self) -> int:
        return 1 + 2 * self.n_axes if self.n_axes > 1 else 3

    @property
    def n_state(self) -> int:
        return 2 * self.n_axes

    def start(self, key, counter, p) -> tuple:
        pos, vel = mc.start_state(self, key, counter, p)
        return pos + vel

    def step(self, s, action, p):
        k = self.n_axes
        pos, vel, reward, term = mc.env_step(self, s[:k], s[k:], action, p)
        return pos + vel, reward, term

    def obs(self, s) -> list:
        return list(s)


@dataclass(frozen=True)
class SwimmerLanes:
    """Coulom's n-link swimmer with discrete torques; state (Ẋ_G, Ẏ_G, θ_1..θ_n, θ̇_1..θ̇_n)."""

    n_links: int
    n_substeps: int
    levels: tuple
    reward: str = "dx"  # envs_mjx.Swimmer's static ``reward``: Δx of G, or Ẋ_G at the step's end
    fields: tuple = sw.ENV_FIELDS

    @property
    def n_actions(self) -> int:
        return len(self.levels) ** (self.n_links - 1)

    @property
    def n_state(self) -> int:
        return 2 + 2 * self.n_links

    def start(self, key, counter, p) -> tuple:
        vg, th, om = sw.start_state(self, key, counter, p)
        return (*vg, *th, *om)

    def step(self, s, action, p):
        n = self.n_links
        vg, th, om, reward = sw.env_step(self, s[:2], s[2 : 2 + n], s[2 + n :], action, p)
        if self.reward == "velocity":
            reward = vg[0]
        return (*vg, *th, *om), reward, None  # the swimmer never terminates

    def obs(self, s) -> list:
        n = self.n_links
        return sw.obs_columns(s[2 : 2 + n], s[2 + n :])


def lanes_for(env):
    """The lanes adapter of the bare ``env``, or None where no fused kernel covers it."""
    from envs_mjx.mountain_car import MountainCar
    from envs_mjx.swimmer import Swimmer
    from envs_mjx.wrappers import DiscreteTorques

    if isinstance(env, MountainCar):
        return MountainCarLanes(env.n_axes, getattr(env, "walls", "stop"))
    if isinstance(env, DiscreteTorques) and isinstance(env.env, Swimmer) and env.env.obs == "angles":
        inner = env.env
        levels = tuple(float(x) for x in env.levels)
        return SwimmerLanes(inner.n_links, inner.n_substeps, levels, getattr(inner, "reward", "dx"))
    return None
