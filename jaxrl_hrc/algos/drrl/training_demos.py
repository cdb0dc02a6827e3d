"""Demonstrations from the demonstrators' own training episodes (``demos.source: training``).

Curran et al. 2016 §5.1 define good and bad policies "by the reward they received during
learning", and their code keeps the states of the Q-learning baseline's ε-greedy training
episodes as it learns: an episode of at least 100 states is kept as good when its return is
above −300, as bad when it lies in (−1000, −500) (Mountain Car; swimmers: above 300 / below
100), until 50,000 states are held (``MountainCarExperiment::end_epoch``,
``SwimmersExperiment``). This module does the same in one jitted scan per learner:

- ``n_learners`` Q-learners (``qlearning.learner_step``, the demonstrators' tile coder and
  hparams, ε = 0.1 by default) each train for ``train_steps`` steps;
- every step writes its state into a buffer row ``committed + t`` (``t``: step within the
  episode); when the episode ends it is committed (``committed += length``) if it
  qualifies and fewer than ``n_states`` rows are committed, else the next episode
  overwrites its rows. A kept episode is whole, so a learner may hold up to one episode more
  than ``n_states``;
- the host concatenates the learners' committed rows (learner 0 first, each in training
  order) and keeps the first ``n_states`` (the authors' IDRRL reads the first ``amount`` rows).

Qualifying (``criterion``): ``length`` as the rollout kinds (good: goal within
``good_max_length`` steps; bad: goal within ``bad_length``); ``return``: good if the return is
> ``good_min_return``, bad if ``bad_return[0]`` < return < ``bad_return[1]``. Either way the
episode needs ``min_length`` states.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import qlearning


def qualifies(spec: dict, length, ret, reached):
    """Whether a finished episode (``length`` steps, return ``ret``, ``reached`` the goal) counts."""
    ok = length >= spec["min_length"]
    good = spec["kind"] == "good"
    if spec["criterion"] == "return":
        lo, hi = spec["bad_return"]
        return ok & (ret > spec["good_min_return"] if good else (ret > lo) & (ret < hi))
    if good:
        return ok & reached & (length <= spec["good_max_length"])
    lo, hi = spec["bad_length"]
    return ok & reached & (length >= lo) & (length <= hi)


def make_recorder(env, spec: dict, q_cfg: dict, params):
    """Jittable ``record(key) -> (rows [L, C, n], episode [L, C], committed [L])``: ``L`` learners
    trained with their training states recorded (module docstring) on env ``params``;
    ``C`` = n_states + the env's episode cap."""
    bare = env.env if isinstance(env, AutoReset) else env
    auto = AutoReset(bare)
    n_actions = bare.action_space(params).n
    coder = qlearning.make_tile_coder(q_cfg, bare)
    qf = qlearning.LinearQ(coder.active_tiles, None, 1.0 / coder.n_active, q_cfg["terminal_bootstrap"])
    hp = qlearning.resolve_hparams(spec["q_hparams"])
    cap = spec["n_states"] + int(params.max_steps)
    n_obs = int(bare.observation_space(params).shape[0])

    def one(key):
        dtype = jnp.zeros(()).dtype
        k_reset, k_w, k_run = jax.random.split(key, 3)
        obs, state = auto.reset(k_reset, params)
        shape = (coder.n_features, n_actions)
        weights, _ = qlearning.initial_weights(
            k_w, shape, q_cfg["initial_weight"], q_cfg["initial_weight_noise"], dtype
        )
        zero = jnp.zeros((), jnp.int32)
        init = (
            weights,
            state,
            obs,
            jnp.zeros((cap, n_obs), dtype),
            jnp.zeros((cap,), jnp.int32),
            zero,
            zero,
            zero,
            jnp.zeros((), dtype),
        )

        def body(c, k):
            weights, state, obs, rows, ep_of, committed, t, episode, ret = c
            idx = committed + t
            rows = rows.at[idx].set(obs, mode="drop")
            ep_of = ep_of.at[idx].set(episode, mode="drop")
            weights, state, nxt, out = qlearning.learner_step(qf, auto, k, weights, state, obs, hp, params)
            ret = ret + out.reward.astype(dtype)
            done = out.terminated | out.truncated
            keep = done & qualifies(spec, t + 1, ret, out.terminated) & (committed < spec["n_states"])
            committed = committed + jnp.where(keep, t + 1, 0)
            t = jnp.where(done, 0, t + 1)
            episode = episode + done.astype(jnp.int32)
            ret = jnp.where(done, 0.0, ret).astype(dtype)
            return (weights, state, nxt, rows, ep_of, committed, t, episode, ret), None

        c, _ = jax.lax.scan(body, init, jax.random.split(k_run, spec["train_steps"]))
        return c[3], c[4], c[5]

    return lambda key: jax.vmap(one)(jax.random.split(key, spec["n_learners"]))


def collect_training(env, spec: dict, q_cfg: dict, params):
    """``(states [N, n], episode_length [N], episode_id [N], qualifying)`` of the training-episode
    demonstrations (host side); raises RuntimeError if fewer than ``n_states`` qualified."""
    rows, ep_of, committed = (
        np.asarray(x) for x in jax.jit(make_recorder(env, spec, q_cfg, params))(jax.random.PRNGKey(spec["seed"]))
    )
    n, parts = spec["n_states"], []
    for learner, k in enumerate(committed):
        ids = ep_of[learner, :k].astype(np.int64) + learner * (spec["train_steps"] + 1)
        parts.append((rows[learner, :k], ids))
    have = int(committed.sum())
    if have < n:
        raise RuntimeError(
            f"demos: only {have} of {n} {spec['kind']} training-episode states qualified in "
            f"{spec['n_learners']} learners x {spec['train_steps']} steps; raise train_steps or n_learners"
        )
    all_ids = np.concatenate([p[1] for p in parts])
    uniq, counts = np.unique(all_ids, return_counts=True)  # committed episodes are whole
    length_of = dict(zip(uniq.tolist(), counts.tolist()))
    ids = all_ids[:n]
    lengths = np.asarray([length_of[i] for i in ids.tolist()], np.int64)
    return np.concatenate([p[0] for p in parts])[:n], lengths, ids, have
