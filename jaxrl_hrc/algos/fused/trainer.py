"""The fused backend of the tile-coded learners as ``Trainer``s (``static.backend: fused``).

``qlearning.make_trainer`` returns ``make_fused_trainer``'s Trainer, and ``drrl``/``idrrl``'s
``make_trainer`` return ``make_fused_staged_trainer``'s, when the config's ``backend`` is
``fused``, or ``auto`` on a GPU, and the kernel covers the config (``fused.coverage``). The
sweep engine sees only the Trainer protocol (``jaxrl_hrc.core.trainer``): one learner per
Trainer, vmapped over the batch; chunks, checkpoints, resume, NaN flags, evaluations and the
results tables are those of ``backend: xla``, with the same metric names and shapes.

One ``update`` is one launch of ``steps_per_update`` env steps (``fused.launch``: a Pallas
kernel, whose step writes each finished episode into a per-learner log of ``max_episodes``
rows, and for IDRRL the stage switches), followed by ``n_eval_episodes`` greedy episodes run
by ``qlearning.evaluate`` on the kernel's table outside the kernel (the XLA backend's
evaluation, same table layout; IDRRL's through ``idrrl.staged_linear_q`` of the current stage).

Why Pallas (Triton) and not a CUDA kernel behind the XLA FFI: the step is written once in JAX
(``fused.program.block_step``) and the same code is the kernel body and, with array gathers,
the plain-JAX reference the tests compare the kernel with in interpret mode on a CPU; an FFI
kernel would need a second implementation of the envs, the tile coder, the projection and the
RNG in CUDA, a build step (nvcc, a matching CUDA toolkit) on every GPU host, and its equality
with the reference could only be tested on a GPU. The cost: Triton's tensor shapes must be
powers of two (actions are padded, tilings must be a power of two) and each scalar state
variable is its own [block] vector.

Random numbers: the counter-based hash of ``fused.spec.hash_uniform`` replaces threefry, so a
fused run is not bit-identical to an XLA run of the same config (the learning curves agree
statistically: ``tests/algos/test_qlearning_fused_trainer.py``, ``tests/algos/test_fused_staged.py``);
``impl="reference"`` is the same Trainer with the kernel replaced by plain JAX.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from jaxrl_hrc.algos.fused.coverage import table_reason, unsupported
from jaxrl_hrc.algos.fused.envs import env_dict, lanes_for, vector_of
from jaxrl_hrc.algos.fused.launch import FusedState, make_launch
from jaxrl_hrc.algos.fused.program import N_RULE, Lanes, Program, Stage, stage_rows
from jaxrl_hrc.core.episode_log import EpisodeLog
from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.core.trainer import Trainer

BACKENDS = ("auto", "xla", "fused")


@struct.dataclass
class FusedLearnerCarry:
    """One learner's state: the kernel's (leading axis 1), its logs (``Program.n_logs`` arrays),
    the evaluation key and the evaluations."""

    fused: FusedState
    logs: tuple
    key: jax.Array
    eval_return: jax.Array  # [n_updates, n_eval_episodes]
    eval_step: jax.Array  # int32[n_updates]
    n_evals: jax.Array  # int32
    budget: int = struct.field(pytree_node=False, default=0)  # episode_budget (0: none)

    @property
    def steps(self):
        """Env steps the learner took: the launches' steps, or where it stopped at its budget
        (the end step of its last episode), as the XLA log's ``steps``."""
        steps = self.fused.counter.astype(jnp.int32)
        if not self.budget:
            return steps
        frozen = self.fused.lanes.n_episodes[..., 0] >= self.budget
        return jnp.where(frozen, self.logs[2][..., self.budget - 1], steps)

    @property
    def weights(self):  # [n_features, n_actions], as the XLA carries' weights
        return self.fused.weights[..., 0, :, :]

    @property
    def log(self) -> EpisodeLog:
        """The episode log in ``EpisodeLog`` form (the engine's progress bar reads it)."""
        cols = self.logs[:5]
        words = [jax.lax.bitcast_convert_type(c, jnp.int32) if c.dtype == jnp.float32 else c for c in cols]
        lanes = self.fused.lanes
        return EpisodeLog(
            rows=jnp.stack(words, axis=-1),
            count=lanes.n_episodes[..., 0],
            running_return=lanes.ep_return[..., 0],
            running_length=lanes.time[..., 0],
            steps=self.steps,
        )


