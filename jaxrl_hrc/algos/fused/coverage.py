"""What the fused kernels cover: ``unsupported(cfg, env, algo)`` says why a resolved static
config of ``qlearning``, ``drrl`` or ``idrrl`` is not run by them (None when it is).

``qlearning.resolve_backend`` reads it: ``auto`` falls back to XLA, ``fused`` raises a
ConfigError naming the reason, both before anything compiles. Every static key the kernels
do not implement must keep its schema default; so an option added to a learner's schema later
is refused by the fused backend until the kernel implements it.
"""

from __future__ import annotations

import jax

# static keys the fused programs implement (any value the checks below accept)
IMPLEMENTED = frozenset(
    {
        "total_steps",
        "n_tilings",
        "tiles_per_dim",
        "table_size",
        "one_dimensional",
        "low",
        "high",
        "initial_weight",
        "steps_per_update",
        "n_eval_episodes",
        "eval_max_steps",
        "max_episodes",
        "backend",
        # the library's tile coder, used as is by the kernel
        "tiles_per_var",
        "dense_limit",
        "table_layout",
        # Curran et al.'s code options in the kernel (fused.program) or its init (fused.trainer)
        "terminal_bootstrap",
        "initial_weight_noise",
        "strict_threshold",
        "episode_budget",
        "reuse_shaping",
        "stage_range",
        # DRRL / IDRRL: the host-side stages (demonstrations, PCA, ranges, diagnostics) ...
        "demos",
        "pca_scale",
        "range_margin",
        "diag_samples",
        "knn_k",
        "dim",
        "dims",
        # ... and the transfer rule, in the kernel
        "unchanged_threshold",
        "patience",
        "min_stage_episodes",
        "max_stage_episodes",
    }
)
ALGOS = ("qlearning", "drrl", "idrrl")


def _schema(algo: str) -> dict:
    if algo == "qlearning":
        from jaxrl_hrc.algos.qlearning import STATIC_SCHEMA
    elif algo == "drrl":
        from jaxrl_hrc.algos.drrl.drrl import STATIC_SCHEMA
    elif algo == "idrrl":
        from jaxrl_hrc.algos.drrl.idrrl import STATIC_SCHEMA
    else:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return STATIC_SCHEMA


def _env_reason(cfg: dict, env) -> str | None:
    from envs_mjx.swimmer import Swimmer
    from envs_mjx.wrappers import DiscreteTorques
    from jaxrl_hrc.algos.fused.envs import lanes_for

    swimmer = isinstance(env, DiscreteTorques) and isinstance(env.env, Swimmer)
    if swimmer and env.env.obs != "angles":
        return "the fused swimmer kernel observes the angles (obs='angles'), got obs='full'"
    if lanes_for(env) is None:
        return f"the fused kernels cover MountainCar2D/3D/4D and discrete-action swimmers only, got {env!r}"
    if swimmer and not (cfg["low"] and cfg["high"]):
        return "the swimmer's velocities are unbounded: set low/high for its tile coder"
    return None


def unsupported(cfg: dict, env, algo: str = "qlearning") -> str | None:
    """Why the fused kernel does not run this resolved static config of ``algo`` on ``env``
    (the bare env, no AutoReset), or None when it does."""
    reason = _env_reason(cfg, env)
    if reason:
        return reason
    if jax.config.jax_enable_x64:
        return "the fused kernel computes in float32; jax_enable_x64 is on"
    if cfg["one_dimensional"]:
        return "one_dimensional tilings are not in the fused kernel"
    for key, field in _schema(algo).items():
        if key not in IMPLEMENTED and key in cfg and cfg[key] != field.default:
            return f"{key}={cfg[key]!r} is not implemented by the fused kernel (only its default {field.default!r})"
    if algo == "qlearning":
        return table_reason(cfg, env, _q_features(cfg, env))
    return None


def _q_features(cfg: dict, env) -> int:
    from jaxrl_hrc.algos.qlearning import make_tile_coder

    return make_tile_coder(cfg, env).n_features


def table_reason(cfg: dict, env, n_features: int) -> str | None:
    """The kernel's flat int32 table offsets must not overflow."""
    from jaxrl_hrc.algos.fused.envs import lanes_for

    total = n_features * lanes_for(env).n_actions
    if total >= 2**31:
        return f"features x actions = {total} must be < 2^31 (int32 offsets); use a smaller table_size"
    return None
