"""Evaluation during training with the training partner from standard starts (Haslum 2019 Figs. 5.2, 5.4).

Fig. 5.4's caption: the policy "is trained with a PD collaborator with P = 1.0, D = 0.2 and
v = 1.0 and evaluated over the same parameters as well as a standardized start position";
Figs. 5.2, 5.7, 5.10, 5.11, 5.16 and 5.18 are the same plot for the other regimes. Here each
learner's policy snapshots (``ppo`` ``snapshot_every``; slot 0 the initial policy) play
episodes with the learner's own training env params (its regime's P, D, v ranges) from a
fixed set of start keys: the same keys at every snapshot and for every learner, so the curve
moves only with the policy. Under a range regime the start key also draws P, D and v from
that range (``BallTable.reset_env``), so each standard start comes with one fixed partner.
The thesis shows one start; ``curve_starts`` keys (default 10, the grid's starts) average
out some of the oscillation it mentions. Policies act greedily (the Gaussian mean), as on
the grid. Everything is one vmapped, jitted program: learners x snapshots x starts.
"""

from __future__ import annotations

import jax
import numpy as np

from jaxrl_hrc.studies.hrc.grid_eval import episode_return, policy_act, start_keys


def make_curve_returns(env, max_steps: int, act_fn=policy_act):
    """``fn(snapshots, env_params, keys [T]) -> returns [B, K, T]``, jit-ready.

    ``snapshots``: policies with leading axes [B, K]; ``env_params``: env params with a
    leading [B] (learner b's training params).
    """

    def episode(policy, prm, key):
        return episode_return(env, prm, act_fn, policy, key, max_steps)

    over_keys = jax.vmap(episode, (None, None, 0))
    over_snaps = jax.vmap(over_keys, (0, None, None))
    return jax.vmap(over_snaps, (0, 0, None))


def curve_returns(env, env_params, snapshots, starts: int, seed: int = 0):
    """Returns [B, K, starts] (numpy) of every learner's snapshots with its training params."""
    max_steps = int(np.asarray(jax.tree_util.tree_leaves(env_params.max_steps)[0]).ravel()[0])
    fn = jax.jit(make_curve_returns(env, max_steps))
    return np.asarray(fn(snapshots, env_params, start_keys(starts, seed)))


def curve_figures(returns, steps) -> dict:
    """``returns`` [S, K, T] of one regime's seeds -> per-point mean and s.e. over seeds.

    ``mean``/``sem`` [K] (seed mean of each seed's mean over starts), ``seed_curves`` [S, K],
    ``steps`` [K]; ``auc`` per seed [S]: the mean over the points after the initial one
    (the curve's height over training, as one reads Fig. 5.4's ranking of DOFs).
    """
    r = np.asarray(returns, np.float64).mean(-1)  # [S, K]
    s = r.shape[0]
    sem = r.std(0, ddof=1) / np.sqrt(s) if s > 1 else np.zeros(r.shape[1])
    auc = r[:, 1:].mean(1) if r.shape[1] > 1 else r[:, 0]
    return {"steps": list(map(int, steps)), "mean": r.mean(0), "sem": sem, "seed_curves": r, "auc": auc}
