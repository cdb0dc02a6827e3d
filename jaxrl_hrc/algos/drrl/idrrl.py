"""Iterative DRRL with Q-value reuse (Curran et al. 2016 §3.1-3.2), as a Trainer.

Stages d = 1, 2, ..., n-1 (PCA hyperplanes from demonstrations, ``jaxrl_hrc.algos.drrl.stages``),
then the full state. In stage c the value is (eq. 3, one term per finished stage)

    Q(s, a) = Σ_{k<c} [Q_k(χ_k(s), a) + shift] + Q_c(s, a),    χ_k(s) = project(s, d_k),

the ε-greedy policy and the TD error use that sum, and only stage c's weights change
(``qlearning.learner_step`` with the reused sum as the frozen ``prior``). ``shift`` is the
hparam ``reuse_shift``: 0 is plain Q-value reuse; R_max (Mountain Car: 100) is §3.2's
admissible heuristic, R_max added to each reused value.

Transfer rule (§3.1, "at least 95% converged (unchanged before and after an update)"):
after every update we compare the greedy action at the updated state before and after
the update (first-index argmax, so ties do not count as changes); at the end of an
episode its fraction of unchanged updates ``>= unchanged_threshold`` counts as one
converged episode. The stage ends after ``patience`` consecutive converged episodes,
once it has run ``min_stage_episodes`` episodes (or, if ``max_stage_episodes`` > 0, after
that many regardless). The stage index is traced, per seed: every stage has its own rows
of one flat table (static shapes) and every stage's Q is computed and masked by stage.

Choices: later stages start at weight 0, so the reused sum is their initialisation
(§3.2 "Q-value reuse as a heuristic for action-value initialization"); ``initial_weight``
applies to stage 1 (``initial_weight_noise`` is added to every stage's rows, as Curran et
al.'s code draws each new tile of any stage).

Options for the authors' code (defaults off): ``strict_threshold`` (converged means > the
threshold), ``reuse_shaping`` (from the second stage on, this is added to the reward that the
TD target sees when the executed action is the frozen stages' majority greedy action at s_t;
their ``QTilesReuse::update`` adds -0.1; the logged return stays the env's) and the qlearning
options ``terminal_bootstrap``, ``initial_weight_noise``, ``episode_budget``. Demonstrations are collected (or loaded from the cache or a file) and
PCA is fitted on the host when the trainer is built, once per variant (it fixes shapes).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import qlearning
from jaxrl_hrc.algos.drrl.demos import resolve_spec
from jaxrl_hrc.algos.drrl.stages import PROJECTION_SCHEMA, Stages, build_stages, check_box, state_size
from jaxrl_hrc.algos.drrl.transfer import Transfer, transfer_init, transfer_step  # noqa: F401 (module API)
from jaxrl_hrc.core.episode_log import EpisodeLog, episode_log_init
from jaxrl_hrc.core.schema import ConfigError, Field, traced_hparams, validate
from jaxrl_hrc.core.trainer import Trainer

STATIC_SCHEMA = dict(
    qlearning.SHARED_STATIC_SCHEMA,
    **PROJECTION_SCHEMA,
    backend=qlearning.STATIC_SCHEMA["backend"],  # fused: jaxrl_hrc.algos.fused.trainer
    **{
        "dims": Field(list, [], item_type=int, min=1, doc="hyperplane dimensions in order; [] = 1 ... n-1"),
        "unchanged_threshold": Field(float, 0.95, min=0.0, max=1.0, doc="converged: this fraction unchanged (§3.1)"),
        "patience": Field(int, 1, min=1, doc="consecutive converged episodes that end a stage"),
        "min_stage_episodes": Field(int, 10, min=1, doc="episodes a stage runs at least"),
        "max_stage_episodes": Field(int, 0, min=0, doc="force the transfer after this many (0: never)"),
        "strict_threshold": Field(bool, False, doc="converged: fraction > unchanged_threshold (not >=)"),
        "reuse_shaping": Field(
            float, 0.0, doc="reward added in stages after the first when acting as the frozen stages' majority"
        ),
    },
)
HPARAM_SCHEMA = dict(
    qlearning.HPARAM_SCHEMA,
    reuse_shift=Field(float, 0.0, doc="added to each reused stage value; R_max = §3.2's admissible heuristic"),
)


# ---- Q-value reuse ---------------------------------------------------------------
def staged_q(weights, rows, stage, shift):
    """(reused, current) Q-values float[A]: Σ_{k<stage} (Q_k + shift) and Q_stage.

    ``weights`` [F, A]; ``rows`` int32[S, T] (every stage's active rows); ``stage`` traced.
    """
    q = jnp.sum(weights[rows], axis=1)  # [S, A], every stage's Q
    finished = (jnp.arange(rows.shape[0]) < stage)[:, None]
    reused = jnp.sum(jnp.where(finished, q + shift, 0.0), axis=0)
    return reused, q[stage]


def staged_linear_q(stages: Stages, weights, stage, shift, terminal_bootstrap: bool = False) -> qlearning.LinearQ:
    """``LinearQ`` of stage ``stage``: its own tiles learn, the finished ones are a prior."""
    phi = lambda obs: stages.phi(obs)[stage]
    prior = None if len(stages.dims) == 1 else (lambda obs: staged_q(weights, stages.phi(obs), stage, shift)[0])
    return qlearning.LinearQ(phi, prior, 1.0 / stages.coders[0].n_active, terminal_bootstrap)


def majority_action(weights, rows, stage):
    """The frozen stages' majority greedy action (int32): each stage k < ``stage`` votes for
    its first-index argmax of Q_k(s, ·), and the most-voted action wins (lowest index on
    ties), as in Curran et al.'s ``QTilesReuse::compute_action_values``."""
    q = jnp.sum(weights[rows], axis=1)  # [S, A]
    n_actions = q.shape[-1]
    finished = (jnp.arange(rows.shape[0]) < stage)[:, None]
    votes = jnp.sum(jnp.where(finished, jax.nn.one_hot(jnp.argmax(q, axis=-1), n_actions), 0.0), axis=0)
    return jnp.argmax(votes).astype(jnp.int32)


def reuse_step(qf: qlearning.LinearQ, env, key, weights, env_state, obs, hparams, env_params, active=None, bonus=None):
    """``qlearning.learner_step`` (same keys, same update) that also returns Q(s_t, ·) before
    and after the update, for the transfer rule. ``active``: as in ``learner_step``;
    ``bonus``: (majority action, reward added to the TD target when the action equals it) or None.

    After: the T active tiles of (s_t, a_t) each got step·δ and lie in distinct tiling
    blocks, and the reused stages are frozen, so only Q(s_t, a_t) moves, by T·step·δ. We
    add that instead of re-reading the table: a second read of the pre-update table
    would make XLA copy the whole table every step. (With ``table_layout: shared`` two tilings
    may hash to one slot, about T²/(2·table_size) of the steps: Q then moves a little more than
    T·step·δ, which the transfer statistic does not see.)
    """
    k_act, k_env = jax.random.split(key)
    q_tm1, tiles_tm1 = qf(weights, obs)
    action = qlearning.epsilon_greedy(k_act, q_tm1, hparams["epsilon"])
    next_obs, new_state, reward, terminated, truncated, info = env.step(k_env, env_state, action, env_params)
    q_t, _ = qf(weights, info["final_obs"])  # bootstraps through truncation
    discount = qlearning.discount_of(qf, hparams["gamma"], terminated, q_t.dtype)
    target_r = reward.astype(q_t.dtype)
    if bonus is not None:
        majority, value = bonus
        target_r = target_r + jnp.where(action == majority, value, 0.0).astype(q_t.dtype)
    delta = qlearning.td_error(q_tm1, action, target_r, discount, q_t)
    size = hparams["alpha"] * qf.step_size
    if active is not None:
        size = size * active.astype(q_t.dtype)
        next_obs, new_state = qlearning.gate(active, (next_obs, new_state), (obs, env_state))
    step = jnp.asarray(size * delta, weights.dtype)
    weights = qlearning.td_update(weights, tiles_tm1, action, delta, size)
    q_after = q_tm1.at[action].add(tiles_tm1.shape[0] * step)
    return weights, new_state, next_obs, qlearning.StepOut(reward, terminated, truncated, delta), q_tm1, q_after


# ---- the Trainer -------------------------------------------------------------------
@struct.dataclass
class IDRRLCarry:
    weights: jax.Array  # [F, A], every stage's rows
    env_state: Any
    obs: jax.Array
    key: jax.Array
    log: EpisodeLog
    transfer: Transfer
    switch: jax.Array  # int32[S-1, 2]: env step at which stage k+1 began and episodes finished by then (-1: never)
    eval_return: jax.Array  # [n_updates, n_eval_episodes]
    eval_step: jax.Array
    n_evals: jax.Array


def resolve_hparams(hparams) -> dict:
    """Fill defaults for missing keys; values may be traced (not range-checked here)."""
    return traced_hparams(hparams, HPARAM_SCHEMA)


def default_dims(cfg: dict, n: int) -> list:
    return cfg["dims"] or list(range(1, n))


def check_static(path: str, static: dict, env, default_params) -> None:
    """Config-time checks (nothing is collected or compiled here)."""
    n = state_size(env)
    qlearning.resolve_static({k: static[k] for k in qlearning.SHARED_STATIC_SCHEMA})
    resolve_spec(f"{path}.demos", static["demos"])
    bad = [d for d in static.get("dims", []) if d >= n]
    if bad:
        raise ConfigError(f"{path}.dims: hyperplane dimensions must be in [1, {n - 1}], got {bad[0]}")
    if "dim" in static and not 1 <= static["dim"] <= n:
        raise ConfigError(f"{path}.dim: expected int in [1, {n}], got {static['dim']}")
    if "dim" not in static:  # IDRRL's last stage tiles the full state
        check_box(path, static, env)


@dataclass(frozen=True, eq=False)
class _Layout:
    """What ``make_staged_trainer`` fixes when it builds the trainer (static, not traced)."""

    cfg: dict  # the resolved static config
    bare: Any  # the env without AutoReset (greedy evaluation)
    train_env: AutoReset
    stages: Stages
    n_actions: int
    n_updates: int
    rule: dict  # transfer_step's static arguments
    diag: dict  # the stages' PCA diagnostics, reported by metrics

    @property
    def n_stages(self) -> int:
        return len(self.stages.dims)


def _staged_layout(cfg: dict, env, stages: Stages) -> _Layout:
    bare = env.env if isinstance(env, AutoReset) else env
    rule = dict(
        n_stages=len(stages.dims),
        threshold=cfg.get("unchanged_threshold", 1.0),
        patience=cfg.get("patience", 1),
        min_episodes=cfg.get("min_stage_episodes", 1),
        max_episodes=cfg.get("max_stage_episodes", 0),
        strict=cfg.get("strict_threshold", False),
    )
    return _Layout(
        cfg=cfg,
        bare=bare,
        train_env=AutoReset(bare),
        stages=stages,
        n_actions=bare.action_space(bare.default_params()).n,
        n_updates=cfg["total_steps"] // cfg["steps_per_update"],
        rule=rule,
        diag={k: jnp.asarray(v) for k, v in stages.diagnostics.items()},
    )


def _staged_init(lay: _Layout, key, hparams, env_params) -> IDRRLCarry:
    cfg, stages = lay.cfg, lay.stages
    dtype = jnp.zeros(()).dtype
    k_reset, key = jax.random.split(key)
    obs, env_state = lay.train_env.reset(k_reset, env_params)
    first = jnp.arange(stages.n_features) < stages.offsets[1]
    never = jnp.full((lay.n_stages - 1, 2), -1, jnp.int32)
    base = jnp.where(first, cfg["initial_weight"], 0.0).astype(dtype)[:, None]
    shape = (stages.n_features, lay.n_actions)
    weights, key = qlearning.initial_weights(key, shape, base, cfg.get("initial_weight_noise", 0.0), dtype)
    return IDRRLCarry(
        weights=weights,
        env_state=env_state,
        obs=obs,
        key=key,
        transfer=transfer_init(),
        # the log's extra columns: the episode's stage and its fraction of unchanged updates
        log=episode_log_init(cfg["max_episodes"], dtype, n_extra=2),
        switch=never,
        eval_return=jnp.zeros((lay.n_updates, cfg["n_eval_episodes"]), dtype),
        eval_step=jnp.zeros((lay.n_updates,), jnp.int32),
        n_evals=jnp.zeros((), jnp.int32),
    )


def _staged_step(lay: _Layout, c: IDRRLCarry, k, hp, env_params) -> IDRRLCarry:
    """One env step of the current stage: the reuse step, the transfer rule, the episode log
    and, when the stage moves on, the switch record."""
    n_stages, cfg = lay.n_stages, lay.cfg
    stage, shift = c.transfer.stage, hp["reuse_shift"]
    qf = staged_linear_q(lay.stages, c.weights, stage, shift, cfg.get("terminal_bootstrap", False))
    active = qlearning.budget_active(c.log, cfg.get("episode_budget", 0))
    bonus = None
    if cfg.get("reuse_shaping", 0.0) and n_stages > 1:
        value = jnp.where(stage > 0, cfg["reuse_shaping"], 0.0)
        bonus = (majority_action(c.weights, lay.stages.phi(c.obs), stage), value)
    weights, env_state, obs, out, q_tm1, q_after = reuse_step(
        qf, lay.train_env, k, c.weights, c.env_state, c.obs, hp, env_params, active, bonus
    )
    before, after = jnp.argmax(q_tm1), jnp.argmax(q_after)
    done = out.terminated | out.truncated
    transfer, fraction, advanced = transfer_step(c.transfer, before == after, done, **lay.rule)
    if active is not None:  # past the budget nothing counts
        transfer, advanced = qlearning.gate(active, (transfer, advanced), (c.transfer, jnp.zeros((), bool)))
    log = qlearning.budget_log_step(c.log, active, out.reward, done, extra=(stage, fraction))
    switch = c.switch
    if n_stages > 1:  # DRRL has nothing to record (a scatter into a size-0 array fails)
        sw = jnp.where(advanced, stage, n_stages)  # out of range: dropped
        switch = switch.at[sw].set(jnp.stack([log.steps, log.count]), mode="drop")
    return c.replace(weights=weights, env_state=env_state, obs=obs, log=log, transfer=transfer, switch=switch)


def _staged_update(lay: _Layout, carry: IDRRLCarry, hparams, env_params) -> IDRRLCarry:
    """``steps_per_update`` steps, then ``n_eval_episodes`` greedy episodes of the current stage's Q."""
    cfg, n_eval = lay.cfg, lay.cfg["n_eval_episodes"]
    hp = resolve_hparams(hparams)
    key, k_steps, k_eval = jax.random.split(carry.key, 3)  # as qlearning: same streams
    keys = jax.random.split(k_steps, cfg["steps_per_update"])
    carry = jax.lax.scan(lambda c, k: (_staged_step(lay, c, k, hp, env_params), None), carry, keys)[0]
    i = carry.n_evals
    eval_return = carry.eval_return
    if n_eval:
        qf = staged_linear_q(
            lay.stages, carry.weights, carry.transfer.stage, hp["reuse_shift"], cfg.get("terminal_bootstrap", False)
        )
        returns = qlearning.evaluate(qf, lay.bare, k_eval, carry.weights, env_params, n_eval, cfg["eval_max_steps"])
        eval_return = eval_return.at[i].set(returns, mode="drop")
    return carry.replace(
        key=key,
        eval_return=eval_return,
        eval_step=carry.eval_step.at[i].set(carry.log.steps, mode="drop"),
        n_evals=i + 1,
    )


def _staged_metrics(lay: _Layout, carry: IDRRLCarry) -> dict:
    # no eval keys without evaluations: results would read an empty eval as the final return
    n_eval = lay.cfg["n_eval_episodes"]
    evals = dict(eval_return=carry.eval_return, eval_step=carry.eval_step, n_evals=carry.n_evals) if n_eval else {}
    return dict(
        episode_return=carry.log.returns,
        episode_length=carry.log.lengths,
        episode_end_step=carry.log.end_step,
        n_episodes=carry.log.count,
        **evals,
        episode_stage=carry.log.extra(0, jnp.int32),
        episode_unchanged=carry.log.extra(1, carry.log.running_return.dtype),
        stage=carry.transfer.stage,
        stage_switch_step=carry.switch[..., 0],
        stage_switch_episode=carry.switch[..., 1],
        **lay.diag,
    )


def make_staged_trainer(cfg: dict, env, stages: Stages) -> Trainer:
    """Q-learning over ``stages`` with Q-value reuse and the transfer rule (one stage: DRRL)."""
    lay = _staged_layout(cfg, env, stages)
    return Trainer(
        init=functools.partial(_staged_init, lay),
        update=functools.partial(_staged_update, lay),
        metrics=functools.partial(_staged_metrics, lay),
        n_updates=lay.n_updates,
        env_steps_per_update=cfg["steps_per_update"],
    )


def resolve_static(static: dict, schema=STATIC_SCHEMA) -> dict:
    cfg = validate("static", dict(static or {}), schema)
    qlearning.resolve_static({k: cfg[k] for k in qlearning.SHARED_STATIC_SCHEMA})  # step counts divide
    return cfg


def make_trainer(static: dict, env) -> Trainer:
    """IDRRL over d = ``dims`` (default 1 ... n-1), then the full state."""
    cfg = resolve_static(static)
    bare = env.env if isinstance(env, AutoReset) else env
    fused = qlearning.resolve_backend(cfg, bare, "idrrl") == "fused"  # before the demonstrations are collected
    stages = build_stages(cfg, bare, default_dims(cfg, state_size(bare)), full=True)
    if fused:
        from jaxrl_hrc.algos.fused.trainer import make_fused_staged_trainer

        return make_fused_staged_trainer(cfg, bare, stages)
    return make_staged_trainer(cfg, bare, stages)


def summary_extra(static: dict, metrics: dict) -> dict:
    """Stage dims, switch times (mean over the seeds that switched), PCA diagnostics."""
    out = {}
    if "dim" not in static:  # IDRRL (DRRL has one stage: nothing to report)
        ep = np.asarray(metrics["stage_switch_episode"], float)
        st = np.asarray(metrics["stage_switch_step"], float)
        mean = lambda a: [float(np.mean(col[col >= 0])) if np.any(col >= 0) else None for col in a.T]
        out["stage_switch_episode_mean"] = mean(ep)
        out["stage_switch_step_mean"] = mean(st)
        out["stage_switched_fraction"] = [float(np.mean(col >= 0)) for col in ep.T]
        out["final_stage_mean"] = float(np.mean(metrics["stage"]))
    for key in ("pca_explained_variance_ratio", "pca_gtc_mean", "pca_knn_mse"):
        if key in metrics:
            out[key] = [float(v) for v in np.asarray(metrics[key])[0]]
    n = len(np.asarray(metrics["pca_explained_variance_ratio"])[0])
    out["stage_dims"] = [static["dim"]] if "dim" in static else default_dims(static, n) + [n]
    return out
