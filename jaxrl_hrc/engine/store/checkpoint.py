"""Checkpoint the whole carry of a sweep group between chunks; restore on --resume.

A checkpoint is an ``.npz`` of the carry's leaves (``leaf_0`` ...) and a JSON ``__meta__``
(the sweep puts the config fingerprint, the group and the progress there). ``meta["checksum"]``
is a SHA-256 over the other meta fields and every array's dtype, shape and bytes, so a
truncated file, a flipped byte or a file swapped in from elsewhere is told apart from a good
one. Each save keeps the file it replaces as ``<name>.prev`` until the new one is complete
(written to a temporary file and synced first), so a kill at any moment leaves at least one
whole checkpoint.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from pathlib import Path

import jax
import numpy as np

from jaxrl_hrc.engine.store.atomic import atomic_write_bytes

PREVIOUS_SUFFIX = ".prev"


class CheckpointMismatch(ValueError):
    """A checkpoint's arrays do not fit the carry of the program asked to resume from it."""


class CheckpointCorrupt(ValueError):
    """A checkpoint file that cannot be read whole or whose checksum does not match."""


def previous_path(path) -> Path:
    """Where ``save_checkpoint`` keeps the checkpoint it replaced."""
    path = Path(path)
    return path.with_name(path.name + PREVIOUS_SUFFIX)


def checksum(meta: dict, leaves) -> str:
    """SHA-256 of ``meta`` (less its own ``checksum``) and every leaf's dtype, shape and bytes."""
    h = hashlib.sha256()
    body = {k: v for k, v in meta.items() if k != "checksum"}
    h.update(json.dumps(body, sort_keys=True).encode())
    for x in leaves:
        x = np.ascontiguousarray(x)
        h.update(f"{x.dtype.str}{list(x.shape)}".encode())
        h.update(x.tobytes())
    return "sha256:" + h.hexdigest()


def save_checkpoint(path, carry, meta: dict) -> None:
    """Write ``carry`` (any pytree of arrays) and ``meta`` (JSON) atomically to ``path``.

    The file ``path`` held before is kept as ``previous_path(path)``.
    """
    leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves(jax.device_get(carry))]
    meta = dict(meta)
    meta["checksum"] = checksum(meta, leaves)
    buf = io.BytesIO()
    arrays = {f"leaf_{i}": x for i, x in enumerate(leaves)}
    np.savez(buf, __meta__=np.frombuffer(json.dumps(meta).encode(), np.uint8), **arrays)
    atomic_write_bytes(path, buf.getvalue(), keep_previous=previous_path(path))


# what NumPy and zipfile raise for a file that is cut short or has bytes changed
# NotImplementedError: zipfile's answer to flipped header bits (a 'zip file version 13.6', 'compressed patched data')
_READ_ERRORS = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, UnicodeDecodeError, NotImplementedError)


def _open(path):
    try:
        return np.load(Path(path), allow_pickle=False)
    except FileNotFoundError:
        raise
    except _READ_ERRORS as err:
        raise CheckpointCorrupt(
            f"{path}: not a readable checkpoint ({type(err).__name__}: {_first_line(err)})"
        ) from None


def _first_line(err) -> str:
    lines = str(err).strip().splitlines()
    return lines[0] if lines else type(err).__name__


def _meta_of(data, path) -> dict:
    meta = json.loads(bytes(data["__meta__"]).decode())
    if not isinstance(meta, dict):
        raise CheckpointCorrupt(f"{path}: checkpoint meta is not a mapping")
    return meta


def read_checkpoint_meta(path) -> dict:
    """A checkpoint's ``meta`` alone (the arrays of an .npz are read only when asked for)."""
    with _open(path) as data:
        try:
            return _meta_of(data, path)
        except _READ_ERRORS as err:
            raise CheckpointCorrupt(f"{path}: unreadable meta ({type(err).__name__}: {_first_line(err)})") from None


def read_checkpoint(path) -> tuple[list[np.ndarray], dict]:
    """``(leaves, meta)`` of a checkpoint, read whole and checked against its checksum.

    Raises ``CheckpointCorrupt`` for a file that is cut short, has changed bytes or does not
    match its checksum; ``FileNotFoundError`` when it is missing. A file without a checksum
    (written before checksums existed) is returned as it is.
    """
    with _open(path) as data:
        try:
            meta = _meta_of(data, path)
            n = sum(1 for k in data.files if k.startswith("leaf_"))
            leaves = [data[f"leaf_{i}"] for i in range(n)]
        except _READ_ERRORS as err:
            raise CheckpointCorrupt(f"{path}: unreadable ({type(err).__name__}: {_first_line(err)})") from None
    if "checksum" in meta and checksum(meta, leaves) != meta["checksum"]:
        raise CheckpointCorrupt(f"{path}: checksum mismatch (the file was changed or damaged)")
    return leaves, meta


def fit_leaves(path, leaves, like):
    """``leaves`` unflattened into the structure of ``like``; ``CheckpointMismatch`` when their
    count, shapes or dtypes differ from it (a carry laid out by another version of the code)."""
    treedef = jax.tree_util.tree_structure(like)
    ref = jax.tree_util.tree_leaves(like)
    if len(leaves) != len(ref):
        raise CheckpointMismatch(f"checkpoint {path} holds {len(leaves)} arrays, the carry to resume has {len(ref)}")
    for i, (a, r) in enumerate(zip(leaves, ref)):
        if tuple(a.shape) != tuple(r.shape) or np.dtype(a.dtype) != np.dtype(r.dtype):
            raise CheckpointMismatch(
                f"checkpoint {path}: array {i} is {a.dtype}{list(a.shape)}, "
                f"the carry to resume expects {np.dtype(r.dtype)}{list(r.shape)}"
            )
    return jax.tree_util.tree_unflatten(treedef, leaves)


def load_checkpoint(path, like):
    """Read a checkpoint; ``like`` is a pytree (or ShapeDtypeStructs) giving the structure.

    Returns ``(carry_as_numpy, meta)``. Raises ``CheckpointCorrupt`` (see ``read_checkpoint``)
    or ``CheckpointMismatch`` (see ``fit_leaves``): a carry laid out by another version of the
    code (e.g. a learner state with a field added) must not be unflattened into the wrong fields.
    """
    leaves, meta = read_checkpoint(path)
    return fit_leaves(path, leaves, like), meta