def _warps(lanes, num_warps):
    """Warps per program: 16 from 256 padded actions (Swimmer6: 49.1 µs per step at 16 warps vs
    65.3 at 1, H100, docs/results/raw/learner_step_warps.json), else 1."""
    ap = 1 << (lanes.n_actions - 1).bit_length()
    return int(num_warps or (16 if ap >= 256 else 1))


def q_program(cfg: dict, env, num_warps: int | None = None) -> Program:
    """Q-learning: one stage, the library's tile coder over the observation."""
    from jaxrl_hrc.algos.qlearning import make_tile_coder

    lanes = lanes_for(env)
    coder = make_tile_coder(cfg, env)
    return Program(
        lanes, (Stage(coder, 0),), coder.n_features, cfg["steps_per_update"], cfg["max_episodes"],
        terminal_bootstrap=bool(cfg.get("terminal_bootstrap", False)), budget=int(cfg.get("episode_budget", 0)),
        num_warps=_warps(lanes, num_warps),
    )  # fmt: skip


def staged_program(cfg: dict, env, stages, num_warps: int | None = None) -> Program:
    """DRRL / IDRRL over ``stages`` (``drrl.stages.Stages``): each projected stage's coder
    reads P_d·(x − μ)/σ, the last IDRRL stage the observation."""
    lanes = lanes_for(env)
    comps = np.asarray(stages.pca.components, np.float32)
    K = len(stages.dims)
    st = []
    for k, (d, coder) in enumerate(zip(stages.dims, stages.coders)):
        full = stages.full and k == K - 1
        rows = None if full else tuple(tuple(float(x) for x in r) for r in comps[:d])
        st.append(Stage(coder, int(stages.offsets[k]), rows))
    rule = (
        float(cfg.get("unchanged_threshold", 1.0)),
        int(cfg.get("patience", 1)),
        int(cfg.get("min_stage_episodes", 1)),
        int(cfg.get("max_stage_episodes", 0)),
        bool(cfg.get("strict_threshold", False)),
    )
    f = lambda a: tuple(float(x) for x in np.asarray(a, np.float32))
    return Program(
        lanes, tuple(st), int(stages.n_features), cfg["steps_per_update"], cfg["max_episodes"], staged=True,
        rule=rule, mean=f(stages.pca.mean), scale=f(stages.pca.scale), num_warps=_warps(lanes, num_warps),
        terminal_bootstrap=bool(cfg.get("terminal_bootstrap", False)), budget=int(cfg.get("episode_budget", 0)),
        shaping=float(cfg.get("reuse_shaping", 0.0)) if K > 1 else 0.0,
    )  # fmt: skip


def init_state(prog: Program, keys, envv, weights) -> FusedState:
    """A start state per seed (``keys`` uint32[S]; ``envv`` the env params vector) on the
    initial table ``weights`` [S, F, A]; Q(s_0, ·) is stage 0's."""
    S, A, Ap = keys.shape[0], prog.n_actions, prog.padded_actions
    s = prog.env.start(keys, jnp.uint32(0xFFFFFFFF), env_dict(prog.env.fields, envv))
    tiles = stage_rows(prog, prog.env.obs(s))[0]  # [S, tile_width]
    real = jnp.arange(prog.tile_width) < prog.n_tilings
    q = jax.vmap(lambda w, t: jnp.sum(jnp.where(real[:, None], w[t], 0.0), axis=0))(weights, tiles)
    q = jnp.concatenate([q, jnp.zeros((S, Ap - A), jnp.float32)], axis=1)
    zf, zi = jnp.zeros((S,), jnp.float32), jnp.zeros((S,), jnp.int32)
    rule = (zi,) * (N_RULE + bool(prog.shaping)) if prog.staged else ()
    return FusedState(weights, Lanes(tuple(s), zi, keys, zf, zi, zf, rule, q, tiles), jnp.zeros((), jnp.uint32))


