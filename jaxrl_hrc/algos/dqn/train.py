"""DQN as a ``Trainer`` (Mnih et al. 2015), with Double DQN (van Hasselt et al. 2016) as an option.

One update = ``train_freq`` vector steps of ``num_envs`` envs under an epsilon-greedy policy,
each transition written to the replay buffer in the carry, then one Adam step on a
``batch_size`` minibatch once ``learning_starts`` env steps are done; the target network is
copied from the online one every ``target_update_interval`` env steps. Epsilon falls
linearly from ``eps_start`` to ``eps_end`` over the first ``exploration_fraction`` of
``total_steps`` env steps.

Defaults follow the S-RL Toolbox's DQN (``rl_baselines/rl_algorithm/deepq.py``, which calls
OpenAI baselines' ``deepq.learn``): lr 1e-4, gamma 0.99, buffer 1,000 transitions, batch 32,
train_freq 4, learning_starts 500, target update every 500 steps, exploration over 10% of
the run to 0.01, Huber loss, each gradient tensor clipped to norm 10, Double DQN on (baselines'
default), dueling heads for pixels. ``normalize_obs`` gives the toolbox's running observation
normalisation (``createEnvs`` wraps every env but raw pixels in ``VecNormalize(norm_obs=True)``):
the statistics of the observations the envs return are updated every vector step, the agent acts
on and the replay stores the observations normalised as they were then; "auto" turns it on for
vector observations and off for images; off by default, so other users keep raw inputs. Not
reproduced: the toolbox's default prioritized replay (here uniform).
Everything numeric is in ``hparams`` (traced), so ``jit(vmap(train))`` sweeps seeds and hparams.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import optax
from flax import struct

from envs_mjx import spaces
from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos.dqn.buffer import Replay, replay_add, replay_init, replay_sample
from jaxrl_hrc.algos.dqn.losses import dqn_loss
from jaxrl_hrc.algos.dqn.networks import TORSOS, QNetConfig, QNetwork, resolve_torso
from jaxrl_hrc.algos.ppo.episodes import vec_log_init, vec_log_step
from jaxrl_hrc.algos.ppo.normalize import ObsNorm, normalize, obs_norm_init, obs_norm_update
from jaxrl_hrc.core.episode_log import EpisodeLog
from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.core.trainer import Trainer, train_from_trainer

STATIC_SCHEMA = {
    "total_steps": Field(int, 1_000_000, min=1, doc="env steps per learner (the study: 1e6)"),
    "num_envs": Field(int, 1, min=1, doc="parallel envs per learner (the toolbox: 1)"),
    "buffer_size": Field(int, 1_000, min=1, doc="replay capacity in transitions (the toolbox: 1e3)"),
    "batch_size": Field(int, 32, min=1, doc="transitions per gradient step"),
    "train_freq": Field(int, 4, min=1, doc="vector env steps per gradient step"),
    "learning_starts": Field(int, 500, min=0, doc="env steps before the first gradient step"),
    "target_update_interval": Field(int, 500, min=1, doc="env steps between target-network copies"),
    "double": Field(bool, True, doc="Double DQN targets (select online, evaluate target)"),
    "dueling": Field(str, "auto", choices=("auto", "on", "off"), doc="dueling head; auto: on for the conv torso"),
    "torso": Field(str, "auto", choices=TORSOS, doc="auto: conv for image obs [H, W, C], MLP for vectors"),
    "hidden": Field(list, [], item_type=int, doc="dense layers after the torso; []: [256] (conv), [64, 64] (MLP)"),
    "max_episodes": Field(int, 10_000, min=1, doc="episode-log capacity"),
    "normalize_obs": Field(
        str, "off", choices=("off", "on", "auto"), doc="running obs normalisation; auto: vectors only"
    ),
}
HPARAM_SCHEMA = {
    "lr": Field(float, 1e-4, min=0.0),
    "gamma": Field(float, 0.99, min=0.0, max=1.0),
    "eps_start": Field(float, 1.0, min=0.0, max=1.0),
    "eps_end": Field(float, 0.01, min=0.0, max=1.0),
    "exploration_fraction": Field(float, 0.1, min=1e-9, max=1.0, doc="share of total_steps over which eps anneals"),
    "max_grad_norm": Field(float, 10.0, min=0.0, doc="each gradient tensor clipped to this L2 norm"),
}


@struct.dataclass
class DQNCarry:
    online: dict  # Q-network params
    target: dict  # target-network params
    opt_state: object
    replay: Replay
    env_state: object  # [N] batched
    obs: jax.Array  # [N, *obs_shape], normalised with normalize_obs
    key: jax.Array
    steps: jax.Array  # int32, env steps so far (all envs)
    log: EpisodeLog
    stats: dict  # last gradient step's loss and mean |TD|
    obs_norm: ObsNorm  # running observation statistics (unused without normalize_obs)


@dataclass(frozen=True, eq=False)
class _Layout:
    s: dict
    env: AutoReset
    config: QNetConfig
    steps_per_update: int
    n_updates: int
    normalize: bool  # normalize_obs resolved ("auto": vector observations)


def net_config(static: dict, env) -> QNetConfig:
    """The ``QNetConfig`` ``make_trainer(static, env)`` builds (for ``q_values``)."""
    s = validate("static", static, STATIC_SCHEMA)
    params = env.default_params()
    act, obs = env.action_space(params), env.observation_space(params)
    if not isinstance(act, spaces.Discrete):
        raise ConfigError(f"env: DQN needs a Discrete action space, got {act!r}")
    shape = tuple(int(d) for d in obs.shape)
    try:
        torso = resolve_torso(s["torso"], shape)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    hidden = tuple(s["hidden"]) or ((256,) if torso == "conv" else (64, 64))
    dueling = s["dueling"] == "on" or (s["dueling"] == "auto" and torso == "conv")
    return QNetConfig(shape, int(act.n), torso, hidden, dueling)


def q_values(config: QNetConfig):
    """``apply(params, obs [..., *obs_shape]) -> Q [..., n_actions]`` (with ``normalize_obs``,
    ``obs`` normalised by the carry's ``obs_norm``: ``ppo.normalize.normalize``)."""
    return QNetwork(config).apply


def _layout(static: dict, env) -> _Layout:
    s = validate("static", static, STATIC_SCHEMA)
    config = net_config(s, env)
    if s["buffer_size"] < s["num_envs"]:
        raise ConfigError(f"static.buffer_size: must be >= num_envs={s['num_envs']}, got {s['buffer_size']}")
    per_update = s["train_freq"] * s["num_envs"]
    if s["total_steps"] < per_update:
        raise ConfigError(f"static.total_steps: must be >= train_freq*num_envs={per_update}, got {s['total_steps']}")
    norm = s["normalize_obs"] == "on" or (s["normalize_obs"] == "auto" and config.torso == "mlp")
    if norm and len(config.obs_shape) != 1:
        raise ConfigError(f"static.normalize_obs: needs vector observations, got shape {config.obs_shape}")
    return _Layout(s, AutoReset(env), config, per_update, s["total_steps"] // per_update, norm)


def _observe(lay: _Layout, norm: ObsNorm, obs, *others):
    """With ``normalize_obs``: ``obs`` [N, d] merged into the statistics (as ``VecNormalize``
    does with what the envs return), then it and ``others`` normalised; else all unchanged."""
    if not lay.normalize:
        return norm, obs, *others
    norm = obs_norm_update(norm, obs)
    return norm, *(normalize(norm, x).astype(jnp.float32) for x in (obs, *others))


def _optimizer(max_grad_norm):
    # baselines' deepq clips each gradient tensor to norm 10 (tf.clip_by_norm), not the global norm
    def clip(updates, state, params=None):
        scale = lambda g: g * jnp.minimum(1.0, max_grad_norm / jnp.maximum(jnp.linalg.norm(g.ravel()), 1e-12))
        return jax.tree_util.tree_map(scale, updates), state

    per_tensor = optax.GradientTransformation(lambda p: optax.EmptyState(), clip)
    return optax.chain(per_tensor, optax.scale_by_adam(eps=1e-8))


def _init(lay: _Layout, key, hparams, env_params) -> DQNCarry:
    n = lay.s["num_envs"]
    key, k_net, k_reset = jax.random.split(key, 3)
    obs, env_state = jax.vmap(lay.env.reset, in_axes=(0, None))(jax.random.split(k_reset, n), env_params)
    obs_norm, obs = _observe(lay, obs_norm_init(lay.config.obs_shape[-1] if lay.normalize else 1), obs)
    online = QNetwork(lay.config).init(k_net, obs[0])
    example = {
        "obs": obs[0],
        "action": jnp.zeros((), jnp.int32),
        "reward": jnp.zeros((), jnp.float32),
        "next_obs": obs[0],
        "terminated": jnp.zeros((), bool),
    }
    zero = jnp.zeros((), jnp.float32)
    return DQNCarry(
        online=online,
        target=online,
        opt_state=_optimizer(hparams["max_grad_norm"]).init(online),
        replay=replay_init(lay.s["buffer_size"], example),
        env_state=env_state,
        obs=obs,
        key=key,
        steps=jnp.zeros((), jnp.int32),
        log=vec_log_init(lay.s["max_episodes"], n),
        stats={"loss": zero, "td_abs": zero},
        obs_norm=obs_norm,
    )


def epsilon(steps, hparams, total_steps: int):
    """Linear epsilon: ``eps_start`` at step 0 to ``eps_end`` at ``exploration_fraction * total_steps``."""
    frac = jnp.minimum(1.0, steps / (hparams["exploration_fraction"] * total_steps))
    return hparams["eps_start"] + frac * (hparams["eps_end"] - hparams["eps_start"])


def _act_and_store(lay: _Layout, carry: DQNCarry, hparams, env_params) -> DQNCarry:
    """One vector step under epsilon-greedy; the transitions go to the replay buffer."""
    n, n_actions = lay.s["num_envs"], lay.config.n_actions
    key, k_explore, k_rand, k_step = jax.random.split(carry.key, 4)
    q = q_values(lay.config)(carry.online, carry.obs)
    explore = jax.random.uniform(k_explore, (n,)) < epsilon(carry.steps, hparams, lay.s["total_steps"])
    action = jnp.where(explore, jax.random.randint(k_rand, (n,), 0, n_actions), jnp.argmax(q, -1)).astype(jnp.int32)
    v_step = jax.vmap(lay.env.step, in_axes=(0, 0, 0, None))
    obs, env_state, reward, term, trunc, info = v_step(jax.random.split(k_step, n), carry.env_state, action, env_params)
    obs_norm, obs, final_obs = _observe(lay, carry.obs_norm, obs, info["final_obs"])
    transitions = {
        "obs": carry.obs,
        "action": action,
        "reward": reward,
        "next_obs": final_obs,
        "terminated": term,
    }
    return carry.replace(
        replay=replay_add(carry.replay, transitions),
        env_state=env_state,
        obs=obs,
        key=key,
        steps=carry.steps + n,
        log=vec_log_step(carry.log, reward, term | trunc),
        obs_norm=obs_norm,
    )


def _learn(lay: _Layout, carry: DQNCarry, hparams) -> DQNCarry:
    """One Adam step on a uniform minibatch from the replay buffer."""
    key, k_sample = jax.random.split(carry.key)
    batch = replay_sample(carry.replay, k_sample, lay.s["batch_size"])
    apply = q_values(lay.config)
    loss_fn = functools.partial(dqn_loss, apply=apply, batch=batch, gamma=hparams["gamma"], double=lay.s["double"])
    (loss, td_abs), grads = jax.value_and_grad(lambda p: loss_fn(p, carry.target), has_aux=True)(carry.online)
    updates, opt_state = _optimizer(hparams["max_grad_norm"]).update(grads, carry.opt_state, carry.online)
    online = jax.tree_util.tree_map(lambda w, u: w - hparams["lr"] * u, carry.online, updates)
    return carry.replace(online=online, opt_state=opt_state, key=key, stats={"loss": loss, "td_abs": td_abs})


def _update(lay: _Layout, carry: DQNCarry, hparams, env_params) -> DQNCarry:
    before = carry.steps
    carry = jax.lax.fori_loop(0, lay.s["train_freq"], lambda _, c: _act_and_store(lay, c, hparams, env_params), carry)
    carry = jax.lax.cond(carry.steps >= lay.s["learning_starts"], lambda c: _learn(lay, c, hparams), lambda c: c, carry)
    interval = lay.s["target_update_interval"]
    copy = (carry.steps // interval) > (before // interval)
    target = jax.tree_util.tree_map(lambda o, t: jnp.where(copy, o, t), carry.online, carry.target)
    return carry.replace(target=target)


def _metrics(lay: _Layout, carry: DQNCarry) -> dict:
    log = carry.log
    return {
        "episode_return": log.returns,
        "episode_length": log.lengths,
        "episode_end_step": log.end_step,
        "n_episodes": log.count,
    }


def make_trainer(static: dict, env) -> Trainer:
    """DQN ``Trainer`` for ``env`` (an ``envs_mjx`` env with Discrete actions; AutoReset is added here)."""
    lay = _layout(static, env)
    return Trainer(
        functools.partial(_init, lay),
        functools.partial(_update, lay),
        functools.partial(_metrics, lay),
        n_updates=lay.n_updates,
        env_steps_per_update=lay.steps_per_update,
    )


def make_train(static: dict, env):
    """``train(key, hparams, env_params) -> (carry, metrics)`` (``jaxrl_hrc.core.trainer``)."""
    return train_from_trainer(make_trainer(static, env))


def default_hparams() -> dict:
    """The HPARAM_SCHEMA defaults as a dict of floats."""
    return validate("hparams", {}, HPARAM_SCHEMA)
