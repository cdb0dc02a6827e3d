"""Q-networks: the Atari conv torso for images, an MLP for vectors (Mnih et al. 2015).

Follows the S-RL Toolbox's DQN (``rl_baselines/rl_algorithm/deepq.py``, OpenAI baselines'
``deepq.models``): images go through convolutions (32 8x8 stride 4, 64 4x4 stride 2,
64 3x3 stride 1, ReLU, no padding) and one hidden layer of 256 ReLU units; vectors (ground
truth or learned states) through an MLP of two 64-unit ReLU layers. ``dueling`` splits the
head into a state value and mean-centred advantages (Wang et al. 2016; the toolbox's
default for pixels). Weights are Glorot-uniform, biases zero (TensorFlow's layer defaults,
which baselines used). uint8 images are scaled to [0, 1] inside the network.
"""

from __future__ import annotations

from dataclasses import dataclass

import flax.linen as nn
import jax.numpy as jnp

CONV_LAYERS = ((32, 8, 4), (64, 4, 2), (64, 3, 1))  # (features, kernel, stride)
TORSOS = ("auto", "conv", "mlp")
MIN_IMAGE = 36  # the smallest side the three unpadded convolutions reduce to a 1 x 1 map


@dataclass(frozen=True)
class QNetConfig:
    """Static network description: observation shape, number of actions, layer sizes."""

    obs_shape: tuple
    n_actions: int
    torso: str  # "conv" or "mlp" (resolved from "auto")
    hidden: tuple  # MLP hidden sizes, or the conv torso's dense layers
    dueling: bool


def resolve_torso(torso: str, obs_shape: tuple) -> str:
    """``"auto"``: conv for image observations [H, W, C], MLP for vectors [d]."""
    if torso == "auto":
        torso = "conv" if len(obs_shape) == 3 else "mlp"
    if torso == "conv" and len(obs_shape) != 3:
        raise ValueError(f"static.torso: 'conv' needs image observations [H, W, C], got shape {obs_shape}")
    if torso == "conv" and min(obs_shape[:2]) < MIN_IMAGE:
        raise ValueError(
            f"static.torso: the conv torso needs images of at least {MIN_IMAGE} x {MIN_IMAGE}, got {obs_shape}"
        )
    if torso == "mlp" and len(obs_shape) != 1:
        raise ValueError(f"static.torso: 'mlp' needs vector observations [d], got shape {obs_shape}")
    return torso


class QNetwork(nn.Module):
    """obs [..., *obs_shape] -> Q-values [..., n_actions]."""

    config: QNetConfig

    @nn.compact
    def __call__(self, obs):
        c = self.config
        dense = lambda n: nn.Dense(n, kernel_init=nn.initializers.xavier_uniform())
        lead = obs.shape[: obs.ndim - len(c.obs_shape)]
        x = obs.reshape((-1,) + tuple(c.obs_shape))
        if c.torso == "conv":
            x = x.astype(jnp.float32) / 255.0 if obs.dtype == jnp.uint8 else x.astype(jnp.float32)
            for feat, kernel, stride in CONV_LAYERS:
                conv = nn.Conv(
                    feat, (kernel, kernel), (stride, stride), "VALID", kernel_init=nn.initializers.xavier_uniform()
                )
                x = nn.relu(conv(x))
            x = x.reshape((x.shape[0], -1))
        else:
            x = x.astype(jnp.zeros(()).dtype)
        for h in c.hidden:
            x = nn.relu(dense(h)(x))
        if c.dueling:
            adv = dense(c.n_actions)(x)
            q = dense(1)(x) + adv - jnp.mean(adv, axis=-1, keepdims=True)
        else:
            q = dense(c.n_actions)(x)
        return q.reshape(lead + (c.n_actions,))
