"""Lay the leading batch axis over all local devices (Mesh + NamedSharding)."""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec


def batch_mesh(devices=None) -> Mesh:
    """A 1-D mesh named ``batch`` over ``devices`` (default: all local devices)."""
    devices = devices if devices is not None else jax.local_devices()
    return Mesh(np.asarray(devices), ("batch",))


def padded_size(size: int, n_devices: int) -> int:
    return -(-size // n_devices) * n_devices


def pad_batch(tree, size: int, target: int):
    """Pad every leaf's leading axis from ``size`` to ``target`` by repeating row 0.

    Padding rows compute real (duplicate) work and are dropped from results.
    """
    if target == size:
        return tree
    idx = np.concatenate([np.arange(size), np.zeros(target - size, np.int64)])
    return jax.tree_util.tree_map(lambda x: jnp.asarray(x)[idx], tree)


def shard_batch(tree, mesh: Mesh):
    """Place ``tree`` with its leading axis split over the mesh's ``batch`` axis."""
    sharding = NamedSharding(mesh, PartitionSpec("batch"))
    return jax.device_put(tree, sharding)
