"""Stages of DRRL / IDRRL: demonstrations -> PCA -> one tile coder per hyperplane (Curran et al. 2016 §3).

Built on the host when a trainer is made (PCA is fitted once per experiment, so it is
static): ``get_demos`` collects or loads the demonstrations the static config names,
``fit_pca`` fits the hyperplanes, and stage d (a dimension of the projection, or ``"full"``)
gets a tile coder over ``demo_range`` of the projected demonstrations, or with
``stage_range: box`` over the range of the projected corners of the full-state box
(``projection.box_range``: Curran et al.'s code, ``QTilesReuse::compute_all_states``). The
full state uses the env box or the config's ``low``/``high``, with ``tiles_per_var`` per
variable where given; projected stages use ``tiles_per_dim`` on each component (their code:
10 per projected dimension whatever the full stage's resolution).

All stages share one flat weight table [F, A]; stage k owns rows
``offsets[k] .. offsets[k+1]``, and ``phi(obs) -> int32[S, T]`` gives every stage's active
rows at once (T tilings each), so a traced stage index can pick or mask them.

Table sizes: stage d is dense ((tiles + 1)^d slots per tiling) unless ``table_size`` > 0
and the dense block is larger, in which case it hashes into ``table_size`` slots (per tiling,
or one shared table with ``table_layout: shared``).

Diagnostics (the SRL study eqs. 13-16): for every d = 1 ... n, GTC_mean and KNN-MSE of the
projection onto the first d components against the demonstrations in standardised units
(each variable z-scored, so velocities count as much as positions), plus the cumulative
explained variance ratio; on at most ``diag_samples`` evenly spaced demonstration states.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos import qlearning
from jaxrl_hrc.algos.drrl import demos as demos_mod
from jaxrl_hrc.approx.metrics import gtc_mean, knn_mse
from jaxrl_hrc.approx.projection import PCA, box_range, demo_range, fit_pca, project
from jaxrl_hrc.approx.tile_coding import TileCoder
from jaxrl_hrc.core.schema import ConfigError, Field

# keys shared by DRRL and IDRRL, added to qlearning's static schema
PROJECTION_SCHEMA = {
    "demos": Field(dict, {}, doc="demonstrations (jaxrl_hrc.algos.drrl.demos.DEMO_SCHEMA): kind, n_states, seed, path"),
    "pca_scale": Field(bool, True, doc="standardise each state variable before the SVD"),
    "range_margin": Field(float, 0.05, min=0.0, doc="widen projected demo ranges by this fraction"),
    "stage_range": Field(
        str,
        "demos",
        choices=("demos", "box"),
        doc="projected stages' tile box: projected demos (+ range_margin) or projected corners of the state box",
    ),
    "diag_samples": Field(int, 5_000, min=0, doc="demo states used for GTC / KNN-MSE (0: none)"),
    "knn_k": Field(int, 5, min=1, doc="neighbours k of KNN-MSE"),
}


class Stages(NamedTuple):
    dims: tuple  # int d of each stage; n (the state size) for the full state
    coders: tuple  # TileCoder per stage
    offsets: tuple  # first row of each stage in the flat table; offsets[-1] = F
    pca: PCA
    diagnostics: dict  # name -> float[n] numpy arrays (index d-1)
    demos_meta: dict
    full: bool  # the last stage is the full state (IDRRL), not a projection

    @property
    def n_features(self) -> int:
        return self.offsets[-1]

    def features(self, obs, k: int):
        """Input of stage ``k``'s tile coder: projection onto d components, or obs itself."""
        if self.full and k == len(self.dims) - 1:
            return obs
        return project(self.pca, obs, self.dims[k])

    def phi(self, obs):
        """Active rows of every stage in the flat table: int32[S, T]."""
        return jnp.stack([c.active_tiles(self.features(obs, k)) + self.offsets[k] for k, c in enumerate(self.coders)])


def _coder(low, high, cfg: dict, tiles) -> TileCoder:
    """Stage coder: dense unless ``table_size`` > 0 and smaller than the dense block."""
    per_dim = np.broadcast_to(np.asarray(tiles), (int(np.size(low)),))
    dense = int(np.prod(per_dim.astype(float) + 1))
    size = cfg["table_size"] if 0 < cfg["table_size"] < dense else 0
    return qlearning.coder_of(cfg, low, high, tiles if np.ndim(tiles) == 0 else list(tiles), table_size=size)


