"""Pixel datasets for SRL, collected in one jitted program (Ren et al. 2021 §5, §5.4).

``collect(env, env_params, act_fn, key, n_envs, n_steps)`` runs ``n_envs`` auto-reset copies
of a pixel env for ``n_steps`` steps and returns fixed-size arrays, env-major (each env's
steps contiguous, so transitions t -> t+1 never cross envs)::

    obs            uint8 [N, H, W, C]   the observation o_t the action was taken in
    action         int32 [N]            a_t
    reward         float32 [N]          r_t+1, received after a_t
    episode_start  bool [N]             o_t is the first frame of an episode
    ground_truth   float32 [N, k]       env.ground_truth of o_t's state

with N = n_envs * n_steps. ``act_fn(ground_truth [k], key) -> action`` is the behaviour
policy: ``random_policy(n_actions)`` (§5: "collected from a random policy") or a PPO policy
trained on the ground-truth state (§5.4's "pre-trained PPO policy after 1e3 ... 1e6 steps";
the paper does not say what that PPO observed; we train it on the ground truth, which is what
``obs="state"`` gives, and let it sample its actions, so a converged policy still moves).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import ppo


def random_policy(n_actions: int):
    """Uniform random discrete actions."""
    return lambda gt, key: jax.random.randint(key, (), 0, n_actions, jnp.int32)


def ppo_policy(policy: ppo.PolicyParams):
    """Sampled actions of a PPO policy that observes the ground-truth state."""
    return lambda gt, key: ppo.act(policy, gt, key, False).astype(jnp.int32)


def collect(env, env_params, act_fn, key, n_envs: int, n_steps: int) -> dict:
    """The dataset dict above (see the module docstring)."""
    auto = AutoReset(env)
    k_reset, k_run = jax.random.split(key)
    obs, state = jax.vmap(auto.reset, in_axes=(0, None))(jax.random.split(k_reset, n_envs), env_params)
    start = jnp.ones((n_envs,), bool)

    def step(carry, k):
        obs, state, start = carry
        k_act, k_env = jax.random.split(k)
        gt = jax.vmap(env.ground_truth)(state)
        a = jax.vmap(act_fn)(gt, jax.random.split(k_act, n_envs))
        obs2, state2, r, term, trunc, _ = jax.vmap(auto.step, in_axes=(0, 0, 0, None))(
            jax.random.split(k_env, n_envs), state, a, env_params
        )
        rec = {"obs": obs, "action": a, "reward": r.astype(jnp.float32), "episode_start": start, "ground_truth": gt}
        return (obs2, state2, term | trunc), rec

    _, traj = jax.lax.scan(step, (obs, state, start), jax.random.split(k_run, n_steps))
    # [T, E, ...] -> [E * T, ...]: each env's trajectory contiguous
    return jax.tree_util.tree_map(lambda x: jnp.swapaxes(x, 0, 1).reshape((n_envs * n_steps, *x.shape[2:])), traj)
