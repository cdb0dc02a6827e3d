"""A resumable Keepaway study: each phase's state after every curve point or generation,
under ``OUT/checkpoint/``, so a run cut by a time limit continues where it stopped.

Files (each written atomically, the one it replaces kept as ``<name>.prev`` until the new
one is whole):

- ``build.pkl``: the random-play curves and every variant's starting parameters (VQQL's
  codebooks after the replay pass, 2SRL's leaf boxes and Q tables), so a resumed run does
  not play or fit them again;
- ``td.pkl``: the lockstep games, every learner's parameters, the curve points so far and
  the PRNG key, after each curve point;
- ``td_done.pkl``: the finished value-based phase (summary entries, curves, timing);
- ``evolution.pkl``: the populations, the key and the curve so far, after each generation.

Arrays are stored as NumPy (``jax.device_get``) in a pickle: our own files, read back by
the same code. A checkpoint records the config it was written for; resuming under another
(other than the wall-clock caps, the plots switch and the names) is refused with the keys
that differ.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import jax

from jaxrl_hrc.engine.store.atomic import atomic_write_bytes

# keys that may change between a cut run and its continuation
FREE_KEYS = ("experiment", "description", "plots", "max_wall_s", "resume")
FREE_EVOLUTION_KEYS = ("max_wall_s",)


def fingerprint(cfg: dict) -> dict:
    """The config less the keys a continuation may change."""
    out = {k: v for k, v in cfg.items() if k not in FREE_KEYS}
    out["evolution"] = {k: v for k, v in cfg["evolution"].items() if k not in FREE_EVOLUTION_KEYS}
    return out


def _diff(a: dict, b: dict, prefix: str = "") -> list[str]:
    keys = sorted(set(a) | set(b))
    out = []
    for k in keys:
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            out += _diff(x, y, f"{prefix}{k}.")
        elif x != y:
            out.append(f"{prefix}{k}")
    return out


class Checkpoints:
    """Save and load the study's phase states in ``folder`` for the config ``cfg``."""

    def __init__(self, folder, cfg: dict):
        self.folder = Path(folder)
        self.cfg = fingerprint(cfg)

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.pkl"

    def save(self, name: str, state) -> None:
        blob = pickle.dumps({"config": self.cfg, "state": jax.device_get(state)}, protocol=pickle.HIGHEST_PROTOCOL)
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.path(name)
        atomic_write_bytes(path, blob, keep_previous=path.with_name(path.name + ".prev"))

    def load(self, name: str):
        """The state saved as ``name``, or None; ``ValueError`` if another config wrote it."""
        path = self.path(name)
        if not path.exists():
            return None
        with path.open("rb") as f:
            saved = pickle.load(f)
        differ = _diff(saved["config"], self.cfg)
        if differ:
            raise ValueError(
                f"{path}: written for another config (keys {', '.join(differ)} differ); "
                "run into another folder, delete its checkpoint/ or set resume: false"
            )
        return saved["state"]
