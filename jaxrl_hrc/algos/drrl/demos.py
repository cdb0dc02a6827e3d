"""Demonstration states for DRRL / IDRRL (Curran et al. 2016 §3, §5.1, §5.2).

Kinds (Curran et al. 2016 §5.1: "good demonstrations reached the goal within 300 time steps, and
bad demonstrations within 500-1000 steps"; random ones from a random policy; §5.2:
swimmer demonstrations "represent the best policies found with Q-learning"):

- ``good``: episodes of trained Q-learners that reach the goal (``terminated``) in at
  most ``good_max_length`` steps;
- ``bad``: episodes that reach the goal in ``bad_length[0] .. bad_length[1]`` steps;
- ``random``: every state of a uniform-random policy (no goal needed: §5.1 notes the
  random demonstrations never reached it);
- ``best``: every state visited by the learner with the highest final training return
  (swimmers have no terminal state, so quality is the return).

Sources (``source``): ``rollout`` (default, below) or ``training``: the states of the
demonstrators' own ε-greedy training episodes, chosen by length or by return (``criterion``),
as Curran et al.'s code keeps them (``jaxrl_hrc.algos.drrl.training_demos``). The
demonstrators run on the env's default params updated by ``env_params`` (e.g. the swimmer's
1,500-step episodes), for both sources.

Collection: ``n_learners`` Q-learners trained in a ``vmap``, then ``rollout_steps`` ε-greedy
steps per learner; the states of qualifying episodes are selected in the jit by segment sums
over episode ids. The host only checks the count (and rolls out again if too few qualified).
The demonstrators' program is ``q_static.backend`` (default ``auto``, as ``qlearning``): on a GPU
where the kernel covers their config, one fused launch of ``train_steps`` steps per learner
(``jaxrl_hrc.algos.fused.trainer``; its own random streams, so such demonstrations are not those
of an XLA collection and are cached under their own key); else, and always off a GPU, the XLA
``lax.scan`` program, trained and rolled out in one jit as before (the same draws on every device
that runs it). ``source: training`` records states inside the training scan and always uses the
XLA program.

Demonstrations are arrays plus metadata: ``save_demos(path)`` writes ``path.npz``
(``states`` [N, n], ``episode_length`` [N], ``episode_id`` [N]) and ``path.json`` (env,
kind, count, seed, spec). ``get_demos`` loads ``spec["path"]`` or collects and caches
under ``$JAXRL_HRC_CACHE`` (default ``~/.cache/jaxrl_hrc``) keyed by env, spec and dtype.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from envs_mjx.wrappers import AutoReset
from jaxrl_hrc.algos import qlearning
from jaxrl_hrc.algos.drrl import training_demos
from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.engine.store.atomic import atomic_write_bytes, atomic_write_json

KINDS = ("good", "bad", "random", "best")
SOURCES = ("rollout", "training")

DEMO_SCHEMA = {
    "kind": Field(str, "random", choices=KINDS, doc="policy the states come from"),
    "n_states": Field(int, 10_000, min=1, doc="states kept (Curran et al. 2016 §5.1: 1,000 ... 25,000)"),
    "seed": Field(int, 0, min=0, doc="PRNG seed of training and rollouts"),
    "path": Field(str, "", doc="load this .npz (+ .json) instead of collecting"),
    "train_steps": Field(int, 400_000, min=1, doc="Q-learning steps per learner (not for random)"),
    "n_learners": Field(int, 4, min=1, doc="Q-learners trained side by side"),
    "rollout_steps": Field(int, 0, min=0, doc="steps per learner; 0 = 4 * n_states / n_learners"),
    "rollout_epsilon": Field(float, 0.05, min=0.0, max=1.0, doc="ε of the demonstrating policy"),
    "max_rollouts": Field(int, 8, min=1, doc="rollouts of rollout_steps tried before giving up"),
    "good_max_length": Field(int, 300, min=1, doc="good: goal within this many steps (§5.1)"),
    "bad_length": Field(list, [500, 1000], item_type=int, min=1, doc="bad: goal within [lo, hi] steps"),
    "q_static": Field(dict, {}, doc="qlearning static overrides (tilings, table_size, low, high)"),
    "q_hparams": Field(dict, {}, doc="qlearning hparams of the demonstrators"),
    "source": Field(str, "rollout", choices=SOURCES, doc="rollouts after training, or the training episodes"),
    "criterion": Field(str, "length", choices=("length", "return"), doc="good/bad by goal length or by return"),
    "good_min_return": Field(float, -300.0, doc="criterion return: good if the return is above this"),
    "bad_return": Field(list, [-1000.0, -500.0], item_type=float, doc="criterion return: bad if lo < return < hi"),
    "min_length": Field(int, 1, min=1, doc="an episode qualifies only with at least this many states"),
    "env_params": Field(dict, {}, doc="env params of the demonstrators (default params updated by these)"),
}
# keys whose default values are left out of the cache key, so caches made before they existed still match
_NEW_KEYS = ("source", "criterion", "good_min_return", "bad_return", "min_length", "env_params")


class Demos(NamedTuple):
    states: np.ndarray  # [N, n]
    episode_length: np.ndarray  # int[N], length of the episode each state came from
    episode_id: np.ndarray  # int[N], unique per (learner, episode)
    meta: dict  # env, kind, count, seed, spec, qualifying_states, mean_episode_length


def resolve_spec(path: str, spec) -> dict:
    """Validated demonstration spec with defaults (ConfigError naming ``path``)."""
    spec = validate(path, dict(spec or {}), DEMO_SCHEMA)
    lo_hi = spec["bad_length"]
    if len(lo_hi) != 2 or lo_hi[0] > lo_hi[1]:
        raise ConfigError(f"{path}.bad_length: expected [lo, hi] with lo <= hi, got {lo_hi!r}")
    lo_hi = spec["bad_return"]
    if len(lo_hi) != 2 or lo_hi[0] > lo_hi[1]:
        raise ConfigError(f"{path}.bad_return: expected [lo, hi] with lo <= hi, got {lo_hi!r}")
    if spec["source"] == "training" and spec["kind"] not in ("good", "bad"):
        raise ConfigError(f"{path}.kind: source 'training' needs kind 'good' or 'bad', got {spec['kind']!r}")
    if spec["criterion"] == "return" and spec["source"] != "training":
        raise ConfigError(f"{path}.criterion: 'return' needs source 'training' (rollouts select by length)")
    return spec


def demo_params(env, spec: dict):
    """The demonstrators' env params: the default params updated by ``spec["env_params"]``."""
    params = env.default_params()
    unknown = [k for k in spec["env_params"] if not hasattr(params, k)]
    if unknown:
        raise ConfigError(f"demos.env_params.{unknown[0]}: not a parameter of {type(params).__name__}")
    return params.replace(**spec["env_params"])


