"""PPO as a ``Trainer``: one update = one rollout of ``num_envs x num_steps`` env steps
plus ``num_epochs`` passes of ``num_minibatches`` minibatch SGD steps (Haslum 2019 §4.2.4).

Defaults follow OpenAI baselines ppo2's MuJoCo settings, which the thesis adapted:
lr 3e-4 annealed linearly to 0 (constant within an update), gamma 0.99, lambda 0.95,
clip 0.2, 10 epochs, 32 minibatches of a 2,048-step rollout, ent_coef 0, vf_coef 0.5,
max_grad_norm 0.5, Adam eps 1e-5, 1M steps, one Adam over both networks with one global
gradient-norm clip. Our default rollout is 8 envs x 256 steps (= 2,048) rather than
baselines' 1 x 2,048: same batch and minibatches, more parallelism.

Baselines' run script wraps Gym's MuJoCo envs in ``VecNormalize`` (observations and
rewards). Observations are normalised by default here (``normalize_obs``); rewards only with
``normalize_reward`` (off by default so other envs' results keep their return units; the
ball-table configs turn it on). With it, the learner's rewards, hence values and the
clipped value loss's ``clip_eps``, are in units of the running std of the discounted
return, as in baselines; the episode log keeps the raw rewards (baselines' ``Monitor``).
Every difference from ppo2 is listed in docs/guide/ppo.md.

Observation statistics are frozen during an update (rollout, GAE and SGD all see the
same normalisation, so the first epoch's ratio is exactly 1) and then merged with the
rollout's raw observations. Everything numeric comes from ``hparams`` / ``env_params``
(traced), so ``jit(vmap(train))`` covers seeds x hparams x env params.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import optax
from flax import struct

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos.ppo import networks as nets
from jaxrl_hrc.algos.ppo.episodes import vec_log_init, vec_log_step
from jaxrl_hrc.algos.ppo.gae import gae
from jaxrl_hrc.algos.ppo.loss import ppo_loss
from jaxrl_hrc.algos.ppo.normalize import (
    ObsNorm,
    RetNorm,
    normalize,
    obs_norm_init,
    obs_norm_update,
    ret_norm_init,
    ret_norm_step,
)
from jaxrl_hrc.algos.ppo.policy import PolicyParams, evaluate
from jaxrl_hrc.algos.ppo.snapshots import n_snapshots, snapshots_init, snapshots_record
from jaxrl_hrc.core.episode_log import EpisodeLog
from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.core.trainer import Trainer, train_from_trainer

STATIC_SCHEMA = {
    "total_steps": Field(int, 1_000_000, min=1, doc="env steps per learner (baselines: 1M)"),
    "num_envs": Field(int, 8, min=1, doc="parallel envs per learner"),
    "num_steps": Field(int, 256, min=1, doc="rollout steps per env per update"),
    "num_epochs": Field(int, 10, min=1, doc="SGD passes over each rollout"),
    "num_minibatches": Field(int, 32, min=1, doc="minibatches per epoch; must divide num_envs*num_steps"),
    "hidden": Field(list, [64, 64, 64], min=1, item_type=int, doc="hidden sizes of both MLPs (§4.2.6)"),
    "normalize_obs": Field(bool, True, doc="running mean/std observation normalisation"),
    "normalize_reward": Field(bool, False, doc="rewards / running std of the discounted return (VecNormalize)"),
    "snapshot_every": Field(int, 0, min=0, doc="keep the policy every this many updates for evaluation; 0: none"),
    "anneal_lr": Field(bool, True, doc="lr decays linearly to 0 over the run"),
    "clip_value_loss": Field(bool, True, doc="baselines' clipped value loss"),
    "normalize_advantage": Field(bool, True, doc="per-minibatch advantage normalisation"),
    "max_episodes": Field(int, 10_000, min=1, doc="episode-log capacity"),
    "n_eval_episodes": Field(int, 10, min=0, doc="greedy episodes evaluated by metrics(); 0: none"),
}
HPARAM_SCHEMA = {
    "lr": Field(float, 3e-4, min=0.0),
    "gamma": Field(float, 0.99, min=0.0, max=1.0),
    "gae_lambda": Field(float, 0.95, min=0.0, max=1.0),
    "clip_eps": Field(float, 0.2, min=0.0),
    "ent_coef": Field(float, 0.0, min=0.0),
    "vf_coef": Field(float, 0.5, min=0.0),
    "max_grad_norm": Field(float, 0.5, min=0.0),
}
ADAM_EPS = 1e-5


@struct.dataclass
class PPOCarry:
    params: dict  # {"policy", "value"}
    opt_state: object
    obs_norm: ObsNorm
    ret_norm: RetNorm  # reward scaling state (updated only with normalize_reward)
    snapshots: object  # None, or {"net", "obs_norm"} with a leading [K] (snapshots.py)
    env_state: object  # [N] batched
    obs: jax.Array  # [N, obs_dim] raw
    key: jax.Array
    update_idx: jax.Array  # int32
    log: EpisodeLog
    env_params: object  # kept so metrics(carry) can evaluate
    stats: dict  # last update's mean loss diagnostics


def _optimizer(max_grad_norm):
    # lr is applied by hand so annealing and the traced lr need no optimizer state
    return optax.chain(optax.clip_by_global_norm(max_grad_norm), optax.scale_by_adam(eps=ADAM_EPS))


@dataclass(frozen=True, eq=False)
class _Layout:
    """What ``make_trainer`` fixes when it builds the trainer (static, not traced)."""

    s: dict  # the validated static config
    raw_env: object  # the env as given (evaluation runs it without AutoReset)
    env: AutoReset  # the env the rollouts step
    config: nets.NetConfig
    batch: int  # env steps per rollout: num_envs * num_steps
    n_updates: int
    n_snapshots: int  # policy snapshots kept (0: none)


_STAT_KEYS = ("pg_loss", "v_loss", "entropy", "approx_kl", "clip_frac")


def _layout(static: dict, env) -> _Layout:
    s = validate("static", static, STATIC_SCHEMA)
    n_envs, n_steps, n_mb = s["num_envs"], s["num_steps"], s["num_minibatches"]
    batch = n_envs * n_steps
    if batch % n_mb:
        raise ConfigError(f"static.num_minibatches: must divide num_envs*num_steps={batch}, got {n_mb}")
    if s["total_steps"] < batch:
        raise ConfigError(f"static.total_steps: must be >= num_envs*num_steps={batch}, got {s['total_steps']}")
    n_updates = s["total_steps"] // batch
    k = n_snapshots(s["snapshot_every"], n_updates)
    return _Layout(s, env, AutoReset(env), net_config(s, env), batch, n_updates, k)


def _norm_obs(lay: _Layout, norm, obs):
    return normalize(norm, obs) if lay.s["normalize_obs"] else obs


def _init(lay: _Layout, key, hparams, env_params) -> PPOCarry:
    n_envs = lay.s["num_envs"]
    key, k_net, k_reset = jax.random.split(key, 3)
    params = nets.init_networks(k_net, lay.config)
    obs, env_state = jax.vmap(lay.env.reset, in_axes=(0, None))(jax.random.split(k_reset, n_envs), env_params)
    dtype = jnp.zeros(()).dtype
    norm = obs_norm_init(lay.config.obs_dim)
    return PPOCarry(
        params=params,
        opt_state=_optimizer(hparams["max_grad_norm"]).init(params),
        obs_norm=norm,
        ret_norm=ret_norm_init(n_envs),
        snapshots=snapshots_init(params["policy"], norm, lay.n_snapshots),
        env_state=env_state,
        obs=obs,
        key=key,
        update_idx=jnp.zeros((), jnp.int32),
        log=vec_log_init(lay.s["max_episodes"], n_envs),
        env_params=env_params,
        stats={k: jnp.zeros((), dtype) for k in _STAT_KEYS},
    )


def _rollout(lay: _Layout, carry: PPOCarry, env_params, gamma):
    """``num_steps`` steps of the ``num_envs`` envs under the current policy and frozen
    observation statistics; returns the advanced carry and the trajectory [T, N, ...]
    (``reward``: scaled with ``normalize_reward``, whose statistics move every step)."""
    config, n_envs = lay.config, lay.s["num_envs"]
    params, norm = carry.params, carry.obs_norm
    v_step = jax.vmap(lay.env.step, in_axes=(0, 0, 0, None))

    def step(c, _):
        env_state, obs, key, log, rn = c
        key, k_act, k_step = jax.random.split(key, 3)
        x = _norm_obs(lay, norm, obs)
        dist = nets.policy_apply(config, params["policy"], x)
        a = nets.sample(config, dist, k_act)
        value = nets.value_apply(config, params["value"], x)
        keys = jax.random.split(k_step, n_envs)
        obs2, env_state, r, term, trunc, info = v_step(keys, env_state, nets.to_env_action(config, a), env_params)
        done = term | trunc
        log = vec_log_step(log, r, done)
        reward = r.astype(value.dtype)
        if lay.s["normalize_reward"]:
            rn, reward = ret_norm_step(rn, reward, done, gamma)
        tr = {
            "raw_obs": obs,
            "obs": x,
            "action": a,
            "logp": nets.log_prob(config, dist, a),
            "value": value,
            "reward": reward,
            "terminated": term,
            "done": done,
            "final_obs": info["final_obs"],
        }
        return (env_state, obs2, key, log, rn), tr

    init = (carry.env_state, carry.obs, carry.key, carry.log, carry.ret_norm)
    (env_state, obs, key, log, rn), traj = jax.lax.scan(step, init, None, length=lay.s["num_steps"])
    return carry.replace(env_state=env_state, obs=obs, key=key, log=log, ret_norm=rn), traj


def _sgd_data(lay: _Layout, carry: PPOCarry, traj, hparams) -> dict:
    """The rollout as one flat batch [num_envs * num_steps, ...] with GAE advantages and returns."""
    p, norm = carry.params, carry.obs_norm
    next_v = nets.value_apply(lay.config, p["value"], _norm_obs(lay, norm, traj["final_obs"]))
    adv = gae(
        traj["reward"],
        traj["value"],
        next_v,
        traj["terminated"],
        traj["done"],
        hparams["gamma"],
        hparams["gae_lambda"],
    )
    data = {k: traj[k] for k in ("obs", "action", "logp", "value")}
    data.update(adv=adv, ret=adv + traj["value"])
    return jax.tree_util.tree_map(lambda x: x.reshape((lay.batch,) + x.shape[2:]), data)


def _sgd_epochs(lay: _Layout, carry: PPOCarry, data: dict, hparams):
    """``num_epochs`` passes of ``num_minibatches`` Adam steps over ``data`` (lr annealed per
    update); returns ``(params, opt_state, per-step loss stats, key)``."""
    s, batch, n_mb = lay.s, lay.batch, lay.s["num_minibatches"]
    frac = 1.0 - carry.update_idx.astype(data["adv"].dtype) / lay.n_updates if s["anneal_lr"] else 1.0
    lr = hparams["lr"] * frac
    tx = _optimizer(hparams["max_grad_norm"])
    grad_fn = jax.grad(ppo_loss, has_aux=True)

    def sgd_step(c, mb):
        params, opt_state = c
        grads, st = grad_fn(params, mb, hparams, lay.config, s["clip_value_loss"], s["normalize_advantage"])
        upd, opt_state = tx.update(grads, opt_state, params)
        params = jax.tree_util.tree_map(lambda w, u: w - lr * u, params, upd)
        return (params, opt_state), st

    def epoch(c, k):
        perm = jax.random.permutation(k, batch)
        mbs = jax.tree_util.tree_map(lambda x: x[perm].reshape((n_mb, batch // n_mb) + x.shape[1:]), data)
        return jax.lax.scan(sgd_step, c, mbs)

    key, k_perm = jax.random.split(carry.key)
    c0 = (carry.params, carry.opt_state)
    (params, opt_state), st = jax.lax.scan(epoch, c0, jax.random.split(k_perm, s["num_epochs"]))
    return params, opt_state, st, key


def _update(lay: _Layout, carry: PPOCarry, hparams, env_params) -> PPOCarry:
    carry, traj = _rollout(lay, carry, env_params, hparams["gamma"])
    data = _sgd_data(lay, carry, traj, hparams)
    params, opt_state, st, key = _sgd_epochs(lay, carry, data, hparams)
    norm = carry.obs_norm
    if lay.s["normalize_obs"]:
        norm = obs_norm_update(norm, traj["raw_obs"].reshape(lay.batch, -1))
    done = carry.update_idx + 1
    snaps = snapshots_record(carry.snapshots, params["policy"], norm, done, max(lay.s["snapshot_every"], 1))
    return carry.replace(
        params=params,
        opt_state=opt_state,
        obs_norm=norm,
        snapshots=snaps,
        key=key,
        update_idx=done,
        stats={k: jnp.mean(v) for k, v in st.items()},
    )


def _metrics(lay: _Layout, carry: PPOCarry) -> dict:
    log, n_eval = carry.log, lay.s["n_eval_episodes"]
    out = {
        "episode_return": log.returns,
        "episode_length": log.lengths,
        "episode_end_step": log.end_step,
        "n_episodes": log.count,
    }
    if n_eval:
        key = jax.random.fold_in(carry.key, 0x5EED)
        policy = policy_from_carry(carry, lay.config)
        ret = evaluate(lay.raw_env, carry.env_params, policy, None, key, n_eval, True)
        out.update(eval_return=ret[None], eval_step=log.steps[None], n_evals=jnp.ones((), jnp.int32))
    return out


def make_trainer(static: dict, env) -> Trainer:
    """PPO ``Trainer`` for ``env`` (an ``envs_mjx`` env; AutoReset is added here)."""
    lay = _layout(static, env)
    return Trainer(
        functools.partial(_init, lay),
        functools.partial(_update, lay),
        functools.partial(_metrics, lay),
        n_updates=lay.n_updates,
        env_steps_per_update=lay.batch,
    )


def policy_from_carry(carry: PPOCarry, config: nets.NetConfig) -> PolicyParams:
    """The trained policy (network + observation statistics) of a PPO carry."""
    return PolicyParams(net=carry.params["policy"], obs_norm=carry.obs_norm, config=config)


def snapshot_policies(carry: PPOCarry, config: nets.NetConfig) -> PolicyParams:
    """The policies kept during training (leading axes: the carry's batch, then [K])."""
    if carry.snapshots is None:
        raise ValueError("static.snapshot_every: 0 kept no policy snapshots; set it > 0")
    return PolicyParams(net=carry.snapshots["net"], obs_norm=carry.snapshots["obs_norm"], config=config)


def net_config(static: dict, env) -> nets.NetConfig:
    """The ``NetConfig`` ``make_trainer(static, env)`` builds (for ``policy_from_carry``)."""
    s = validate("static", static, STATIC_SCHEMA)
    return nets.NetConfig.for_env(env, env.default_params(), s["hidden"], s["normalize_obs"])


def make_train(static: dict, env):
    """``train(key, hparams, env_params) -> (carry, metrics)`` (``jaxrl_hrc.core.trainer``)."""
    return train_from_trainer(make_trainer(static, env))


def default_hparams() -> dict:
    """The HPARAM_SCHEMA defaults as a dict of floats."""
    return validate("hparams", {}, HPARAM_SCHEMA)
