"""Observation views of a pixel env for RL (Ren et al. 2021 §3.3: RL on fixed representations).

- ``FrozenEncoder(env, net, srl)``: the image mapped through a trained SRL encoder (evaluation
  mode) to its learned state [d]. The encoder's weights travel in the env params
  (``EncodedParams``), so one compiled learner runs several representations of the same
  architecture side by side (``vmap`` over env params), e.g. the five datasets of §5.4.
- ``FlatPixels(env)``: the raw image as a float vector in [0, 1] [H*W*C], for the
  raw-pixel baseline (the project's PPO and DQN take vectors; a CNN policy is not part of them).

The ground-truth baseline needs no wrapper: the pixel envs take ``obs="state"``.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx import spaces
from jaxrl_hrc.srl.encode import embed
from jaxrl_hrc.srl.model import SRLNet
from jaxrl_hrc.srl.train import SRLParams


@struct.dataclass
class EncodedParams:
    env: object  # the pixel env's params
    srl: SRLParams  # the frozen encoder's weights and BatchNorm averages

    @property
    def max_steps(self):
        return self.env.max_steps


class _ObsView:
    """Shared plumbing: delegate to ``env``, map every observation through ``_view``."""

    def __init__(self, env):
        self.env = env

    def __getattr__(self, name):
        return getattr(self.env, name)

    def for_evaluation(self):
        return self

    def _inner(self, params):
        return params

    def reset(self, key, params):
        obs, state = self.env.reset(key, self._inner(params))
        return self._view(obs, params), state

    def step(self, key, state, action, params):
        obs, state, r, term, trunc, info = self.env.step(key, state, action, self._inner(params))
        return self._view(obs, params), state, r, term, trunc, info

    def action_space(self, params):
        return self.env.action_space(self._inner(params))


class FrozenEncoder(_ObsView):
    """Observations = learned states [state_dim] of the pixel env's images.

    ``traced=True``: the weights are in the env params (``EncodedParams``), so learners of one
    program may each see another representation. ``traced=False``: ``srl`` is a constant of the
    program and the env params are the pixel env's; every learner shares the one encoder, whose
    convolutions then batch over all learners' envs (batched weights would make them grouped).
    """

    def __init__(self, env, net: SRLNet, srl: SRLParams, traced: bool = True):
        super().__init__(env)
        self.net, self._srl, self.traced = net, srl, traced

    def default_params(self):
        return EncodedParams(self.env.default_params(), self._srl) if self.traced else self.env.default_params()

    def _inner(self, params):
        return params.env if self.traced else params

    def _view(self, obs, params):
        return embed(self.net, params.srl if self.traced else self._srl, obs[None])[0]

    def observation_space(self, params):
        d = self.net.spec.state_dim
        return spaces.Box.of(np.full(d, -np.inf), np.full(d, np.inf))


class FlatPixels(_ObsView):
    """Observations = the image flattened and scaled to [0, 1]."""

    def default_params(self):
        return self.env.default_params()

    def _view(self, obs, params):
        return jnp.asarray(obs, jnp.float32).reshape(-1) / 255.0

    def observation_space(self, params):
        n = int(np.prod(self.env.observation_space(params).shape))
        return spaces.Box.of(np.zeros(n), np.ones(n))
