"""RL on the frozen representations, the ground truth and the raw pixels (Ren et al. 2021 §3.3).

One compiled program per (algorithm, observation shape): ``jit(vmap(train))`` over the batch
of learners, B = representations x seeds. Representations of one architecture (the five
datasets of Table 5) share one program, their encoder weights traced in the env params.
The figure of Tables 3-5 is the mean reward of each learner's last ``final_episodes``
recorded episodes, then mean and standard error over seeds.
"""

from __future__ import annotations

import math
import time

import jax
import numpy as np

from jaxrl_hrc.algos import get_algorithm
from jaxrl_hrc.core.schema import validate
from jaxrl_hrc.core.trainer import train_from_trainer
from jaxrl_hrc.srl.obs_wrappers import EncodedParams, FlatPixels, FrozenEncoder
from jaxrl_hrc.studies.srl.config import SRLStudyConfig
from jaxrl_hrc.studies.srl.data import make_env


def _static(cfg: SRLStudyConfig, algo: str, max_steps: int) -> dict:
    module = get_algorithm(algo)
    static = {**cfg.rl[algo]["static"], "total_steps": cfg.rl["total_steps"]}
    n_envs = static.get("num_envs", 1)
    if "max_episodes" in module.STATIC_SCHEMA:  # room for every episode, so the last ones are kept
        static["max_episodes"] = cfg.rl["total_steps"] // max_steps + n_envs + 1
    if "n_eval_episodes" in module.STATIC_SCHEMA:
        static["n_eval_episodes"] = 0
    return static


def _stack(trees):
    return jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *trees)


def train_batch(algo: str, env, static: dict, hparams: dict, keys, env_params_batch) -> tuple[dict, dict]:
    """Episode metrics (host arrays, leading axis B) of B learners trained in one program, and
    its timing: ``compile_s``, ``run_s``, ``env_steps_per_s`` (all learners together)."""
    module = get_algorithm(algo)
    trainer = module.make_trainer(static, env)
    train = train_from_trainer(trainer)
    hp = {**validate("hparams", {}, module.HPARAM_SCHEMA), **hparams}
    t0 = time.perf_counter()
    run = jax.jit(jax.vmap(lambda k, p: train(k, hp, p)[1])).lower(keys, env_params_batch).compile()
    t1 = time.perf_counter()
    metrics = jax.device_get(run(keys, env_params_batch))
    t2 = time.perf_counter()
    steps = trainer.n_updates * trainer.env_steps_per_update * len(keys)
    timing = {
        "compile_s": round(t1 - t0, 2),
        "run_s": round(t2 - t1, 2),
        "env_steps_per_s": round(steps / (t2 - t1), 1),
    }
    return metrics, timing


CURVE_BINS = 20


def learning_curve(returns, end_steps, n: int, total_steps: int, bins: int = CURVE_BINS):
    """Mean episode return per bin of ``total_steps / bins`` env steps (by the step each episode
    ended), NaN where no episode ended: one learner's curve of Figs. 5-9."""
    idx = np.minimum((np.asarray(end_steps[:n], np.float64) * bins / total_steps).astype(int), bins - 1)
    sums = np.bincount(idx, weights=returns[:n], minlength=bins)
    counts = np.bincount(idx, minlength=bins)
    return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)


def final_figures(metrics: dict, final_episodes: int, total_steps: int | None = None) -> dict:
    """Per learner: mean of its last ``final_episodes`` recorded episodes, of all (auc), and
    (with ``total_steps``) its learning curve."""
    returns = np.asarray(metrics["episode_return"], np.float64)
    count = np.minimum(np.asarray(metrics["n_episodes"]), returns.shape[1])
    final, auc, curves = [], [], []
    for b, (r, n) in enumerate(zip(returns, count)):
        n = int(n)
        final.append(float(r[max(0, n - final_episodes) : n].mean()) if n else math.nan)
        auc.append(float(r[:n].mean()) if n else math.nan)
        if total_steps:
            curves.append(learning_curve(r, np.asarray(metrics["episode_end_step"])[b], n, total_steps))
    out = {"final": np.asarray(final), "auc": np.asarray(auc), "n_episodes": count}
    if total_steps:
        out["curve"] = np.asarray(curves)
    return out


def _keys(cfg: SRLStudyConfig, n_repr: int):
    seeds = np.arange(cfg.rl["seed_offset"], cfg.rl["seed_offset"] + cfg.rl["seeds"])
    keys = np.stack([np.asarray(jax.random.PRNGKey(int(s))) for s in seeds])
    return np.tile(keys, (n_repr, 1))  # batch element b: representation b // S, seed b % S


def run_learned(cfg: SRLStudyConfig, task: str, algo: str, net, srl_per_value: list) -> tuple[list, dict]:
    """RL on each representation of one architecture ``net``: ``srl_per_value[v]`` lists the
    SRL seeds' ``SRLParams`` of value v; RL seed s uses SRL seed s mod (number of SRL seeds).
    Returns per value a ``final_figures`` dict over RL seeds, and the program's timing."""
    env, params = make_env(task, cfg.image_size)
    s = cfg.rl["seeds"]
    shared = len(srl_per_value) == 1 and len(srl_per_value[0]) == 1  # one encoder: a constant of the program
    wrapped = FrozenEncoder(env, net, srl_per_value[0][0], traced=not shared)
    if shared:
        batch = _stack([params] * s)
    else:
        batch = _stack([EncodedParams(params, srls[i % len(srls)]) for srls in srl_per_value for i in range(s)])
    static = _static(cfg, algo, int(params.max_steps))
    m, timing = train_batch(algo, wrapped, static, cfg.rl[algo]["hparams"], _keys(cfg, len(srl_per_value)), batch)
    fig = final_figures(m, cfg.rl["final_episodes"], cfg.rl["total_steps"])
    return [{k: v[i * s : (i + 1) * s] for k, v in fig.items()} for i in range(len(srl_per_value))], timing


def run_baseline(cfg: SRLStudyConfig, task: str, algo: str, kind: str) -> tuple[dict, float]:
    """RL on the ground-truth state (``kind="ground_truth"``) or the raw pixels (``"pixels"``)."""
    if kind == "ground_truth":
        env, params = make_env(task, cfg.image_size, "state")
    else:  # DQN's conv torso takes the image; PPO's MLP the flattened image
        env, params = make_env(task, cfg.image_size)
        env = env if algo == "dqn" else FlatPixels(env)
    s = cfg.rl["seeds"]
    batch = _stack([params] * s)
    static = _static(cfg, algo, int(params.max_steps))
    m, timing = train_batch(algo, env, static, cfg.rl[algo]["hparams"], _keys(cfg, 1), batch)
    return final_figures(m, cfg.rl["final_episodes"], cfg.rl["total_steps"]), timing