def env_id(env) -> str:
    """A stable text id of a (wrapped) env for metadata and cache keys."""
    parts = []
    while env is not None:
        inner = env.__dict__.get("env")
        levels = env.__dict__.get("levels")
        parts.append(type(env).__name__ + (f"{list(levels)}" if levels else "") if inner is not None else repr(env))
        env = inner
    return "/".join(parts)


def _q_static(spec: dict, n_steps: int, backend: str = "xla") -> dict:
    return {
        "n_eval_episodes": 0,
        "max_episodes": 1,
        **spec["q_static"],
        "total_steps": n_steps,
        "steps_per_update": n_steps,
        "backend": backend,
    }


def demo_backend(env, spec: dict) -> str:
    """The demonstrators' program, "xla" or "fused": ``q_static.backend`` (default auto) resolved
    by ``qlearning.resolve_backend`` on the bare env; "xla" for ``random`` (nothing is trained)
    and for ``source: training`` (states are recorded inside the XLA training scan)."""
    if spec["kind"] == "random" or spec["source"] == "training":
        return "xla"
    bare = env.env if isinstance(env, AutoReset) else env
    backend = spec["q_static"].get("backend", "auto")
    return qlearning.resolve_backend(qlearning.resolve_static(_q_static(spec, spec["train_steps"], backend)), bare)


def _fused_train(bare, spec: dict, params):
    """``train(key) -> weights [L, F, A]``: the ``L`` demonstrators as fused Trainers (one
    launch of ``train_steps`` steps each, vmapped), on the XLA program's table layout."""
    from jaxrl_hrc.algos.fused.trainer import make_fused_trainer

    cfg = qlearning.resolve_static(_q_static(spec, spec["train_steps"], "fused"))
    trainer = make_fused_trainer(cfg, bare)
    hp = qlearning.resolve_hparams(spec["q_hparams"])

    def one(key):
        return trainer.update(trainer.init(key, hp, params), hp, params).weights

    return lambda key: jax.vmap(one)(jax.random.split(key, spec["n_learners"]))


