"""The DQN and Double DQN TD errors for one transition (rlax style), and the batched loss.

``td_error(q_tm1, a_tm1, r_t, discount_t, q_t_value, q_t_selector)``: the target is
``r_t + discount_t * q_t_value[argmax q_t_selector]``. DQN (Mnih et al. 2015) selects and
evaluates with the target network (``q_t_selector = q_t_value``); Double DQN (van Hasselt
et al. 2016) selects with the online network and evaluates with the target network.
``discount_t`` is ``gamma * (1 - terminated)``: truncation still bootstraps.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax


def td_error(q_tm1, a_tm1, r_t, discount_t, q_t_value, q_t_selector):
    """Scalar TD error of one transition; ``q_*`` are [n_actions], the rest scalars."""
    target = r_t + discount_t * q_t_value[jnp.argmax(q_t_selector)]
    return jax.lax.stop_gradient(target) - q_tm1[a_tm1]


def dqn_loss(online, target_params, apply, batch, gamma, double: bool):
    """Mean Huber loss (delta 1, as baselines' deepq) over a batch of transitions; also the mean |TD|."""
    q_tm1 = apply(online, batch["obs"])
    q_t_value = apply(target_params, batch["next_obs"])
    q_t_selector = apply(online, batch["next_obs"]) if double else q_t_value
    discount = gamma * (1.0 - batch["terminated"].astype(q_tm1.dtype))
    td = jax.vmap(td_error)(
        q_tm1, batch["action"], batch["reward"].astype(q_tm1.dtype), discount, q_t_value, q_t_selector
    )
    return jnp.mean(optax.huber_loss(td, delta=1.0)), jnp.mean(jnp.abs(td))
