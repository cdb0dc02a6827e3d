"""What fixes an SRL model: objectives, embedded dimension, conv configuration, split, weights.

``parse_spec(raw) -> SRLSpec`` validates a config mapping before anything compiles::

    objectives: [autoencoder, inverse, reward]   # one reconstruction objective at most
    state_dim: 200                               # the embedded dimension (§5.3)
    conv_config: 2                               # §5.1: 1, 2 or 3 (encoders.CONV_CONFIGS)
    weights: {inverse: 1.0}                      # eq. 10; unnamed objectives weigh 1
    split: {autoencoder: 198, inverse: 2}        # §2.3.2; null: the combination model
    l1: 0.0, l2: 0.0                             # §5.5 regularisation, eq. 17
    dae_noise: 0.1, vae_beta: 1.0
    epochs: 30, batch_size: 256, lr: 0.001, val_fraction: 0.2

With ``split`` each named objective reads its own slice of the state, in the order listed
(the slices add up to ``state_dim``); an objective not named reads the whole state, as the
toolbox's reward model does in its split model. Without ``split`` every objective acts on
the one embedding (the combination model, eq. 10).
"""

from __future__ import annotations

from dataclasses import dataclass

from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.srl.encoders import CONV_CONFIGS

RECONSTRUCTION = ("autoencoder", "vae", "dae")
OBJECTIVES = (*RECONSTRUCTION, "forward", "inverse", "reward", "priors")
SCHEMA = {
    "objectives": Field(list, ["autoencoder"], item_type=str, doc=f"among {', '.join(OBJECTIVES)}"),
    "state_dim": Field(int, 200, min=1, max=4096, doc="embedded dimension (§5.3)"),
    "conv_config": Field(int, 2, choices=tuple(CONV_CONFIGS), doc="§5.1 network configuration"),
    "weights": Field(dict, {}, doc="objective -> weight of eq. 10 (default 1)"),
    "split": Field(dict, {}, doc="objective -> dims of its slice (§2.3.2); empty: combination"),
    "l1": Field(float, 0.0, min=0.0, doc="l1 coefficient lambda of eq. 17"),
    "l2": Field(float, 0.0, min=0.0, doc="l2 coefficient lambda of eq. 17"),
    "dae_noise": Field(float, 0.1, min=0.0, doc="std of the DAE's Gaussian input noise (pixels in [0, 1])"),
    "vae_beta": Field(float, 1.0, min=0.0, doc="weight of the VAE's KL term"),
    "epochs": Field(int, 30, min=1, doc="§5: 30 epochs, best validation loss kept"),
    "batch_size": Field(int, 256, min=2, doc="the toolbox's minibatch size"),
    "lr": Field(float, 0.001, min=0.0, doc="Adam learning rate (the toolbox's default)"),
    "val_fraction": Field(float, 0.2, min=0.0, max=0.9, doc="§5: 80 / 20 train / validation"),
}


@dataclass(frozen=True)
class SRLSpec:
    objectives: tuple
    state_dim: int = 200
    conv_config: int = 2
    weights: tuple = ()  # ((objective, weight), ...) for hashability
    split: tuple = ()  # ((objective, dims), ...) in state order
    l1: float = 0.0
    l2: float = 0.0
    dae_noise: float = 0.1
    vae_beta: float = 1.0
    epochs: int = 30
    batch_size: int = 256
    lr: float = 0.001
    val_fraction: float = 0.2

    def weight(self, name: str) -> float:
        return dict(self.weights).get(name, 1.0)

    def slice_of(self, name: str) -> slice:
        """The state slice objective ``name`` reads (all of it when not split)."""
        start = 0
        for obj, dims in self.split:
            if obj == name:
                return slice(start, start + dims)
            start += dims
        return slice(0, self.state_dim)

    @property
    def reconstruction(self) -> str | None:
        found = [o for o in self.objectives if o in RECONSTRUCTION]
        return found[0] if found else None

    def resolved(self) -> dict:
        d = {k: getattr(self, k) for k in SCHEMA}
        d.update(objectives=list(self.objectives), weights=dict(self.weights), split=dict(self.split))
        return d


def parse_spec(raw, section: str = "srl") -> SRLSpec:
    """Validate ``raw`` into an ``SRLSpec`` (``ConfigError`` naming ``section.key``)."""
    v = validate(section, raw or {}, SCHEMA)
    objs = v["objectives"]
    if not objs or len(set(objs)) != len(objs):
        raise ConfigError(f"{section}.objectives: expected distinct names among {', '.join(OBJECTIVES)}")
    for o in objs:
        if o not in OBJECTIVES:
            raise ConfigError(f"{section}.objectives: {o!r} is not allowed; allowed: {', '.join(OBJECTIVES)}")
    if sum(o in RECONSTRUCTION for o in objs) > 1:
        raise ConfigError(f"{section}.objectives: at most one of {', '.join(RECONSTRUCTION)}")
    weights = {}
    for k, w in v["weights"].items():
        if k not in objs or isinstance(w, bool) or not isinstance(w, (int, float)) or w < 0:
            raise ConfigError(
                f"{section}.weights.{k}: expected a weight >= 0 of a listed objective ({', '.join(objs)})"
            )
        weights[k] = float(w)
    split = _parse_split(section, v["split"], objs, v["state_dim"])
    fields = {k: v[k] for k in SCHEMA if k not in ("objectives", "weights", "split")}
    return SRLSpec(objectives=tuple(objs), weights=tuple(weights.items()), split=split, **fields)


def _parse_split(section, split: dict, objs, state_dim: int) -> tuple:
    if not split:
        return ()
    for k, d in split.items():
        if k not in objs:
            raise ConfigError(f"{section}.split.{k}: not a listed objective; allowed: {', '.join(objs)}")
        if isinstance(d, bool) or not isinstance(d, int) or d < 1:
            raise ConfigError(f"{section}.split.{k}: expected a positive number of dimensions, got {d!r}")
    if sum(split.values()) != state_dim:
        raise ConfigError(f"{section}.split: the slices add up to {sum(split.values())}, not state_dim={state_dim}")
    return tuple(split.items())
