"""An image observation space: uint8[height, width, channels], values 0 .. 255."""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np


@dataclass(frozen=True)
class ImageBox:
    """RGB images as the pixel envs return them."""

    height: int
    width: int
    channels: int = 3

    dtype = jnp.uint8

    @property
    def shape(self):
        return (self.height, self.width, self.channels)

    def sample(self, key):
        return jax.random.randint(key, self.shape, 0, 256, jnp.int32).astype(jnp.uint8)

    def contains(self, x) -> bool:
        x = np.asarray(x)
        return x.shape == self.shape and x.dtype == np.uint8

    def to_gymnasium(self):
        import gymnasium

        return gymnasium.spaces.Box(0, 255, self.shape, dtype=np.uint8)
