"""The fused backend of DRRL and IDRRL (``jaxrl_hrc.algos.fused``): the kernel (in Pallas'
interpreter) equals its plain-JAX reference over thousands of steps with resets and stage
switches, its pieces are the library's (the projected tile coders, the transfer rule), the
``backend`` option resolves as qlearning's does, and the learning curves agree with the XLA
backend's statistically."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from envs_mjx.mountain_car import MountainCarState
from jaxrl_hrc.algos import qlearning as ql
from jaxrl_hrc.algos.drrl import drrl, idrrl
from jaxrl_hrc.algos.drrl.stages import Stages, _coder, build_stages, state_size
from jaxrl_hrc.algos.drrl.transfer import Transfer, transfer_step
from jaxrl_hrc.algos.fused import coverage
from jaxrl_hrc.algos.fused import program as fp
from jaxrl_hrc.algos.fused import trainer as ft
from jaxrl_hrc.algos.fused.envs import env_dict, lanes_for, vector_of
from jaxrl_hrc.approx.projection import PCA
from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.core.trainer import train_from_trainer

HP = dict(alpha=0.3, gamma=0.99, epsilon=0.1, reuse_shift=100.0)  # R_max shift: every reuse term counts
DEMOS = dict(kind="random", n_states=300, seed=0)
SWIM_BOX = dict(low=[-3.1416, -4.0] * 3, high=[3.1416, 4.0] * 3)


def _static(**kw):
    """An IDRRL config whose stages switch within a few short episodes."""
    base = dict(
        total_steps=2000,
        steps_per_update=1000,
        n_tilings=8,
        tiles_per_dim=6,
        table_size=256,
        n_eval_episodes=1,
        eval_max_steps=10,
        max_episodes=64,
        demos=DEMOS,
        diag_samples=0,
        unchanged_threshold=0.5,
        min_stage_episodes=2,
        max_stage_episodes=6,
    )
    return dict(base, **kw)


def _env(name, **static):
    env, p = envs_mjx.make(name, **static)
    return env, p.replace(max_steps=60)  # episodes end inside every launch


_STAGES = {}


def _stages(name, algo, **kw):
    """The resolved config and its stages (random demonstrations), built once per config."""
    key = (name, algo, repr(sorted(kw.items())))
    if key not in _STAGES:
        env, _ = _env(name, **({"actions": "discrete"} if name.startswith("Swimmer") else {}))
        cfg = idrrl.resolve_static(_static(**kw))
        _STAGES[key] = cfg, build_stages(cfg, env, idrrl.default_dims(cfg, state_size(env)), full=True)
    return _STAGES[key]


def _run(name, impl, env_static=(), seeds=2, **kw):
    cfg, stages = _stages(name, "idrrl", **kw)
    env, p = _env(name, **dict(env_static))
    tr = ft.make_fused_staged_trainer(cfg, env, stages, impl=impl)
    keys = jax.random.split(jax.random.key(7), seeds)
    return jax.jit(jax.vmap(train_from_trainer(tr), (0, None, None)))(keys, HP, p)


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if np.issubdtype(a.dtype, np.floating):
        return np.allclose(a, b, rtol=1e-5, atol=1e-5)
    return np.array_equal(a, b)


def _assert_equal_runs(ref, ker):
    (ref_c, ref_m), (ker_c, ker_m) = ref, ker
    leaves = jax.tree_util.tree_leaves_with_path
    for (path, a), (_, b) in zip(leaves(ref_c), leaves(ker_c)):
        if not jnp.issubdtype(a.dtype, jax.dtypes.prng_key):
            assert _same(a, b), jax.tree_util.keystr(path)
    assert set(ref_m) == set(ker_m)
    for k in ref_m:
        assert _same(ref_m[k], ker_m[k]), k


@pytest.mark.slow
@pytest.mark.parametrize(
    "name,kw",
    [
        ("MountainCar3D", dict(dims=[1, 3], reuse_shaping=-0.1)),  # 3 stages: d = 1, 3, the full state
        (
            "Swimmer3",
            dict(
                SWIM_BOX,
                dims=[2],
                n_eval_episodes=0,
                strict_threshold=True,
                initial_weight_noise=1e-3,
                episode_budget=25,
            ),
        ),
    ],
)
def test_idrrl_kernel_equals_reference(name, kw):
    """2,000 steps of 2 learners: tables, lanes, logs and switch records equal; episodes end
    inside the launches and every learner moves through its stages."""
    env_static = (("actions", "discrete"),) if name.startswith("Swimmer") else ()
    ref = _run(name, "reference", env_static=env_static, **kw)
    ker = _run(name, "interpret", env_static=env_static, **kw)
    _assert_equal_runs(ref, ker)
    m = ref[1]
    n_stages = m["stage_switch_step"].shape[-1] + 1
    budget = kw.get("episode_budget")
    assert (
        (np.asarray(m["n_episodes"]) == budget).all() if budget else (np.asarray(m["n_episodes"]) >= 2000 // 60).all()
    )
    assert (np.asarray(m["stage"]) == n_stages - 1).all()  # every learner reached the full state
    sw = np.asarray(m["stage_switch_step"])
    assert ((sw[:, 0] > 0) & (sw[:, 0] < 2000)).all()
    stages = np.asarray(m["episode_stage"])
    assert stages.max() <= n_stages - 1 and (np.diff(stages[:, :20], axis=1) >= 0).all()


@pytest.mark.slow
def test_drrl_kernel_equals_reference_with_the_authors_options():
    """DRRL (one projected stage) on MountainCar2D with Curran et al.'s code's options: walls=clip,
    terminal bootstrapping, 6 tilings (padded to 8 lanes in the kernel) in one shared hashed table."""
    ref, ker = _run_drrl("reference"), _run_drrl("interpret")
    _assert_equal_runs(ref, ker)
    m = ref[1]
    assert np.asarray(m["stage_switch_step"]).shape == (2, 0)
    assert (np.asarray(m["stage"]) == 0).all() and (np.asarray(m["n_episodes"]) >= 2000 // 60).all()


def _run_drrl(impl):
    static = {k: v for k, v in _static().items() if k in drrl.STATIC_SCHEMA}
    opts = dict(dim=1, terminal_bootstrap=True, n_tilings=6, table_layout="shared", n_eval_episodes=0)
    cfg = idrrl.resolve_static(dict(static, **opts), drrl.STATIC_SCHEMA)
    env, p = _env("MountainCar2D", walls="clip")
    if "drrl" not in _STAGES:
        _STAGES["drrl"] = build_stages(cfg, env, [cfg["dim"]], full=False)
    tr = ft.make_fused_staged_trainer(cfg, env, _STAGES["drrl"], impl=impl)
    keys = jax.random.split(jax.random.key(7), 2)
    return jax.jit(jax.vmap(train_from_trainer(tr), (0, None, None)))(keys, HP, p)


def test_walls_clip_is_the_library_s():
    """MountainCar(walls="clip"): the velocity is kept at a wall, as the env does."""
    env, params = envs_mjx.make("MountainCar3D", walls="clip")
    lanes = lanes_for(env)
    assert lanes.walls == "clip"
    x = jnp.array([[-1.19, 0.59, -0.06, 0.06], [-0.5, -0.3, 0.01, -0.02]])
    actions = jnp.array([1, 4])

    def both(x, actions):
        lib = jax.vmap(
            lambda xi, a: env.step_env(jax.random.key(0), MountainCarState(xi[:2], xi[2:], jnp.int32(0)), a, params)[1]
        )(x, actions)
        got, _, _ = lanes.step(tuple(x.T), actions, env_dict(lanes.fields, vector_of(lanes.fields, params)))
        return jnp.concatenate([lib.position, lib.velocity], 1), jnp.stack(got, 1)

    want, got = jax.jit(both)(x, actions)
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-6, atol=1e-7)
    assert float(want[0, 2]) < 0  # at the left wall, still moving left: kept (walls="stop" zeroes it)


def _hand_stages(env, dims, full=True):
    """Stages of a PCA of random states (NumPy: no demonstrations, nothing to compile)."""
    n = state_size(env)
    x = np.random.default_rng(0).uniform(-1.0, 1.0, (200, n)).astype(np.float32) * np.float32([1.0, 0.5, 0.06, 0.05])
    mean, scale = x.mean(0), x.std(0)
    _, sing, vt = np.linalg.svd((x - mean) / scale, full_matrices=False)
    var = sing**2 / (len(x) - 1)
    pca = PCA(*(jnp.asarray(a, jnp.float32) for a in (mean, scale, vt, var, var / var.sum())))
    cfg = ql.resolve_static(dict(n_tilings=8, tiles_per_dim=6, table_size=64))
    coders = []
    for d in dims:
        z = ((x - mean) / scale) @ vt[:d].T
        coders.append(_coder(z.min(0) - 0.1, z.max(0) + 0.1, cfg, d))
    if full:
        box = ql.make_tile_coder(cfg, env)
        coders.append(_coder(box.low, box.high, cfg, n))
    offsets = tuple(int(o) for o in np.cumsum([0] + [c.n_features for c in coders]))
    return Stages(tuple(dims) + ((n,) if full else ()), tuple(coders), offsets, pca, {}, {}, full), jnp.asarray(x)


def test_stage_rows_are_the_stages_phi():
    """The kernel's projected tile coders give ``Stages.phi``'s rows (every stage at once)."""
    env, _ = envs_mjx.make("MountainCar3D")
    stages, x = _hand_stages(env, [1, 3])
    cfg = idrrl.resolve_static(_static())
    prog = ft.staged_program(cfg, env, stages)
    got = jax.jit(lambda x: jnp.stack(fp.stage_rows(prog, list(x.T))))(x)  # [K, N, T]
    want = jax.jit(jax.vmap(stages.phi))(x)  # [N, K, T]
    np.testing.assert_array_equal(np.asarray(got).transpose(1, 0, 2), np.asarray(want))
    assert len(np.unique(np.asarray(want)[:, 1])) > 8  # the states spread over many tiles


@pytest.mark.parametrize("strict", [False, True])
def test_rule_step_is_the_transfer_rule(strict):
    """``fp.rule_step`` on [B] lanes = ``transfer_step`` per lane over a random episode stream."""
    prog = fp.Program(None, (None,) * 3, 0, 0, 0, staged=True, rule=(0.5, 2, 3, 7, strict))
    rng = np.random.default_rng(0)
    B, n = 4, 60
    lanes = tuple(jnp.zeros((B,), jnp.int32) for _ in range(5))
    ref = Transfer(jnp.zeros((B, 5), jnp.int32))
    step = jax.jit(lambda r, u, d: fp.rule_step(prog, r, u, d))
    ref_step = jax.jit(jax.vmap(lambda t, u, d: transfer_step(t, u, d, 3, 0.5, 2, 3, 7, strict)))
    seen = 0
    for _ in range(n):
        unchanged, done = rng.random(B) < 0.6, rng.random(B) < 0.25
        lanes, frac, adv = step(lanes, jnp.asarray(unchanged), jnp.asarray(done))
        ref, f, a = ref_step(ref, jnp.asarray(unchanged), jnp.asarray(done))
        np.testing.assert_array_equal(np.asarray(adv), np.asarray(a))
        np.testing.assert_allclose(np.asarray(frac)[done], np.asarray(f)[done], rtol=1e-6)
        np.testing.assert_array_equal(np.stack(lanes, 1), np.asarray(ref.counts))
        seen += int(np.asarray(a).sum())
    assert seen >= 2  # the rule fired


def test_backend_resolution(monkeypatch):
    """auto: xla off a GPU; fused: the kernel; an option it does not implement: auto falls back
    to xla and fused raises a ConfigError naming the option, before any demonstration is drawn."""
    env, _ = envs_mjx.make("MountainCar3D")
    for algo, schema in (("idrrl", idrrl.STATIC_SCHEMA), ("drrl", drrl.STATIC_SCHEMA)):
        static = {k: v for k, v in _static().items() if k in schema}
        cfg = idrrl.resolve_static(dict(static, backend="auto"), schema)
        assert ql.resolve_backend(cfg, env, algo) == ("fused" if jax.default_backend() == "gpu" else "xla")
        assert ql.resolve_backend(dict(cfg, backend="fused"), env, algo) == "fused"
        assert ql.resolve_backend(dict(cfg, backend="xla"), env, algo) == "xla"
        bad = dict(cfg, one_dimensional=True)
        assert ql.resolve_backend(bad, env, algo) == "xla"
        with pytest.raises(ConfigError, match="one_dimensional"):
            ql.resolve_backend(dict(bad, backend="fused"), env, algo)
    # a key the kernel does not implement must keep its default (an option added to a schema later)
    cfg = idrrl.resolve_static(_static())
    monkeypatch.setattr(coverage, "IMPLEMENTED", coverage.IMPLEMENTED - {"patience"})
    assert coverage.unsupported(cfg, env, "idrrl") is None  # patience at its default
    assert "patience=3" in coverage.unsupported(dict(cfg, patience=3), env, "idrrl")
    monkeypatch.undo()
    # make_trainer refuses before collecting: these demonstrations would train for hours
    slow_demos = dict(kind="good", n_states=10, train_steps=10**9)
    for mod in (idrrl, drrl):
        static = {k: v for k, v in _static(demos=slow_demos).items() if k in mod.STATIC_SCHEMA}
        with pytest.raises(ConfigError, match="one_dimensional"):
            mod.make_trainer(dict(static, backend="fused", one_dimensional=True), env)


def _window_means(m, lo, hi):
    ret, end, n = (np.asarray(m[k]) for k in ("episode_return", "episode_end_step", "n_episodes"))
    out = []
    for i in range(len(n)):
        k = min(n[i], ret.shape[1])
        sel = (end[i, :k] > lo) & (end[i, :k] <= hi)
        out.append(ret[i, :k][sel].mean())
    return np.array(out)


@pytest.mark.slow
def test_idrrl_learning_curves_agree_with_xla():
    """20 seeds of IDRRL on MountainCar2D (stages d = 1, then the full state), fused program
    (its reference, equal to the kernel) vs the XLA program. Tolerance: per-seed mean returns of
    the first and last 12,000 steps differ between backends by less than 4 standard errors of
    the difference (Welch); both backends improve by more than 10 between those windows; the
    mean step of the stage switch differs by less than 4 standard errors."""
    env, p = envs_mjx.make("MountainCar2D")
    static = dict(
        total_steps=36_000, steps_per_update=12_000, n_tilings=16, tiles_per_dim=10, n_eval_episodes=0,
        max_episodes=1024, demos=dict(kind="random", n_states=2000, seed=0), diag_samples=0,
        unchanged_threshold=0.9, min_stage_episodes=5, max_stage_episodes=40,
    )  # fmt: skip
    cfg = idrrl.resolve_static(static)
    stages = build_stages(cfg, env, [1], full=True)
    keys = jax.random.split(jax.random.key(11), 20)
    hp = dict(alpha=0.5, gamma=0.99, epsilon=0.0, reuse_shift=0.0)
    out = {}
    for backend in ("xla", "fused"):
        tr = (
            idrrl.make_staged_trainer(cfg, env, stages)
            if backend == "xla"
            else ft.make_fused_staged_trainer(cfg, env, stages, impl="reference")
        )
        _, m = jax.jit(jax.vmap(train_from_trainer(tr), (0, None, None)))(keys, hp, p)
        out[backend] = m
    welch = lambda a, b: np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    for lo, hi in ((0, 12_000), (24_000, 36_000)):
        a, b = _window_means(out["xla"], lo, hi), _window_means(out["fused"], lo, hi)
        assert abs(a.mean() - b.mean()) < 4 * welch(a, b) + 1e-6, (lo, a.mean(), b.mean())
    for m in out.values():
        assert _window_means(m, 24_000, 36_000).mean() > _window_means(m, 0, 12_000).mean() + 10.0
    sw = {k: np.asarray(m["stage_switch_step"])[:, 0].astype(float) for k, m in out.items()}
    assert (sw["xla"] > 0).all() and (sw["fused"] > 0).all()  # every learner reached the full state
    assert abs(sw["xla"].mean() - sw["fused"].mean()) < 4 * welch(sw["xla"], sw["fused"]) + 1e-6


def test_padded_tilings_are_the_library_s():
    """10 tilings (Curran et al.'s code) run on 16 lanes: the first 10 are the library coder's
    tiles, the padding points at row 0 and is masked out of every read and add."""
    env, _ = envs_mjx.make("MountainCar3D")
    cfg = ql.resolve_static(dict(n_tilings=10, tiles_per_dim=10, table_size=128, table_layout="shared"))
    prog = ft.q_program(cfg, env)
    assert (prog.n_tilings, prog.tile_width) == (10, 16)
    obs = jax.random.uniform(jax.random.key(2), (64, 4), minval=-1.2, maxval=0.6) * jnp.array([1, 1, 0.06, 0.06])
    rows, want, real = jax.jit(
        lambda o: (
            fp.stage_rows(prog, list(o.T))[0],
            jax.vmap(ql.make_tile_coder(cfg, env).active_tiles)(o),
            fp.row_index(prog, jnp.zeros(64, jnp.int32), fp.stage_rows(prog, list(o.T))[0])[1],
        )
    )(obs)
    np.testing.assert_array_equal(np.asarray(rows)[:, :10], np.asarray(want))
    assert (np.asarray(rows)[:, 10:] == 0).all()
    assert np.asarray(real)[:, :10, : prog.n_actions].all() and not np.asarray(real)[:, 10:].any()


@pytest.mark.slow
def test_staged_kernel_lowers_to_triton():
    """IDRRL with Curran et al.'s code's options (10 tilings on 16 lanes, one shared table,
    episode budget, majority shaping, walls=clip) exports for CUDA as one Triton kernel: every
    primitive of the step has a Triton lowering (the interpreter does not check that)."""
    kw = dict(dims=[1], reuse_shaping=-0.1, episode_budget=20, n_tilings=10, table_layout="shared")
    cfg, stages = _stages("MountainCar3D", "idrrl", n_eval_episodes=0, **kw)  # 2 stages: d = 1, full
    env, p = _env("MountainCar3D", walls="clip")
    tr = ft.make_fused_staged_trainer(cfg, env, stages, impl="kernel")
    c = jax.vmap(tr.init, (0, None, None))(jax.random.split(jax.random.key(0), 4), HP, p)
    exp = jax.export.export(
        jax.jit(jax.vmap(tr.update, (0, None, None))),
        platforms=["cuda"],
        disabled_checks=[jax.export.DisabledSafetyCheck.custom_call("__gpu$xla.gpu.triton")],
    )(c, HP, p)
    assert exp.mlir_module().count("xla.gpu.triton") == 1


@pytest.mark.slow
def test_branches_change_nothing(monkeypatch):
    """The work in branches (``Program.branches``, the default: the reset's reads only when a seed
    ended, a stage's tile indices and reads only when a seed is at or past it) gives the same run
    as computing it all, masked, at every step: 2,000 steps of the plain-JAX reference with resets,
    stage switches and majority shaping. Under the reference's vmap over seeds a cond is a select of
    both branches, so this checks the skipped branch's values; the kernel, whose conds stay conds
    (counted here), equals the reference in ``test_idrrl_kernel_equals_reference``."""
    import dataclasses

    kw = dict(dims=[1, 3], reuse_shaping=-0.1)
    on = _run("MountainCar3D", "reference", **kw)
    orig = ft.staged_program
    monkeypatch.setattr(ft, "staged_program", lambda *a, **k: dataclasses.replace(orig(*a, **k), branches=False))
    off = _run("MountainCar3D", "reference", **kw)
    _assert_equal_runs(off, on)
    assert (np.asarray(on[1]["n_episodes"]) >= 2000 // 60).all()
    cfg, stages = _stages("MountainCar3D", "idrrl", **kw)
    env, p = _env("MountainCar3D")
    cfg = dict(cfg, n_eval_episodes=0)

    def n_conds():
        tr = ft.make_fused_staged_trainer(cfg, env, stages, impl="interpret")
        c = jax.vmap(tr.init, (0, None, None))(jax.random.split(jax.random.key(0), 2), HP, p)
        return str(jax.make_jaxpr(jax.vmap(lambda x: tr.update(x, HP, p)))(c)).count(" cond[")

    masked = n_conds()
    monkeypatch.undo()
    # 3 stages: 2 stage branches for s', the reset branch and its own 2 stage branches
    assert n_conds() - masked == 2 + 1 + 2
