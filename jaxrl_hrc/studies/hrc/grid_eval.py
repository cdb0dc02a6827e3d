"""Evaluate policies with the PD collaborator over the P × D grid (Haslum 2019 §5.1).

§5.1: every trained policy plays with PD collaborators at 10 × 10 (P, D) cells,
P ∈ linspace(0.1, 1.25), D ∈ linspace(0.1, 1.1) (ends included), v = 1.0, 10 trials per
cell from 10 start positions that are the same in every cell. Here all policies × cells ×
trials are one vmapped, jitted fixed-length ``lax.scan`` of ``max_steps`` steps; rewards
stop counting at the first ``terminated`` (ball on the railing).

The episode keys follow ``scripts/ball_table_pd_baseline.py`` exactly (trial keys
``split(PRNGKey(seed), trials)``, reset with the trial key, step keys
``split(key, max_steps)``), so a zero-action policy reproduces that script's PD-alone grid
(tested) and every policy sees the PD-alone baseline's start positions. The ball's start
depends only on the key, not on P, D (BallTable.reset_env), hence "same starts per cell".

Policies act deterministically (the Gaussian mean) by default, a choice: the thesis does
not say, and a greedy policy makes the per-cell comparison with PD alone free of action
noise. ``deterministic=False`` samples the Gaussian instead, as baselines' ``model.step``
(the thesis's PPO code base) does; the action key of a step is ``fold_in(step key, 1)``,
so the env's own step keys, hence the start positions and the collaborator, are the same
in both modes. Measured on the 1M-step CPU suite's policies (regimes ``one`` and ``all``,
5 seeds, 2 trials per cell; ``scripts/hrc_eval_modes.py``,
``docs/results/raw/hrc_eval_modes_dof{2,5}_1m.json``): grid means greedy 236.9 / 327.4,
sampled 238.0 / 328.0 at 2 DOF; greedy 244.9 / 368.7, sampled 242.4 / 368.8 at 5 DOF
(s.e. 7-18), so the choice does not move these results.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from jaxrl_hrc.algos.ppo import act

ALONE = (0.0, 0.0)  # P = D = 0: the human holds still (see regimes), the "robot alone" cell


def grid_values(n_p: int = 10, n_d: int = 10):
    """The §5.1 grid: P ∈ linspace(0.1, 1.25, n_p), D ∈ linspace(0.1, 1.1, n_d)."""
    return np.linspace(0.1, 1.25, n_p), np.linspace(0.1, 1.1, n_d)


def grid_cells(p_values, d_values, extra=()):
    """Cells [C, 2] of (P, D): the cartesian grid, P slowest ([P][D] order), then ``extra``."""
    p, d = np.meshgrid(np.asarray(p_values, np.float64), np.asarray(d_values, np.float64), indexing="ij")
    cells = np.stack([p.ravel(), d.ravel()], -1)
    return np.concatenate([cells, np.asarray(extra, np.float64).reshape(-1, 2)]) if len(extra) else cells


def start_keys(trials: int, seed: int = 0):
    """The ``trials`` episode keys shared by every cell (and by the PD-alone baseline)."""
    return jax.random.split(jax.random.PRNGKey(seed), trials)


def episode_return(env, prm, act_fn, policy, key, max_steps: int):
    """Return of one ``max_steps``-step episode of ``policy`` from ``env.reset(key, prm)``
    (rewards count until the first ``terminated``).

    ``act_fn(policy, obs) -> action``, or ``act_fn(policy, obs, key)`` when
    ``act_fn.needs_key`` is set (a sampled action, keyed ``fold_in(step key, 1)``).
    """
    needs_key = getattr(act_fn, "needs_key", False)
    obs, state = env.reset(key, prm)

    def body(carry, k):
        obs, state, ret, alive = carry
        a = act_fn(policy, obs, jax.random.fold_in(k, 1)) if needs_key else act_fn(policy, obs)
        obs, state, r, term, _, _ = env.step(k, state, a, prm)
        ret = ret + jnp.where(alive, r, 0.0)
        return (obs, state, ret, alive & ~term), None

    init = (obs, state, jnp.zeros((), obs.dtype), jnp.ones((), bool))
    (_, _, ret, _), _ = jax.lax.scan(body, init, jax.random.split(key, max_steps))
    return ret


def make_cell_returns(env, params, act_fn):
    """``fn(policies, cells [C, 2], v, keys [T, 2]) -> returns [B, C, T]``, jit-ready.

    ``policies``: a pytree with leading axis B, ``act_fn`` as in ``episode_return``.
    ``params``: the env params (P/D/v ranges are overwritten per cell). ``v``: one goal
    speed (rad/s) for every cell, or one per cell [C].
    """

    def episode(policy, p, d, v, key):
        prm = params.replace(P_lo=p, P_hi=p, D_lo=d, D_hi=d, v_lo=v, v_hi=v)
        return episode_return(env, prm, act_fn, policy, key, params.max_steps)

    def fn(policies, cells, v, keys):
        dtype = jnp.zeros(()).dtype
        cells = jnp.asarray(cells, dtype)
        v = jnp.broadcast_to(jnp.asarray(v, dtype), cells.shape[:1])
        over_keys = jax.vmap(episode, (None, None, None, None, 0))
        over_cells = jax.vmap(over_keys, (None, 0, 0, 0, None))
        return jax.vmap(over_cells, (0, None, None, None, None))(policies, cells[:, 0], cells[:, 1], v, keys)

    return fn


def policy_act(policy, obs):
    """Greedy action of one PPO ``PolicyParams`` (``act`` samples too, then picks the mean,
    so it needs a key; a constant one changes nothing)."""
    return act(policy, obs, jax.random.PRNGKey(0), True)


def sampled_act(policy, obs, key):
    """A sampled action of one PPO ``PolicyParams`` (clipped to the action space)."""
    return act(policy, obs, key, False)


sampled_act.needs_key = True


def zero_act(env, params):
    """``act_fn`` of a robot holding still (the PD-alone baseline); its policy is ignored."""
    n = env.action_space(params).shape[0]
    return lambda policy, obs: jnp.zeros((n,), obs.dtype)


def evaluate_cells(
    env, params, policies, cells, v: float, trials: int, seed: int = 0, act_fn=None, deterministic: bool = True
):
    """Returns [B, C, T] (numpy) of ``policies`` at ``cells`` in one jit; see ``make_cell_returns``
    (``v``: a float or one per cell). ``act_fn`` defaults to the policies' mean action (``deterministic``) or a sample."""
    act_fn = act_fn or (policy_act if deterministic else sampled_act)
    fn = jax.jit(make_cell_returns(env, params, act_fn))
    return np.asarray(fn(policies, cells, v, start_keys(trials, seed)))


def pd_alone(env, params, cells, v, trials: int, seed: int = 0):
    """PD human alone (robot still) at ``cells``: returns [C, T]."""
    dummy = jnp.zeros((1,))
    return evaluate_cells(env, params, dummy, cells, v, trials, seed, zero_act(env, params))[0]