# qlearning options a Q-learning demonstrator inherits from the config when they are set
_DEMO_Q_OPTIONS = ("tiles_per_var", "table_layout", "dense_limit", "initial_weight_noise", "terminal_bootstrap")


def demo_spec(cfg: dict) -> dict:
    """The demonstrations spec of a static config; Q-learning demonstrators default to the
    config's own tile coder (tilings, tiles, table size, box)."""
    spec = dict(cfg["demos"])
    if spec.get("kind", "random") != "random":
        own = {k: cfg[k] for k in ("n_tilings", "tiles_per_dim", "table_size", "low", "high")}
        # the authors'-code options travel too, but only when set: a default-valued key in q_static
        # would change the demonstrations' cache key of every config written before they existed
        schema = qlearning.STATIC_SCHEMA
        own.update({k: cfg[k] for k in _DEMO_Q_OPTIONS if k in cfg and cfg[k] != schema[k].default})
        spec["q_static"] = dict(own, **spec.get("q_static", {}))
    return spec


def state_size(env) -> int:
    return int(env.observation_space(env.default_params()).shape[0])


def check_box(path: str, cfg: dict, env) -> None:
    """The full-state tile coder needs a finite box: the env's or ``low``/``high``."""
    space = env.observation_space(env.default_params())
    n = state_size(env)
    for key in ("low", "high"):
        if cfg[key] and len(cfg[key]) != n:
            raise ConfigError(f"{path}.{key}: expected {n} numbers (the state size), got {len(cfg[key])}")
    low = np.asarray(cfg["low"] or space.low, float)
    high = np.asarray(cfg["high"] or space.high, float)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ConfigError(f"{path}.low/high: the observation space is unbounded; give finite low and high")


def diagnostics(pca: PCA, states, n_samples: int, k: int) -> dict:
    """GTC_mean, KNN-MSE and cumulative explained variance of d = 1 ... n components."""
    n = states.shape[1]
    out = {"pca_explained_variance_ratio": np.cumsum(np.asarray(pca.explained_variance_ratio))}
    if n_samples == 0:
        return out
    idx = np.linspace(0, len(states) - 1, min(n_samples, len(states))).astype(int)
    x = jnp.asarray(states[idx])
    z = (x - x.mean(0)) / jnp.where(x.std(0) > 0, x.std(0), 1.0)
    emb = [project(pca, x, d) for d in range(1, n + 1)]
    out["pca_gtc_mean"] = np.asarray([float(gtc_mean(e, z)) for e in emb])
    out["pca_knn_mse"] = np.asarray([float(knn_mse(e, z, k=min(k, len(idx) - 1))) for e in emb])
    return out


def build_stages(cfg: dict, env, dims, full: bool) -> Stages:
    """Collect/load demonstrations, fit PCA, make one tile coder per stage (host side)."""
    n = state_size(env)
    demos = demos_mod.get_demos(env, demo_spec(cfg))
    dtype = jnp.zeros(()).dtype
    pca = jax.tree_util.tree_map(
        lambda a: jnp.asarray(a, dtype), fit_pca(jnp.asarray(demos.states, dtype), cfg["pca_scale"])
    )
    coders = []
    # the full-state box (needs finite bounds): for the full stage and for stage_range "box"
    box = qlearning.make_tile_coder(cfg, env) if full or cfg.get("stage_range") == "box" else None
    for d in dims:
        if cfg.get("stage_range", "demos") == "box":
            lo, hi = box_range(pca, np.asarray(box.low), np.asarray(box.high), d)
        else:
            lo, hi = demo_range(pca, jnp.asarray(demos.states, dtype), d, cfg["range_margin"])
        coders.append(_coder(np.asarray(lo), np.asarray(hi), cfg, cfg["tiles_per_dim"]))
    all_dims = tuple(int(d) for d in dims)
    if full:
        coders.append(_coder(box.low, box.high, cfg, cfg.get("tiles_per_var") or cfg["tiles_per_dim"]))
        all_dims += (n,)
    offsets = tuple(int(o) for o in np.cumsum([0] + [c.n_features for c in coders]))
    diag = diagnostics(pca, demos.states, cfg["diag_samples"], cfg["knn_k"])
    return Stages(all_dims, tuple(coders), offsets, pca, diag, dict(demos.meta), full)
