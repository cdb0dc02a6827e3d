"""IDRRL's transfer rule (Curran et al. 2016 §3.1) as traced counters: when a stage hands over
to the next (the rule's statement is ``jaxrl_hrc.algos.drrl.idrrl``'s docstring).

``strict`` (static ``strict_threshold``): an episode is converged when its fraction of
unchanged updates is > the threshold, as Curran et al.'s code tests (``val > .95``), instead
of >= (the default).
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
from flax import struct

_TRANSFER_FIELDS = ("stage", "stage_episodes", "streak", "ep_updates", "ep_unchanged")


@struct.dataclass
class Transfer:
    """The transfer rule's counters, held as one int32[5] vector updated by one op: as five scalar
    loop-carried values they compile (XLA:GPU, for an H100) to a tiny kernel each per env step,
    so Swimmer3 IDRRL's step is 39 kernels with the vector and 44 with scalars (the time on a
    card is not measured).

    ``stage`` current stage; ``stage_episodes`` episodes finished in it; ``streak`` consecutive
    converged episodes; ``ep_updates`` updates in the running episode; ``ep_unchanged`` of
    which left the greedy action unchanged.
    """

    counts: Any  # int32[5], in the order of _TRANSFER_FIELDS

    stage = property(lambda self: self.counts[0])
    stage_episodes = property(lambda self: self.counts[1])
    streak = property(lambda self: self.counts[2])
    ep_updates = property(lambda self: self.counts[3])
    ep_unchanged = property(lambda self: self.counts[4])

    @classmethod
    def of(cls, **fields) -> Transfer:
        return cls(jnp.stack([jnp.asarray(fields[f], jnp.int32) for f in _TRANSFER_FIELDS]))

    def with_counts(self, **fields) -> Transfer:
        """A copy with the named counters set (``replace`` would set the whole vector)."""
        return Transfer.of(**{f: fields.get(f, getattr(self, f)) for f in _TRANSFER_FIELDS})


def transfer_init() -> Transfer:
    return Transfer(jnp.zeros((len(_TRANSFER_FIELDS),), jnp.int32))


def transfer_step(
    t: Transfer,
    unchanged,
    done,
    n_stages: int,
    threshold,
    patience: int,
    min_episodes: int,
    max_episodes: int = 0,
    strict: bool = False,
):
    """Account one update (``unchanged``: greedy action kept) and, if ``done``, the episode.

    Returns ``(transfer, fraction, advanced)``: the episode's unchanged fraction (valid when
    ``done``) and whether the stage moved on at this step.
    """
    updates = t.ep_updates + 1
    kept = t.ep_unchanged + unchanged.astype(jnp.int32)
    fraction = kept / updates
    converged = fraction > threshold if strict else fraction >= threshold
    streak = jnp.where(done, jnp.where(converged, t.streak + 1, 0), t.streak)
    episodes = t.stage_episodes + done.astype(jnp.int32)
    ready = (streak >= patience) & (episodes >= min_episodes)
    if max_episodes:
        ready = ready | (episodes >= max_episodes)
    advance = done & ready & (t.stage < n_stages - 1)
    zero = jnp.zeros((), jnp.int32)
    new = Transfer.of(
        stage=t.stage + advance.astype(jnp.int32),
        stage_episodes=jnp.where(advance, zero, episodes),
        streak=jnp.where(advance, zero, streak),
        ep_updates=jnp.where(done, zero, updates),
        ep_unchanged=jnp.where(done, zero, kept),
    )
    return new, fraction, advance
