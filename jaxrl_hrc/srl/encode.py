"""Frozen encoders: images -> learned states, in batches (for the metrics) or per env step."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from jaxrl_hrc.srl.model import SRLNet, to_float
from jaxrl_hrc.srl.train import SRLParams


def embed(net: SRLNet, srl: SRLParams, images):
    """States [..., d] of uint8 images [..., H, W, C] (evaluation mode: BatchNorm averages)."""
    lead = images.shape[: images.ndim - 3]
    x = to_float(images.reshape((-1, *images.shape[-3:])))
    z = net.apply({"params": srl.params, "batch_stats": srl.batch_stats}, x, False)
    return z.reshape((*lead, z.shape[-1]))


def embed_dataset(net: SRLNet, srl: SRLParams, images, chunk: int = 512):
    """States [N, d] of images [N, H, W, C], ``chunk`` images at a time (bounded memory)."""
    n = images.shape[0]
    pad = (-n) % chunk
    padded = jnp.concatenate([images, jnp.zeros((pad, *images.shape[1:]), images.dtype)]) if pad else images
    blocks = padded.reshape((-1, chunk, *images.shape[1:]))
    z = jax.lax.map(lambda blk: embed(net, srl, blk), blocks)
    return z.reshape((-1, z.shape[-1]))[:n]
