"""Checkpoint the whole carry of a sweep group between chunks; restore on --resume."""
from __future__ import annotations

import io
import json
from pathlib import Path

import jax
import numpy as np

from jaxrl_hrc.atomic import atomic_write_bytes


def save_checkpoint(path, carry, meta: dict) -> None:
    """Write ``carry`` (any pytree of arrays) and ``meta`` (JSON) atomically to ``path``."""
    leaves = jax.tree_util.tree_leaves(jax.device_get(carry))
    buf = io.BytesIO()
    arrays = {f"leaf_{i}": np.asarray(x) for i, x in enumerate(leaves)}
    np.savez(buf, __meta__=np.frombuffer(json.dumps(meta).encode(), np.uint8), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path, like):
    """Read a checkpoint; ``like`` is a pytree (or ShapeDtypeStructs) giving the structure.

    Returns ``(carry_as_numpy, meta)``; raises ValueError if shapes do not match.
    """
    with np.load(Path(path)) as data:
        meta = json.loads(bytes(data["__meta__"]).decode())
        treedef = jax.tree_util.tree_structure(like)
        ref = jax.tree_util.tree_leaves(like)
        leaves = [data[f"leaf_{i}"] for i in range(len(ref))]
    for i, (a, r) in enumerate(zip(leaves, ref)):
        if tuple(a.shape) != tuple(r.shape):
            raise ValueError(f"checkpoint {path}: leaf {i} has shape {a.shape}, expected {tuple(r.shape)}")
    return jax.tree_util.tree_unflatten(treedef, leaves), meta