def _init_logs(prog: Program) -> tuple:
    cap, f, i = prog.cap, jnp.float32, jnp.int32
    logs = [jnp.zeros((cap,), f), jnp.zeros((cap,), i), jnp.zeros((cap,), i)]
    if prog.staged:
        logs += [jnp.zeros((cap,), i), jnp.zeros((cap,), f)]
        if prog.n_stages > 1:  # switch step and episode of each stage change (-1: never)
            logs += [jnp.full((prog.n_stages - 1,), -1, i)] * 2
    return tuple(logs)


def _trainer(prog: Program, cfg: dict, env, impl, first_rows: int, qf_of, hp_of, extra_metrics) -> Trainer:
    """The Trainer of ``prog``: ``qf_of(weights, stage, hp)`` -> the ``LinearQ`` evaluated,
    ``hp_of(hparams)`` -> float32[4], ``extra_metrics(carry)`` -> the learner's own metrics."""
    from jaxrl_hrc.algos import qlearning as ql

    impl = impl or ("kernel" if jax.default_backend() == "gpu" else "interpret")
    launch = make_launch(prog, impl, fallback=cfg.get("backend", "auto") == "auto")
    n_updates, n_eval = cfg["total_steps"] // cfg["steps_per_update"], cfg["n_eval_episodes"]
    rows = jnp.arange(prog.n_features) < first_rows  # the rows that start at initial_weight

    def init(key, hparams, env_params) -> FusedLearnerCarry:
        k_fused, key = jax.random.split(key)
        base = jnp.where(rows, jnp.float32(cfg["initial_weight"]), 0.0)[:, None]
        shape, noise = (prog.n_features, prog.n_actions), cfg.get("initial_weight_noise", 0.0)
        w0, key = ql.initial_weights(key, shape, base, noise, jnp.float32)  # + U[0, noise) per weight
        w0 = w0[None]
        fused = init_state(prog, jax.random.bits(k_fused, (1,), jnp.uint32), vector_of(prog.env.fields, env_params), w0)
        return FusedLearnerCarry(
            fused, _init_logs(prog), key, jnp.zeros((n_updates, n_eval), jnp.float32),
            jnp.zeros((n_updates,), jnp.int32), jnp.zeros((), jnp.int32), prog.budget,
        )  # fmt: skip

    def update(carry: FusedLearnerCarry, hparams, env_params) -> FusedLearnerCarry:
        hp = hp_of(hparams)
        fused, logs = launch(carry.fused, hp, vector_of(prog.env.fields, env_params), carry.logs)
        key, k_eval = jax.random.split(carry.key)
        i, eval_return = carry.n_evals, carry.eval_return
        if n_eval:
            stage = fused.lanes.rule[0][0] if prog.staged else 0
            qf = qf_of(fused.weights[0], stage, hp)
            returns = ql.evaluate(qf, env, k_eval, fused.weights[0], env_params, n_eval, cfg["eval_max_steps"])
            eval_return = eval_return.at[i].set(returns.astype(jnp.float32), mode="drop")
        carry = carry.replace(fused=fused, logs=logs, key=key, eval_return=eval_return)
        return carry.replace(eval_step=carry.eval_step.at[i].set(carry.steps, mode="drop"), n_evals=i + 1)

    def metrics(carry: FusedLearnerCarry) -> dict[str, Any]:
        out = {
            "episode_return": carry.logs[0],
            "episode_length": carry.logs[1],
            "episode_end_step": carry.logs[2],
            "n_episodes": carry.fused.lanes.n_episodes[0],
        }
        if n_eval or not prog.staged:  # IDRRL's XLA metrics have no eval keys without evaluations
            out.update(eval_return=carry.eval_return, eval_step=carry.eval_step, n_evals=carry.n_evals)
        return dict(out, **extra_metrics(carry))

    return Trainer(
        init=init, update=update, metrics=metrics, n_updates=n_updates, env_steps_per_update=cfg["steps_per_update"]
    )