def collect_fns(env, spec: dict, rollout_steps: int, backend: str = "xla"):
    """Jittable ``(train(key) -> weights [L, F, A] | None, rollout(key, weights) -> rows)``.

    ``rows`` = (states [L*M, n], episode length, episode id, qualifies) for the ``L``
    learners' ``M = rollout_steps`` steps each, time-major; the host keeps the
    qualifying rows in order. ``backend``: the demonstrators' training program (``demo_backend``).
    """
    bare = env.env if isinstance(env, AutoReset) else env
    # rollouts in the env's form that compiles fastest (the swimmer's substeps in a loop, not
    # unrolled: same dynamics; the very same program on a CPU), as qlearning.evaluate's episodes
    auto = AutoReset(bare.for_evaluation())
    params = demo_params(bare, spec)
    n_actions = bare.action_space(params).n
    kind, n_learners = spec["kind"], spec["n_learners"]
    qf = None
    if kind != "random":
        q_cfg = qlearning.resolve_static(_q_static(spec, spec["train_steps"]))
        q_train = qlearning.make_train(q_cfg, bare)
        coder = qlearning.make_tile_coder(q_cfg, bare)
        qf = qlearning.LinearQ(coder.active_tiles, None, 1.0 / coder.n_active)
        hp = qlearning.resolve_hparams(spec["q_hparams"])

    fused_train = _fused_train(bare, spec, params) if qf is not None and backend == "fused" else None

    def train(key):
        if qf is None:
            return None
        if fused_train is not None:
            return fused_train(key)
        carry, _ = jax.vmap(q_train, (0, None, None))(jax.random.split(key, n_learners), hp, params)
        return carry.weights

    def one_rollout(key, weights):
        k_reset, k_run = jax.random.split(key)
        obs, state = auto.reset(k_reset, params)

        def body(c, k):
            obs, state = c
            k_act, k_env = jax.random.split(k)
            if qf is None:
                action = jax.random.randint(k_act, (), 0, n_actions, jnp.int32)
            else:
                action = qlearning.epsilon_greedy(k_act, qf(weights, obs)[0], spec["rollout_epsilon"])
            nxt, state, r, term, trunc, _ = auto.step(k_env, state, action, params)
            return (nxt, state), (obs, r, term, term | trunc)

        _, (states, reward, term, done) = jax.lax.scan(body, (obs, state), jax.random.split(k_run, rollout_steps))
        # episode id of each step; an episode's steps share it, the unfinished last one too
        ep = jnp.cumsum(done) - done
        length = jax.ops.segment_sum(jnp.ones_like(ep), ep, rollout_steps)[ep]
        reached = jax.ops.segment_max(term.astype(jnp.int32), ep, rollout_steps)[ep] > 0
        finished = ep < jnp.sum(done)
        if kind == "good":
            ok = finished & reached & (length <= spec["good_max_length"])
        elif kind == "bad":
            lo, hi = spec["bad_length"]
            ok = finished & reached & (length >= lo) & (length <= hi)
        else:
            ok = jnp.ones_like(finished)
        return states, length, ep, ok, jnp.mean(reward)

    def rollout(key, weights):
        keys = jax.random.split(key, n_learners)
        states, length, ep, ok, mean_reward = jax.vmap(one_rollout, (0, None if qf is None else 0))(keys, weights)
        ep = ep + rollout_steps * jnp.arange(n_learners)[:, None]  # unique across learners
        if kind == "best":  # only the learner whose own rollout earned the most per step
            ok = ok & (jnp.arange(n_learners) == jnp.argmax(mean_reward))[:, None]
        tm = lambda x: jnp.swapaxes(x, 0, 1).reshape((-1,) + x.shape[2:])
        return tm(states), tm(length), tm(ep), tm(ok)

    return train, rollout


