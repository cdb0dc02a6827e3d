"""DRRL (Curran et al. 2016 §3): tile-coded Q-learning on the projection of the state onto the first
``dim`` principal components of the demonstrations (d = 1 ... n-1 in Fig. 2).

The feature map is ``TileCoder(demo_range(pca, demos, d)).active_tiles(project(pca, s, d))``;
learning is ``qlearning.learner_step`` on those tiles, through the one-stage case of the
IDRRL trainer (no reuse, no transfer). ``dim = n`` is PCA-rotated Q-learning.
"""

from __future__ import annotations

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import qlearning
from jaxrl_hrc.algos.drrl.idrrl import check_static, make_staged_trainer, summary_extra  # noqa: F401 (module API)
from jaxrl_hrc.algos.drrl.idrrl import resolve_static as _resolve
from jaxrl_hrc.algos.drrl.stages import PROJECTION_SCHEMA, build_stages
from jaxrl_hrc.core.schema import Field
from jaxrl_hrc.core.trainer import Trainer

STATIC_SCHEMA = dict(
    qlearning.SHARED_STATIC_SCHEMA,
    **PROJECTION_SCHEMA,
    dim=Field(int, 2, min=1, doc="hyperplane dimension d"),
    backend=qlearning.STATIC_SCHEMA["backend"],  # fused: jaxrl_hrc.algos.fused.trainer
)
HPARAM_SCHEMA = qlearning.HPARAM_SCHEMA


def make_trainer(static: dict, env) -> Trainer:
    cfg = _resolve(static, STATIC_SCHEMA)
    bare = env.env if isinstance(env, AutoReset) else env
    fused = qlearning.resolve_backend(cfg, bare, "drrl") == "fused"  # before the demonstrations are collected
    stages = build_stages(cfg, bare, [cfg["dim"]], full=False)
    if fused:
        from jaxrl_hrc.algos.fused.trainer import make_fused_staged_trainer

        return make_fused_staged_trainer(cfg, bare, stages)
    return make_staged_trainer(cfg, bare, stages)