def _impl_check(cfg: dict, env, algo: str):
    reason = unsupported(cfg, env, algo)
    if reason:
        raise ConfigError(f"static.backend: fused is not available for this config: {reason}")


def make_fused_trainer(cfg: dict, env, impl: str | None = None, num_warps: int | None = None) -> Trainer:
    """The fused Trainer of a resolved qlearning static config on the bare ``env``.

    ``impl``: "kernel" (Pallas on a GPU), "interpret" (the kernel in Pallas' interpreter),
    "reference" (plain JAX); default "kernel" on a GPU, else "interpret". ``num_warps``: warps
    per kernel program (default: ``_warps``)."""
    from jaxrl_hrc.algos import qlearning as ql

    _impl_check(cfg, env, "qlearning")
    prog = q_program(cfg, env, num_warps)
    coder = prog.stages[0].coder
    qf = ql.LinearQ(coder.active_tiles, None, 1.0 / coder.n_active)

    def hp_of(hparams):
        h = ql.resolve_hparams(hparams)
        return jnp.stack([jnp.asarray(h[k], jnp.float32) for k in ("alpha", "gamma", "epsilon")] + [jnp.float32(0.0)])

    return _trainer(prog, cfg, env, impl, prog.n_features, lambda w, s, hp: qf, hp_of, lambda c: {})


def make_fused_staged_trainer(cfg: dict, env, stages, impl: str | None = None, num_warps: int | None = None) -> Trainer:
    """The fused Trainer of DRRL (one projected stage) or IDRRL over ``stages`` on the bare
    ``env``; ``cfg``: the resolved drrl/idrrl static config. Metrics as
    ``idrrl.make_staged_trainer``'s (stage per episode, unchanged fraction, switches, PCA
    diagnostics)."""
    from jaxrl_hrc.algos.drrl import idrrl

    _impl_check(cfg, env, "drrl" if "dim" in cfg else "idrrl")
    prog = staged_program(cfg, env, stages, num_warps)
    reason = table_reason(cfg, env, prog.n_features)
    if reason:
        raise ConfigError(f"static.backend: fused is not available for this config: {reason}")
    diag = {k: jnp.asarray(v) for k, v in stages.diagnostics.items()}

    def qf_of(weights, stage, hp):
        return idrrl.staged_linear_q(stages, weights, stage, hp[3])

    def hp_of(hparams):
        h = idrrl.resolve_hparams(hparams)
        return jnp.stack([jnp.asarray(h[k], jnp.float32) for k in ("alpha", "gamma", "epsilon", "reuse_shift")])

    def extra(c: FusedLearnerCarry) -> dict:
        none = jnp.zeros((0,), jnp.int32)
        switch = c.logs[5:7] if prog.n_stages > 1 else (none, none)
        return dict(
            episode_stage=c.logs[3], episode_unchanged=c.logs[4], stage=c.fused.lanes.rule[0][0],
            stage_switch_step=switch[0], stage_switch_episode=switch[1], **diag,
        )  # fmt: skip

    return _trainer(prog, cfg, env, impl, int(stages.offsets[1]), qf_of, hp_of, extra)


__all__ = ["BACKENDS", "FusedLearnerCarry", "make_fused_staged_trainer", "make_fused_trainer", "unsupported"]