def collect(env, spec) -> Demos:
    """Collect ``spec["n_states"]`` demonstration states: one jit trains the learners and
    rolls them out; if too few episodes qualify, further rollouts (new keys, same
    learners) are appended, up to ``max_rollouts`` in all."""
    spec = resolve_spec("demos", spec)
    if spec["source"] == "training":
        return _collect_training(env, spec)
    n = spec["n_states"]
    steps = spec["rollout_steps"] or max(-(-4 * n // spec["n_learners"]), 1)
    backend = demo_backend(env, spec)
    train, rollout = collect_fns(env, spec, steps, backend)
    k_train, k_roll = jax.random.split(jax.random.PRNGKey(spec["seed"]))
    more = jax.jit(rollout)
    if backend == "fused":  # training, then the rollout program that also serves the retries
        weights = jax.jit(train)(k_train)
        rows = more(k_roll, weights)
    else:
        weights, rows = jax.jit(lambda k1, k2: (lambda w: (w, rollout(k2, w)))(train(k1)))(k_train, k_roll)
    parts, have, i = [], 0, 0
    while True:
        states, length, ep, ok = (np.asarray(x) for x in rows)
        parts.append((states[ok], length[ok], ep[ok] + i * steps * spec["n_learners"]))
        have += int(ok.sum())
        i += 1
        if have >= n:
            break
        if i >= spec["max_rollouts"]:
            raise RuntimeError(
                f"demos: only {have} of {n} {spec['kind']} states qualified in {i} rollouts of "
                f"{steps} steps per learner; raise train_steps, rollout_steps or max_rollouts"
            )
        rows = more(jax.random.fold_in(k_roll, i), weights)
    states, length, ep = (np.concatenate(c)[:n] for c in zip(*parts))
    meta = {
        "env": env_id(env),
        "kind": spec["kind"],
        "count": n,
        "seed": spec["seed"],
        "spec": spec,
        "dtype": str(states.dtype),
        "rollouts": i,
        "rollout_steps": steps,
        "backend": backend,
        "qualifying_states": have,
        "mean_episode_length": float(length.mean()),
    }
    return Demos(states, length, ep, meta)


def _collect_training(env, spec: dict) -> Demos:
    bare = env.env if isinstance(env, AutoReset) else env
    q_cfg = qlearning.resolve_static(_q_static(spec, spec["train_steps"]))
    states, length, ep, have = training_demos.collect_training(bare, spec, q_cfg, demo_params(bare, spec))
    meta = {
        "env": env_id(env),
        "kind": spec["kind"],
        "count": spec["n_states"],
        "seed": spec["seed"],
        "spec": spec,
        "dtype": str(states.dtype),
        "source": "training",
        "qualifying_states": have,
        "mean_episode_length": float(length.mean()),
    }
    return Demos(states, length, ep, meta)


def save_demos(path, demos: Demos) -> None:
    """Write ``path.npz`` (arrays) and ``path.json`` (metadata), atomically."""
    path = Path(path).with_suffix("")
    buf = io.BytesIO()
    np.savez(buf, states=demos.states, episode_length=demos.episode_length, episode_id=demos.episode_id)
    atomic_write_bytes(path.with_suffix(".npz"), buf.getvalue())
    atomic_write_json(path.with_suffix(".json"), demos.meta)


def load_demos(path) -> Demos:
    """Read demonstrations written by ``save_demos`` (``path`` with or without suffix)."""
    path = Path(path).with_suffix("")
    with np.load(path.with_suffix(".npz")) as z:
        arrays = {k: z[k] for k in ("states", "episode_length", "episode_id")}
    meta_path = path.with_suffix(".json")
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {"count": len(arrays["states"])}
    return Demos(meta=meta, **arrays)


def cache_dir() -> Path:
    return Path(os.environ.get("JAXRL_HRC_CACHE", Path.home() / ".cache" / "jaxrl_hrc")) / "demos"


def get_demos(env, spec) -> Demos:
    """Demonstrations for ``spec``: loaded from ``spec["path"]``, else from the cache, else
    collected (and cached). Host-side; called when a DRRL/IDRRL trainer is built."""
    spec = resolve_spec("demos", spec)
    if spec["path"]:
        demos = load_demos(spec["path"])
        if len(demos.states) < spec["n_states"]:
            raise ConfigError(
                f"demos.path: {spec['path']!r} holds {len(demos.states)} states, fewer than n_states={spec['n_states']}"
            )
        return demos._replace(states=demos.states[: spec["n_states"]])
    dtype = str(jnp.zeros(()).dtype)
    defaults = {k: DEMO_SCHEMA[k].default for k in _NEW_KEYS}
    key_spec = {k: v for k, v in spec.items() if not (k in defaults and v == defaults[k])}
    key = {"env": env_id(env), "spec": key_spec, "dtype": dtype}
    if demo_backend(env, spec) == "fused":  # other draws than the XLA program's: their own entry
        key["backend"] = "fused"
    blob = json.dumps(key, sort_keys=True)
    path = cache_dir() / f"{spec['kind']}_{spec['n_states']}_{hashlib.sha256(blob.encode()).hexdigest()[:16]}"
    if path.with_suffix(".npz").exists():
        return load_demos(path)
    demos = collect(env, spec)
    save_demos(path, demos)
    return demos
