"""Clipped-surrogate PPO in flax/optax (Haslum 2019 §2.3.5, §4.2.4, §4.2.6).

``make_trainer(static, env)`` / ``make_train(static, env)`` follow ``jaxrl_hrc.core.trainer``;
``act`` / ``evaluate`` / ``save_policy`` / ``load_policy`` export trained policies
(``policy_from_carry(carry, net_config(static, env))`` extracts one from a final carry;
``snapshot_policies`` the ones kept every ``snapshot_every`` updates, taken at ``snapshot_steps``).
"""

from jaxrl_hrc.algos.ppo.policy import PolicyParams, act, evaluate, evaluate_fn, load_policy, save_policy
from jaxrl_hrc.algos.ppo.snapshots import snapshot_steps
from jaxrl_hrc.algos.ppo.train import (
    HPARAM_SCHEMA,
    STATIC_SCHEMA,
    PPOCarry,
    default_hparams,
    make_train,
    make_trainer,
    net_config,
    policy_from_carry,
    snapshot_policies,
)

__all__ = [
    "HPARAM_SCHEMA",
    "STATIC_SCHEMA",
    "PPOCarry",
    "PolicyParams",
    "act",
    "default_hparams",
    "evaluate",
    "evaluate_fn",
    "load_policy",
    "make_train",
    "make_trainer",
    "net_config",
    "policy_from_carry",
    "save_policy",
    "snapshot_policies",
    "snapshot_steps",
]
