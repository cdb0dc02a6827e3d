"""The study's datasets: a random policy's, or a PPO policy's after 1e3 ... 1e6 steps (§5.4).

The behaviour PPO trains once per task on the ground-truth state (``obs="state"``) and is
read off at each requested step count (rounded down to whole updates, at least one; the
exact count is reported). Each dataset is collected by ``jaxrl_hrc.srl.dataset.collect``.
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

import envs_mjx
from jaxrl_hrc.algos import ppo
from jaxrl_hrc.core.trainer import run_updates
from jaxrl_hrc.srl.dataset import collect, ppo_policy, random_policy
from jaxrl_hrc.srl.train import valid_transitions
from jaxrl_hrc.studies.srl.config import TASKS, SRLStudyConfig


def make_env(task: str, image_size: int, obs: str = "pixels"):
    return envs_mjx.make(task, image_size=image_size, obs=obs)


def behaviour_policies(cfg: SRLStudyConfig, task: str, names: list[str], key) -> tuple[dict, dict]:
    """PPO policies after each sampling's step count: (name -> PolicyParams, name -> steps)."""
    env, params = make_env(task, cfg.image_size, "state")
    sec = cfg.dataset["ppo"]
    wanted = {n: cfg.dataset["ppo_steps"][n] for n in names}
    batch = sec["static"].get("num_envs", 8) * sec["static"].get("num_steps", 256)
    updates = {n: max(1, s // batch) for n, s in wanted.items()}
    static = {**sec["static"], "total_steps": max(updates.values()) * batch, "n_eval_episodes": 0}
    trainer = ppo.make_trainer(static, env)
    hp = {**ppo.default_hparams(), **sec["hparams"]}
    config = ppo.net_config(static, env)
    advance = jax.jit(lambda c, n: run_updates(trainer, c, hp, params, n), static_argnums=1)
    carry = jax.jit(trainer.init)(key, hp, params)
    done, policies = 0, {}
    for name in sorted(updates, key=updates.get):
        if updates[name] > done:
            carry = advance(carry, updates[name] - done)
            done = updates[name]
        policies[name] = ppo.policy_from_carry(carry, config)
    return policies, {n: updates[n] * batch for n in names}


def build_datasets(cfg: SRLStudyConfig, task: str, samplings: list[str], say) -> tuple[dict, dict]:
    """name -> dataset (numpy arrays plus ``index``), and facts about them (steps, timings)."""
    env, params = make_env(task, cfg.image_size)
    n_actions = int(env.action_space(params).n)
    ds = cfg.dataset
    n_steps = -(-ds["n_samples"] // ds["n_envs"])
    key = jax.random.fold_in(jax.random.PRNGKey(ds["seed"]), TASKS.index(task))
    info, trained = {}, {}
    ppo_names = [s for s in samplings if s != "random"]
    if ppo_names:
        t0 = time.perf_counter()
        trained, steps = behaviour_policies(cfg, task, ppo_names, jax.random.fold_in(key, 1))
        info["behaviour_ppo_steps"] = steps
        info["behaviour_ppo_s"] = round(time.perf_counter() - t0, 2)
        say(f"{task}: behaviour PPO to {max(steps.values())} steps in {info['behaviour_ppo_s']} s")
    # one compiled collector for every PPO policy (their weights are arguments), one for random
    with_ppo = jax.jit(lambda k, pol: collect(env, params, ppo_policy(pol), k, ds["n_envs"], n_steps))
    with_random = jax.jit(lambda k: collect(env, params, random_policy(n_actions), k, ds["n_envs"], n_steps))
    out = {}
    for i, name in enumerate(samplings):
        t0 = time.perf_counter()
        k = jax.random.fold_in(key, 100 + i)
        data = jax.device_get(with_random(k) if name == "random" else with_ppo(k, trained[name]))
        data = {k: np.asarray(v)[: ds["n_samples"]] for k, v in data.items()}
        data["index"] = valid_transitions(data["episode_start"])
        out[name] = data
        info[f"collect_{name}_s"] = round(time.perf_counter() - t0, 2)
        info[f"{name}_mean_reward"] = float(np.mean(data["reward"]))
    say(f"{task}: datasets {', '.join(samplings)} of {ds['n_samples']} images each")
    return out, info


def device_dataset(data: dict) -> dict:
    """The arrays SRL training reads, on the device."""
    return {k: jnp.asarray(data[k]) for k in ("obs", "action", "reward", "index")}
