"""The fused backend of tile-coded Q-learning as a Trainer (``static.backend``): the kernel
(in Pallas' interpreter) equals its plain-JAX reference over several launches with episodes
ending inside them, its episode log is the episodes the kernel ran, the backend option
resolves as documented, and the sweep engine runs the fused Trainer unchanged."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc.algos import qlearning as ql
from jaxrl_hrc.algos.fused import trainer as fqt
from jaxrl_hrc.core.schema import ConfigError

HP = dict(alpha=0.1, gamma=0.99, epsilon=0.1)
STATIC = dict(
    total_steps=240,
    steps_per_update=80,
    n_tilings=8,
    tiles_per_dim=6,
    table_size=512,
    n_eval_episodes=2,
    eval_max_steps=20,
    max_episodes=6,
)


@functools.lru_cache
def _run(impl, name, n=3, **params):
    env, p = envs_mjx.make(name)
    p = p.replace(max_steps=25, **params)  # episodes end inside every launch
    cfg = ql.resolve_static(dict(STATIC, backend="fused"))
    tr = fqt.make_fused_trainer(cfg, env, impl=impl)
    keys = jax.random.split(jax.random.key(3), n)
    return jax.jit(jax.vmap(ql.train_from_trainer(tr), (0, None, None)))(keys, HP, p)


def _same(a, b):
    if jnp.issubdtype(a.dtype, jax.dtypes.prng_key):
        a, b = jax.random.key_data(a), jax.random.key_data(b)
    a, b = np.asarray(a), np.asarray(b)
    if np.issubdtype(a.dtype, np.floating):
        return np.allclose(a, b, rtol=1e-5, atol=1e-6)
    return np.array_equal(a, b)


@pytest.mark.slow  # the fast tier keeps the bare kernel == reference check (test_qlearning_fused.py)
@pytest.mark.parametrize("name", ["MountainCar3D", "MountainCar2D"])
def test_kernel_trainer_matches_reference(name):
    ref_c, ref_m = _run("reference", name)
    ker_c, ker_m = _run("interpret", name)
    leaves = jax.tree_util.tree_leaves_with_path
    for (path, a), (_, b) in zip(leaves(ref_c), leaves(ker_c)):
        assert _same(a, b), jax.tree_util.keystr(path)
    for k in ref_m:
        assert _same(ref_m[k], ker_m[k]), k
    n = np.asarray(ref_m["n_episodes"])
    assert (n > 6).all()  # the log overflowed its capacity: later episodes counted, not stored
    assert np.abs(np.asarray(ref_c.weights)).sum() > 0


def test_episode_log_is_the_episodes_run():
    """Log rows: end steps that are the running sum of the lengths, lengths of at most
    max_steps, returns of -1 per step (+ the goal reward at the end); the overflowing
    episodes are counted; the evaluations are logged at each launch's end."""
    c, m = _run("reference", "MountainCar3D")
    n = np.asarray(m["n_episodes"])
    lengths, ends, rets = (np.asarray(m[k]) for k in ("episode_length", "episode_end_step", "episode_return"))
    for i in range(len(n)):
        np.testing.assert_array_equal(ends[i], np.cumsum(lengths[i]))
        assert (lengths[i] >= 1).all() and (lengths[i] <= 25).all()
        assert ends[i, -1] <= 240 and n[i] * 25 >= 240 - 25  # every other episode ran 25 steps at most
        # truncated at 25 steps of -1, or reached the goal (+100 on the last step)
        ok = (rets[i] == -lengths[i]) | (rets[i] == -(lengths[i] - 1) + 100.0)
        assert ok.all(), (rets[i], lengths[i])
    np.testing.assert_array_equal(np.asarray(c.log.count), n)
    np.testing.assert_array_equal(np.asarray(c.log.returns), rets)
    assert np.asarray(m["n_evals"]).tolist() == [3] * len(n)
    np.testing.assert_array_equal(np.asarray(m["eval_step"])[0], [80, 160, 240])


