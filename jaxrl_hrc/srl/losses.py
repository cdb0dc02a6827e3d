"""The SRL objectives of Ren et al. 2021 §2.2-2.3 and §5.5, as pure functions of arrays.

Each takes a minibatch of B transitions (t, t+1) and returns a scalar. Where the paper
gives no formula we follow the S-RL Toolbox (Raffin et al. 2018, ``srl_zoo/losses``):

- reconstruction: mean squared error per pixel, summed over o_t and o_t+1 (both frames are
  encoded and decoded, as the toolbox does);
- VAE: that reconstruction plus the Kingma & Welling KL term of both frames, averaged over
  the batch and scaled by ``beta``;
- forward: mean squared error between the predicted and the encoded next state;
- inverse: cross-entropy of the taken action given (s_t, s_t+1);
- reward: cross-entropy of the reward class (r_t+1 > 0, the toolbox maps -1 to 0);
- robotic priors (Jonschkowski & Brock 2014): temporal coherence, causality, proportionality
  and repeatability over pairs (i, j), i < j, of the minibatch (the toolbox's pair rules:
  same action for proportionality and repeatability; same action and different next reward
  for causality). A minibatch without such pairs contributes 0 for that term (the toolbox
  instead resamples pairs from other minibatches);
- l1: sum of |w|; l2: the mean over weight tensors of their Euclidean norm (the toolbox's
  ``l1Loss`` / ``l2Loss``), both over kernels only (biases and BatchNorm are not weights).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def mse(pred, target):
    """Mean of (pred - target)^2 over every element."""
    return jnp.mean((pred - target) ** 2)


def kl_standard_normal(mu, logvar):
    """KL(N(mu, exp(logvar)) || N(0, I)) summed over dimensions, mean over the batch [B, d]."""
    return jnp.mean(-0.5 * jnp.sum(1.0 + logvar - mu**2 - jnp.exp(logvar), axis=-1))


def cross_entropy(logits, labels):
    """Mean categorical cross-entropy of integer ``labels`` [B] under ``logits`` [B, K]."""
    logp = jax.nn.log_softmax(logits, axis=-1)
    return -jnp.mean(jnp.take_along_axis(logp, labels[:, None].astype(jnp.int32), axis=-1)[:, 0])


def reward_class(reward):
    """The toolbox's reward label: 1 for a positive reward, else 0 (-1 and 0 share a class)."""
    return (reward > 0).astype(jnp.int32)


def _pair_mean(values, mask):
    """Mean of ``values`` [B, B] over ``mask`` [B, B]; 0 when no pair qualifies."""
    n = jnp.sum(mask)
    return jnp.where(n > 0, jnp.sum(jnp.where(mask, values, 0.0)) / jnp.maximum(n, 1), 0.0)


def robotic_priors(s, s_next, action, next_reward) -> dict:
    """The four priors for states ``s``, ``s_next`` [B, d], actions [B], rewards r_t+1 [B].

    Returns ``{"temporal_coherence", "causality", "proportionality", "repeatability"}``.
    """
    b = s.shape[0]
    upper = jnp.arange(b)[:, None] < jnp.arange(b)[None, :]
    same_action = upper & (action[:, None] == action[None, :])
    dissimilar = same_action & (next_reward[:, None] != next_reward[None, :])
    delta = s_next - s
    delta_norm = jnp.sqrt(jnp.sum(delta**2, -1) + 1e-12)
    state_d2 = jnp.sum((s[:, None] - s[None, :]) ** 2, -1)
    similarity = jnp.exp(-state_d2)
    delta_d2 = jnp.sum((delta[:, None] - delta[None, :]) ** 2, -1)
    return {
        "temporal_coherence": jnp.mean(jnp.sum(delta**2, -1)),
        "causality": _pair_mean(similarity, dissimilar),
        "proportionality": _pair_mean((delta_norm[:, None] - delta_norm[None, :]) ** 2, same_action),
        "repeatability": _pair_mean(similarity * delta_d2, same_action),
    }


def _kernels(params):
    """The weight tensors (leaves named ``kernel``) of a flax params tree."""
    flat = jax.tree_util.tree_flatten_with_path(params)[0]
    return [leaf for path, leaf in flat if getattr(path[-1], "key", None) == "kernel"]


def l1_penalty(params):
    """Sum of |w| over every kernel."""
    return sum(jnp.sum(jnp.abs(w)) for w in _kernels(params))


def l2_penalty(params):
    """Mean over kernels of ||w||_2 (the toolbox's l2Loss)."""
    ks = _kernels(params)
    return sum(jnp.sqrt(jnp.sum(w**2)) for w in ks) / max(len(ks), 1)
