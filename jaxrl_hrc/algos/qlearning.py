"""Online ε-greedy Q-learning with a linear tile-coded Q (CMAC-QL).

Curran et al. 2016 §2.1 eqs. 1-2: Q(s, a) = Σ_i θ_a(i) φ_i(s) and
θ ← θ + α (r + γ max_a' Q(s', a') - Q(s, a)) on the active tiles of (s, a), with §5.1's
"16 tiles and a 10^n tiling" (16 tilings, 10 tiles per dimension) and García et al. §4.2's
separate value function per discrete action. The step size per tile is α / n_active
(Sutton & Barto §9.5.4), so α is the fraction of the TD error removed at s.

Choices (the papers leave them open):
- Weights are [n_features, n_actions]: the n_actions values of one tile are contiguous,
  so Q(s, ·) is n_active contiguous row reads and the update writes into rows just read.
- ε defaults to 0.1 (Curran et al. 2016 give none). Ties in argmax are broken uniformly at random,
  in the behaviour policy and in greedy evaluation, so all-zero initial weights do not
  favour action 0.
- Bootstrap only on ``terminated``; on truncation the target uses Q(info["final_obs"]).
- Options for the authors' code (Curran et al.'s C++ ``QTiles``; defaults keep the choices
  above): ``terminal_bootstrap`` (the goal transition bootstraps like any other: their
  update has no terminal case), ``initial_weight_noise`` (each weight starts with
  U[0, noise) added: their new tiles draw U[0, 0.01)), ``episode_budget`` (stop after that
  many training episodes: their runs count episodes, not steps), ``tiles_per_var``,
  ``table_layout: shared`` and ``dense_limit`` (their per-variable resolutions and their
  single hashed table of visited tiles per learner); see ``STATIC_SCHEMA``.
- Episodes run back to back through ``envs_mjx.wrappers.AutoReset``; the tile coder's
  box comes from ``env.observation_space(env.default_params())`` unless ``low``/``high``
  are set (it fixes the table shape, so it cannot depend on traced env params).

Backends (static ``backend``, ``resolve_backend``): ``xla`` is the program below, a
``lax.scan`` of ``learner_step``; ``fused`` is ``jaxrl_hrc.algos.fused.trainer``, the
same algorithm with all ``steps_per_update`` steps of an update in one Pallas kernel (Mountain
Car and the discrete-action swimmers; its own random streams, so results agree with xla's
statistically, not bit for bit); ``auto`` (default) is fused on a GPU where the kernel covers the
config, else xla, so CPU runs are unchanged.

Reusable pieces (IDRRL substitutes its own feature map and a frozen prior Q):
``td_error`` (one transition, rlax style), ``q_values``, ``td_update``, ``LinearQ``
(phi: obs -> tiles, optional prior: obs -> Q), ``learner_step`` and ``evaluate``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.approx.tile_coding import TileCoder
from jaxrl_hrc.core.episode_log import EpisodeLog, episode_log_init, episode_log_step
from jaxrl_hrc.core.schema import ConfigError, Field, traced_hparams, validate
from jaxrl_hrc.core.trainer import Trainer, train_from_trainer

STATIC_SCHEMA = {
    "total_steps": Field(int, 200_000, min=1, doc="env steps per learner"),
    "n_tilings": Field(int, 16, min=1, doc="tilings T (Curran et al. 2016 §5.1: 16)"),
    "tiles_per_dim": Field(int, 10, min=1, doc="tiles per dimension per tiling (§5.1: 10)"),
    "table_size": Field(int, 0, min=0, doc="hashed slots per tiling; 0 = dense if it fits"),
    "one_dimensional": Field(bool, False, doc="1-D tilings per state variable (García et al. §7.3)"),
    "low": Field(list, [], item_type=float, doc="tile-coder box low; [] = observation space"),
    "high": Field(list, [], item_type=float, doc="tile-coder box high; [] = observation space"),
    "initial_weight": Field(float, 0.0, doc="initial value of every weight"),
    "steps_per_update": Field(int, 5_000, min=1, doc="env steps per update = evaluation interval"),
    "n_eval_episodes": Field(int, 10, min=0, doc="greedy episodes per evaluation (0: none)"),
    "eval_max_steps": Field(int, 200, min=1, doc="step cap of an evaluation episode"),
    "max_episodes": Field(int, 4_096, min=1, doc="capacity of the training-episode log"),
    "episode_budget": Field(
        int,
        0,
        min=0,
        doc="stop learning (no update, no env step, no log) after this many training episodes; "
        "0 = run all total_steps; at most max_episodes",
    ),
    "tiles_per_var": Field(
        list,
        [],
        item_type=int,
        min=1,
        doc="tiles per state variable of the full-state tile coder; [] = tiles_per_dim on every variable",
    ),
    "table_layout": Field(
        str,
        "per_tiling",
        choices=("per_tiling", "shared"),
        doc="per_tiling: each tiling its own block (table_size slots per tiling when hashed); shared: "
        "all tilings hash into one table of table_size slots (tiles2's layout)",
    ),
    "dense_limit": Field(int, 2**22, min=1, doc="largest dense table (features); larger tables are hashed"),
    "initial_weight_noise": Field(
        float, 0.0, min=0.0, doc="add U[0, this) to every initial weight (one draw per weight)"
    ),
    "terminal_bootstrap": Field(
        bool, False, doc="bootstrap gamma max Q(s') on terminated transitions too (no terminal case)"
    ),
    "backend": Field(
        str,
        "auto",
        choices=("auto", "xla", "fused"),
        doc="qlearning's program: xla (lax.scan), fused (one Pallas kernel per update; MountainCar, "
        "discrete swimmers), auto (fused on a GPU where covered, else xla)",
    ),
}

# the keys DRRL and IDRRL share (their programs have one backend, XLA)
SHARED_STATIC_SCHEMA = {k: v for k, v in STATIC_SCHEMA.items() if k != "backend"}

HPARAM_SCHEMA = {
    "alpha": Field(float, 0.1, min=0.0, doc="learning rate α (divided by the active tiles)"),
    "gamma": Field(float, 0.99, min=0.0, max=1.0, doc="discount γ"),
    "epsilon": Field(float, 0.1, min=0.0, max=1.0, doc="exploration ε (not given in Curran et al. 2016)"),
}


# ---- one transition ------------------------------------------------------------------
def td_error(q_tm1, a_tm1, r_t, discount_t, q_t):
    """Q-learning TD error r_t + discount_t max_a q_t[a] - q_tm1[a_tm1] (rlax.q_learning).

    ``q_tm1``, ``q_t``: float[A]; ``discount_t`` = γ·(1 - terminated).
    """
    target = r_t + discount_t * jnp.max(q_t)
    return jax.lax.stop_gradient(target) - q_tm1[a_tm1]


def q_values(weights, tiles):
    """Q(s, ·) = Σ_k weights[tiles_k] (Curran et al. 2016 eq. 1): float[A] from [F, A] and int[K]."""
    return jnp.sum(weights[tiles], axis=0)


def td_update(weights, tiles, action, delta, step_size):
    """Add ``step_size * delta`` to the active tiles of ``action`` (Curran et al. 2016 eq. 2)."""
    return weights.at[tiles, action].add(jnp.asarray(step_size * delta, weights.dtype))


def random_argmax(key, q):
    """argmax of ``q`` [A], ties broken uniformly at random."""
    noise = jax.random.uniform(key, q.shape)
    return jnp.argmax(jnp.where(q == jnp.max(q), noise, -1.0)).astype(jnp.int32)


def epsilon_greedy(key, q, epsilon):
    """With probability ε a uniform action, else the greedy one (random ties)."""
    k_explore, k_random, k_tie = jax.random.split(key, 3)
    explore = jax.random.uniform(k_explore) < epsilon
    random_action = jax.random.randint(k_random, (), 0, q.shape[-1], jnp.int32)
    return jnp.where(explore, random_action, random_argmax(k_tie, q))


class LinearQ(NamedTuple):
    """Q(s, ·) = prior(s) + Σ_k weights[phi(s)_k]; only ``weights`` are learned.

    ``phi``: obs -> int32[K] active tiles; ``prior``: obs -> float[A] or None (a frozen
    Q added to the table's, e.g. Curran et al. 2016 eq. 3 Q-value reuse); ``step_size``: per-tile
    step multiplier (α is multiplied by it; 1 / K for α / n_tilings); ``terminal_bootstrap``:
    bootstrap through ``terminated`` too (static ``terminal_bootstrap``).
    """

    phi: Callable
    prior: Callable | None
    step_size: float
    terminal_bootstrap: bool = False

    def __call__(self, weights, obs):
        tiles = self.phi(obs)
        q = q_values(weights, tiles)
        if self.prior is not None:
            q = q + self.prior(obs)
        return q, tiles


class StepOut(NamedTuple):
    reward: Any
    terminated: Any
    truncated: Any
    td: Any


def discount_of(qf: LinearQ, gamma, terminated, dtype):
    """γ·(1 - terminated), or γ with ``qf.terminal_bootstrap``."""
    if qf.terminal_bootstrap:
        return jnp.asarray(gamma, dtype)
    return gamma * (1.0 - terminated.astype(dtype))


def gate(active, new, old):
    """``new`` where ``active`` (traced bool) else ``old``, leaf by leaf (small pytrees only)."""
    return jax.tree_util.tree_map(lambda n, o: jnp.where(active, n, o), new, old)


def learner_step(qf: LinearQ, env, key, weights, env_state, obs, hparams, env_params, active=None):
    """One online Q-learning step: act ε-greedily, step ``env`` (AutoReset), update.

    Returns ``(weights, env_state, next_obs, StepOut)``; ``next_obs`` is the first
    observation of a new episode when this step ended one. ``active`` (traced bool, or None
    for always): when false the step changes nothing (zero update, env state and obs kept),
    so a learner past its ``episode_budget`` stays frozen.
    """
    k_act, k_env = jax.random.split(key)
    q_tm1, tiles_tm1 = qf(weights, obs)
    action = epsilon_greedy(k_act, q_tm1, hparams["epsilon"])
    next_obs, new_state, reward, terminated, truncated, info = env.step(k_env, env_state, action, env_params)
    q_t, _ = qf(weights, info["final_obs"])  # bootstraps through truncation
    discount = discount_of(qf, hparams["gamma"], terminated, q_t.dtype)
    delta = td_error(q_tm1, action, reward.astype(q_t.dtype), discount, q_t)
    step = hparams["alpha"] * qf.step_size
    if active is not None:
        step = step * active.astype(q_t.dtype)
        next_obs, new_state = gate(active, (next_obs, new_state), (obs, env_state))
    weights = td_update(weights, tiles_tm1, action, delta, step)
    return weights, new_state, next_obs, StepOut(reward, terminated, truncated, delta)


def budget_active(log: EpisodeLog, budget: int):
    """Whether a learner with ``log`` is still within ``episode_budget`` (None: no budget)."""
    return None if budget == 0 else log.count < budget


def budget_log_step(log: EpisodeLog, active, reward, done, extra=()) -> EpisodeLog:
    """``episode_log_step`` that records nothing (no step, no episode) when ``active`` is false."""
    if active is None:
        return episode_log_step(log, reward, done, extra=extra)
    new = episode_log_step(log, reward, done & active, extra=extra)
    kept = gate(
        active, (new.running_return, new.running_length, new.steps), (log.running_return, log.running_length, log.steps)
    )
    return new.replace(running_return=kept[0], running_length=kept[1], steps=kept[2])


def initial_weights(key, shape, base, noise: float, dtype):
    """The table at init: ``base`` (scalar or [F, 1]) plus U[0, noise) per weight if ``noise`` > 0.

    Returns ``(weights, key)``; the key is split only when noise is drawn, so noise-free runs
    keep their random streams."""
    weights = jnp.broadcast_to(jnp.asarray(base, dtype), shape)
    if noise:
        key, k_noise = jax.random.split(key)
        weights = weights + jax.random.uniform(k_noise, shape, dtype, 0.0, noise)
    return weights, key


def evaluate(qf: LinearQ, env, key, weights, env_params, n_episodes: int, max_steps: int):
    """Returns float[n_episodes] of the greedy policy (random ties), ``max_steps`` cap.

    ``env`` is the bare env (no AutoReset); each episode is a fixed-length scan whose
    rewards are masked after the episode ends, episodes in parallel (vmap). The episodes run
    in ``env.for_evaluation()``, the env's form that compiles faster (same dynamics).
    """
    env = env.for_evaluation() if hasattr(env, "for_evaluation") else env

    def episode(k):
        k_reset, k_run = jax.random.split(k)
        obs, state = env.reset(k_reset, env_params)

        def body(c, k_t):
            obs, state, ret, done = c
            k_tie, k_env = jax.random.split(k_t)
            action = random_argmax(k_tie, qf(weights, obs)[0])
            obs, state, r, term, trunc, _ = env.step(k_env, state, action, env_params)
            ret = ret + jnp.where(done, 0.0, r).astype(ret.dtype)
            return (obs, state, ret, done | term | trunc), None

        init = (obs, state, jnp.zeros((), weights.dtype), jnp.zeros((), bool))
        (_, _, ret, _), _ = jax.lax.scan(body, init, jax.random.split(k_run, max_steps))
        return ret

    return jax.vmap(episode)(jax.random.split(key, n_episodes))


# ---- the Trainer ---------------------------------------------------------------------
@struct.dataclass
class QLearningCarry:
    weights: jax.Array  # [n_features, n_actions]
    env_state: Any
    obs: jax.Array
    key: jax.Array
    log: EpisodeLog
    eval_return: jax.Array  # [n_updates, n_eval_episodes]
    eval_step: jax.Array  # int32[n_updates]
    n_evals: jax.Array  # int32, evaluations written


def resolve_static(static: dict) -> dict:
    """Validated static config with defaults; checks the step counts divide."""
    cfg = validate("static", dict(static or {}), STATIC_SCHEMA)
    if cfg["episode_budget"] > cfg["max_episodes"]:
        raise ConfigError(
            f"static.episode_budget: expected at most max_episodes={cfg['max_episodes']} (the log's capacity), "
            f"got {cfg['episode_budget']}"
        )
    if cfg["table_layout"] == "shared" and not cfg["table_size"]:
        raise ConfigError("static.table_layout: 'shared' needs static.table_size > 0 (the shared table's slots)")
    if cfg["total_steps"] % cfg["steps_per_update"]:
        raise ConfigError(
            f"static.total_steps: expected a multiple of steps_per_update={cfg['steps_per_update']}, "
            f"got {cfg['total_steps']}"
        )
    return cfg


def make_tile_coder(cfg: dict, env) -> TileCoder:
    """The full-state tile coder of a resolved static config, over the env's observation box
    (or ``low``/``high``), with ``tiles_per_var`` per variable where given."""
    space = env.observation_space(env.default_params())
    low = cfg["low"] or space.low
    high = cfg["high"] or space.high
    return coder_of(cfg, low, high, cfg.get("tiles_per_var") or cfg["tiles_per_dim"])


def coder_of(cfg: dict, low, high, tiles, table_size=None) -> TileCoder:
    """A tile coder over [low, high] with ``tiles`` per dim and the config's tilings and table
    layout (``table_size``: override of ``cfg["table_size"]``, e.g. None for a dense stage)."""
    n = int(np.size(low))
    if isinstance(tiles, list | tuple) and len(tiles) != n:
        raise ConfigError(f"static.tiles_per_var: expected {n} numbers (the state size), got {len(tiles)}")
    size = cfg["table_size"] if table_size is None else table_size
    return TileCoder(
        low,
        high,
        tiles,
        cfg["n_tilings"],
        size or None,
        cfg["one_dimensional"],
        max_dense=cfg.get("dense_limit", 2**22),
        shared=cfg.get("table_layout", "per_tiling") == "shared" and bool(size),
    )


def resolve_hparams(hparams) -> dict:
    """Fill defaults for missing keys; values may be traced (not range-checked here)."""
    return traced_hparams(hparams, HPARAM_SCHEMA)


def resolve_backend(cfg: dict, env, algo: str = "qlearning") -> str:
    """ "xla" or "fused" for a resolved static config on the bare ``env``: ``auto`` is fused on a
    GPU where the kernel covers the config (``fused.trainer.unsupported``), else xla;
    ``fused`` raises ConfigError (before anything compiles) where the kernel does not cover it.
    Off a GPU ``fused`` runs the kernel in Pallas' interpreter (slow: for tests)."""
    backend = cfg.get("backend", "auto")
    if backend == "xla":
        return "xla"
    from jaxrl_hrc.algos.fused.trainer import unsupported

    reason = unsupported(cfg, env, algo)  # algo: qlearning, drrl or idrrl
    if backend == "fused":
        if reason:
            raise ConfigError(f"static.backend: fused is not available for this config: {reason}")
        return "fused"
    return "fused" if reason is None and jax.default_backend() == "gpu" else "xla"


def make_trainer(static: dict, env) -> Trainer:
    """Tile-coded Q-learning as a Trainer: one update = ``steps_per_update`` env steps
    followed by ``n_eval_episodes`` greedy evaluation episodes (``backend``: see
    ``resolve_backend``; the fused Trainer is ``fused.trainer``)."""
    cfg = resolve_static(static)
    bare = env.env if isinstance(env, AutoReset) else env
    if resolve_backend(cfg, bare) == "fused":
        from jaxrl_hrc.algos.fused.trainer import make_fused_trainer

        return make_fused_trainer(cfg, bare)
    train_env = AutoReset(bare)
    coder = make_tile_coder(cfg, bare)
    qf = LinearQ(coder.active_tiles, None, 1.0 / coder.n_active, cfg["terminal_bootstrap"])
    n_actions = bare.action_space(bare.default_params()).n
    budget = cfg["episode_budget"]
    n_updates = cfg["total_steps"] // cfg["steps_per_update"]
    n_eval = cfg["n_eval_episodes"]

    def init(key, hparams, env_params):
        dtype = jnp.zeros(()).dtype
        k_reset, key = jax.random.split(key)
        obs, env_state = train_env.reset(k_reset, env_params)
        shape = (coder.n_features, n_actions)
        weights, key = initial_weights(key, shape, cfg["initial_weight"], cfg["initial_weight_noise"], dtype)
        return QLearningCarry(
            weights=weights,
            env_state=env_state,
            obs=obs,
            key=key,
            log=episode_log_init(cfg["max_episodes"], dtype),
            eval_return=jnp.zeros((n_updates, n_eval), dtype),
            eval_step=jnp.zeros((n_updates,), jnp.int32),
            n_evals=jnp.zeros((), jnp.int32),
        )

    def update(carry, hparams, env_params):
        hp = resolve_hparams(hparams)
        key, k_steps, k_eval = jax.random.split(carry.key, 3)

        def body(c, k):
            weights, env_state, obs, log = c
            active = budget_active(log, budget)
            weights, env_state, obs, out = learner_step(
                qf, train_env, k, weights, env_state, obs, hp, env_params, active
            )
            log = budget_log_step(log, active, out.reward, out.terminated | out.truncated)
            return (weights, env_state, obs, log), None

        c0 = (carry.weights, carry.env_state, carry.obs, carry.log)
        keys = jax.random.split(k_steps, cfg["steps_per_update"])
        (weights, env_state, obs, log), _ = jax.lax.scan(body, c0, keys)
        i = carry.n_evals
        eval_return = carry.eval_return
        if n_eval:
            returns = evaluate(qf, bare, k_eval, weights, env_params, n_eval, cfg["eval_max_steps"])
            eval_return = eval_return.at[i].set(returns, mode="drop")
        return carry.replace(
            weights=weights,
            env_state=env_state,
            obs=obs,
            key=key,
            log=log,
            eval_return=eval_return,
            eval_step=carry.eval_step.at[i].set(log.steps, mode="drop"),
            n_evals=i + 1,
        )

    def metrics(carry):
        return {
            "episode_return": carry.log.returns,
            "episode_length": carry.log.lengths,
            "episode_end_step": carry.log.end_step,
            "n_episodes": carry.log.count,
            "eval_return": carry.eval_return,
            "eval_step": carry.eval_step,
            "n_evals": carry.n_evals,
        }

    return Trainer(
        init=init, update=update, metrics=metrics, n_updates=n_updates, env_steps_per_update=cfg["steps_per_update"]
    )


def make_train(static: dict, env):
    """``train(key, hparams, env_params) -> (carry, metrics)`` (``jaxrl_hrc.core.trainer``)."""
    return train_from_trainer(make_trainer(static, env))