@pytest.mark.slow  # the fast kernel test already runs with a traced max_steps of 25 (the default is 2000)
def test_env_params_are_traced():
    """The kernel reads the env params it is given (not the env's defaults)."""
    _, m0 = _run("reference", "MountainCar3D")
    _, m1 = _run("reference", "MountainCar3D", step_reward=-2.0)
    r0, r1 = np.asarray(m0["episode_return"]), np.asarray(m1["episode_return"])
    assert not np.array_equal(r0, r1)
    assert (r1 <= r0).all()


def test_backend_resolution():
    env, _ = envs_mjx.make("MountainCar3D")
    # auto off a GPU and xla: today's XLA Trainer
    for backend in ("auto", "xla"):
        cfg = ql.resolve_static(dict(STATIC, backend=backend))
        assert ql.resolve_backend(cfg, env) == (
            "xla" if backend == "xla" or jax.default_backend() != "gpu" else "fused"
        )
    assert ql.resolve_backend(ql.resolve_static(dict(STATIC, backend="fused")), env) == "fused"
    with pytest.raises(ConfigError, match="backend"):
        ql.resolve_static(dict(STATIC, backend="cuda"))
    swimmer, _ = envs_mjx.make("Swimmer3", actions="discrete")
    point, _ = envs_mjx.make("PointMass1D")
    cases = [
        (point, {}, "MountainCar"),
        (swimmer, {}, "low/high"),
        (env, dict(one_dimensional=True), "one_dimensional"),
    ]
    for e, kw, match in cases:
        cfg = ql.resolve_static(dict(STATIC, backend="fused", **kw))
        with pytest.raises(ConfigError, match=match):
            ql.make_trainer(cfg, e)
        assert ql.resolve_backend(dict(cfg, backend="auto"), e) == "xla"  # auto falls back


def test_lowers_to_triton_under_vmap():
    """The engine's batched update (vmap over learners) exports for CUDA as one Triton kernel."""
    env, p = envs_mjx.make("MountainCar3D")
    cfg = ql.resolve_static(dict(STATIC, backend="fused", n_eval_episodes=0))
    tr = fqt.make_fused_trainer(cfg, env, impl="kernel")
    c = jax.vmap(tr.init, (0, None, None))(jax.random.split(jax.random.key(0), 4), HP, p)
    fn = jax.jit(jax.vmap(tr.update, (0, None, None)))
    exp = jax.export.export(
        fn, platforms=["cuda"], disabled_checks=[jax.export.DisabledSafetyCheck.custom_call("__gpu$xla.gpu.triton")]
    )(c, HP, p)
    assert exp.mlir_module().count("xla.gpu.triton") == 1


@pytest.mark.slow
def test_sweep_engine_runs_the_fused_trainer(tmp_path):
    """A config with ``backend: fused`` runs through the engine (interpreter on a CPU) with
    the XLA backend's metrics and tables."""
    import pyarrow.parquet as pq

    from jaxrl_hrc import run_experiment

    def cfg(backend):
        return {
            "experiment": f"fused_{backend}",
            "env": {"name": "MountainCar2D", "params": {"max_steps": 40}},
            "variants": [
                {
                    "name": "q",
                    "algo": "qlearning",
                    "static": dict(STATIC, backend=backend, total_steps=160),
                    "hparams": HP,
                }
            ],
            "sweep": {"seeds": 2},
            "run": {"chunks": 2, "plots": False},
        }

    tables = {}
    for backend in ("xla", "fused"):
        run_experiment(cfg(backend), tmp_path / backend)
        tables[backend] = pq.read_table(tmp_path / backend / "metrics.parquet")
    assert tables["xla"].schema.names == tables["fused"].schema.names
    assert tables["fused"].num_rows > 0
    evals = {b: pq.read_table(tmp_path / b / "eval.parquet") for b in tables}
    assert evals["xla"].schema.names == evals["fused"].schema.names
    assert evals["fused"].num_rows == evals["xla"].num_rows > 0  # 2 seeds x 2 evaluations of 2 episodes
    assert (tmp_path / "fused" / "summary.json").exists()


