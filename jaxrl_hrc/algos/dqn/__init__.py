"""DQN with a replay buffer in the jitted state, a target network, epsilon-greedy annealing,
Double DQN and dueling heads as options; a conv torso for pixels and an MLP for vectors.

``make_trainer(static, env)`` / ``make_train(static, env)`` follow ``jaxrl_hrc.core.trainer``;
``q_values(net_config(static, env))(carry.online, obs)`` gives a trained net's Q-values.
"""

from jaxrl_hrc.algos.dqn.losses import dqn_loss, td_error
from jaxrl_hrc.algos.dqn.train import (
    HPARAM_SCHEMA,
    STATIC_SCHEMA,
    DQNCarry,
    default_hparams,
    epsilon,
    make_train,
    make_trainer,
    net_config,
    q_values,
)

__all__ = [
    "HPARAM_SCHEMA",
    "STATIC_SCHEMA",
    "DQNCarry",
    "default_hparams",
    "dqn_loss",
    "epsilon",
    "make_train",
    "make_trainer",
    "net_config",
    "q_values",
    "td_error",
]
