"""Convolutional encoder and decoder of the SRL models (Ren et al. 2021 §5.1, Fig. 4).

The layout follows the S-RL Toolbox's ``CNNAutoEncoder`` / ``CustomCNN`` (Raffin et al. 2018),
which the study says it uses "for most of the models": three conv stages

    conv 7x7 stride 2 (no bias) -> BatchNorm -> ReLU -> max-pool 3x3 stride 2
    conv 3x3 stride 1 (no bias) -> BatchNorm -> ReLU -> max-pool 3x3 stride 2
    conv 3x3 stride 2 (no bias) -> BatchNorm -> ReLU -> max-pool 3x3 stride 2

then one dense layer to the embedded state. The toolbox's images are 224x224 (6x6x64 after
the stages); ours are 64x64, and with "SAME" padding everywhere the stages give 2x2xC.

§5.1 compares three kernel numbers per layer with 1.8k+, 87.9k and 789.0k parameters; the
per-layer numbers are only in the paper's Fig. 4 (an image). We keep the toolbox layout and
scale its kernel number uniformly: ``CONV_CONFIGS`` widths 7, 64 (the toolbox's own) and 205
give 1,953, 83,520 and 787,815 conv + BatchNorm parameters (``conv_param_count``); the dense
layers add what the embedded dimension asks for.

The decoder is the toolbox's in every configuration (Fig. 4 configures "the encoding
network"): a dense layer to a map of the encoder's final size with ``DECODER_WIDTH`` = 64
channels, then stride-2 transposed convolutions of 64 channels (BatchNorm + ReLU between) up
to the image, linear output (the reconstruction loss is a mean squared error on images
scaled to [0, 1]).
"""

from __future__ import annotations

import flax.linen as nn
import jax.numpy as jnp

CONV_CONFIGS = {1: (7, 7, 7), 2: (64, 64, 64), 3: (205, 205, 205)}
DECODER_WIDTH = 64
_KERNELS = (7, 3, 3)
_STRIDES = (2, 1, 2)


def feature_shape(image_hw: tuple[int, int], widths) -> tuple[int, int, int]:
    """(H, W, C) of the encoder's last feature map for ``image_hw`` ("SAME": ceil(n / stride))."""
    h, w = image_hw
    for s in _STRIDES:
        h, w = -(-h // s), -(-w // s)  # conv
        h, w = -(-h // 2), -(-w // 2)  # pool
    return h, w, widths[-1]


def conv_param_count(widths, channels: int = 3) -> int:
    """Parameters of the three conv layers and their BatchNorms (scale + bias)."""
    total, c_in = 0, channels
    for k, c in zip(_KERNELS, widths):
        total += k * k * c_in * c + 2 * c
        c_in = c
    return total


def batch_norm(train: bool) -> nn.BatchNorm:
    """The BatchNorm of every stage: PyTorch's momentum (0.1 of the new batch, flax's 0.9 of the
    old) and the two-pass variance E[(x - mean)^2], as PyTorch's ``BatchNorm2d`` computes it.

    flax's default one-pass E[x^2] - E[x]^2 cancels in float32 when a channel's mean is large
    next to its spread (2 % of the variance lost at mean^2 / var ~ 1e5 on the 1D task's images),
    and by an amount that depends on the order of the sum, so the vmapped and the single-seed
    programs normalised by different variances (docs/guide/srl.md, "vmap over seeds").
    """
    return nn.BatchNorm(use_running_average=not train, momentum=0.9, use_fast_variance=False)


class ConvTrunk(nn.Module):
    """The three conv stages: float images [B, H, W, C] -> flat features [B, h*w*c]."""

    widths: tuple

    @nn.compact
    def __call__(self, x, train: bool):
        for k, s, c in zip(_KERNELS, _STRIDES, self.widths):
            x = nn.Conv(c, (k, k), strides=(s, s), padding="SAME", use_bias=False)(x)
            x = batch_norm(train)(x)
            x = nn.max_pool(nn.relu(x), (3, 3), strides=(2, 2), padding="SAME")
        return x.reshape(x.shape[0], -1)


class ConvDecoder(nn.Module):
    """Embedded states [B, d] -> reconstructed images [B, H, W, C]."""

    widths: tuple
    image_shape: tuple  # (H, W, C)

    @nn.compact
    def __call__(self, z, train: bool):
        h, w, _ = feature_shape(self.image_shape[:2], self.widths)
        c = DECODER_WIDTH
        x = nn.Dense(h * w * c)(z).reshape(z.shape[0], h, w, c)
        while 2 * h <= self.image_shape[0] // 2 or 2 * w <= self.image_shape[1] // 2:
            x = nn.ConvTranspose(c, (3, 3), strides=(2, 2), padding="SAME")(x)
            x = nn.relu(batch_norm(train)(x))
            h, w = 2 * h, 2 * w
        x = nn.ConvTranspose(self.image_shape[2], (4, 4), strides=(2, 2), padding="SAME")(x)
        return _fit(x, self.image_shape)


def _fit(x, image_shape):
    """Crop or edge-pad ``x`` [B, h, w, C] to ``image_shape`` (exact for powers of two)."""
    H, W = image_shape[:2]
    x = x[:, :H, :W]
    pad = ((0, 0), (0, H - x.shape[1]), (0, W - x.shape[2]), (0, 0))
    return jnp.pad(x, pad, mode="edge") if any(p[1] for p in pad) else x