def _per_seed_mean(m, lo, hi):
    """Per seed: the mean return of the training episodes that ended in steps (lo, hi]."""
    ret, end, n = (np.asarray(m[k]) for k in ("episode_return", "episode_end_step", "n_episodes"))
    out = []
    for i in range(len(n)):
        k = min(n[i], ret.shape[1])
        sel = (end[i, :k] > lo) & (end[i, :k] <= hi)
        out.append(ret[i, :k][sel].mean())
    return np.array(out)


@pytest.mark.slow
def test_learning_curves_agree_with_xla():
    """20 seeds of MountainCar2D: the fused program (its reference, equal to the kernel) and the
    XLA program learn alike (α = 0.5, ε = 0 as in test_qlearning_fused's learning test).
    Tolerance: the per-seed mean returns of the first and last 20,000 steps differ between
    backends by less than 4 standard errors of the difference (Welch), and both backends
    improve by more than 10 between those windows."""
    env, p = envs_mjx.make("MountainCar2D")
    static = dict(
        total_steps=60_000,
        steps_per_update=20_000,
        n_tilings=16,
        tiles_per_dim=10,
        n_eval_episodes=0,
        max_episodes=1024,
    )
    keys = jax.random.split(jax.random.key(11), 20)
    curves = {}
    for backend in ("xla", "fused"):
        cfg = ql.resolve_static(dict(static, backend=backend))
        tr = ql.make_trainer(cfg, env) if backend == "xla" else fqt.make_fused_trainer(cfg, env, impl="reference")
        hp = dict(alpha=0.5, gamma=0.99, epsilon=0.0)
        _, m = jax.jit(jax.vmap(ql.train_from_trainer(tr), (0, None, None)))(keys, hp, p)
        curves[backend] = (_per_seed_mean(m, 0, 20_000), _per_seed_mean(m, 40_000, 60_000))
    for w in range(2):
        a, b = curves["xla"][w], curves["fused"][w]
        se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
        assert abs(a.mean() - b.mean()) < 4 * se + 1e-6, (w, a.mean(), b.mean(), se)
    for backend, (first, last) in curves.items():
        assert last.mean() > first.mean() + 10.0, (backend, first.mean(), last.mean())


@pytest.mark.slow
def test_a_batch_past_int32_offsets_is_refused_or_falls_back(monkeypatch):
    """The learners vmapped into one launch share the kernel's int32 table offsets: with the limit
    (``launch.MAX_FLAT``) set just under 3 learners' tables, backend fused is a ValueError naming
    the sizes when the vmap is traced, before anything compiles; backend auto runs the plain-JAX
    reference program instead, equal to the reference Trainer; 2 learners still take the kernel."""
    from jaxrl_hrc.algos.fused import launch

    env, p = envs_mjx.make("MountainCar3D")
    p = p.replace(max_steps=25)
    keys = jax.random.split(jax.random.key(3), 3)

    def train(backend, impl, n=3):
        cfg = ql.resolve_static(dict(STATIC, backend=backend, n_eval_episodes=0))
        tr = fqt.make_fused_trainer(cfg, env, impl=impl)
        return jax.jit(jax.vmap(ql.train_from_trainer(tr), (0, None, None)))(keys[:n], HP, p)

    prog = fqt.q_program(ql.resolve_static(STATIC), env)
    per = prog.n_features * prog.n_actions  # one learner's weights
    monkeypatch.setattr(launch, "MAX_FLAT", 3 * per - 1)
    with pytest.raises(ValueError, match=r"3 learners x \d+ weights .* int32"):
        train("fused", "interpret")
    with pytest.warns(UserWarning, match="plain-JAX program"):
        auto_c, auto_m = train("auto", "interpret")
    ref_c, ref_m = train("auto", "reference")
    for k in ref_m:
        assert _same(ref_m[k], auto_m[k]), k
    assert _same(ref_c.weights, auto_c.weights)
    two = jax.make_jaxpr(lambda k: jax.vmap(ql.train_from_trainer(fqt.make_fused_trainer(
        ql.resolve_static(dict(STATIC, backend="fused", n_eval_episodes=0)), env, impl="interpret")),
        (0, None, None))(k, HP, p))(keys[:2])  # fmt: skip
    assert "pallas_call" in str(two)
