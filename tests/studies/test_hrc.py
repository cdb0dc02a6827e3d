"""The Haslum 2019 ball-table suite: regime table, grid evaluation, relative figures, the suite end to end."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envs_mjx.ball_table import BallTable
from jaxrl_hrc.algos.ppo import networks as nets
from jaxrl_hrc.algos.ppo.normalize import obs_norm_init
from jaxrl_hrc.algos.ppo.policy import PolicyParams, act
from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.studies.hrc import grid_eval
from jaxrl_hrc.studies.hrc.plots import binned_curve
from jaxrl_hrc.studies.hrc.regimes import by_group, regime, suite_regimes
from jaxrl_hrc.studies.hrc.suite import run_suite
from jaxrl_hrc.studies.hrc.suite_config import load_suite, parse_suite
from jaxrl_hrc.studies.hrc.summary import relative_figures, split_returns


def test_regime_table_matches_thesis_4_3():
    # §4.3.2 ranges, P, D and v (rad/s) as (lo, hi)
    assert regime("one", 3).ranges == {"P": (1.0, 1.0), "D": (0.2, 0.2), "v": (1.0, 1.0)}
    assert regime("good", 2).ranges == {"P": (0.905, 1.135), "D": (0.15, 0.25), "v": (-1.5, 1.5)}
    assert regime("all", 6).ranges == {"P": (0.1, 1.25), "D": (0.1, 1.1), "v": (-1.5, 1.5)}
    assert regime("bad", 4).ranges == {"P": (0.1, 0.33), "D": (0.15, 0.25), "v": (-1.5, 1.5)}
    none = regime("none", 5)
    assert none.ranges["P"] == (0.0, 0.0) and none.ranges["D"] == (0.0, 0.0) and not none.with_collaborator
    rr, mi = regime("robot_robot", 2), regime("more_info_text", 3)  # fixed at 5 DOF whatever is asked
    assert (rr.dof, rr.mode, rr.obs, rr.with_collaborator) == (5, "robot_robot", "full", False)
    # §4.3.4's text: P = 1, D = 0.2; the Fig. 5.17 caption: the good ranges
    assert (mi.dof, mi.mode, mi.obs, mi.ranges) == (5, "single", "full", regime("one", 5).ranges)
    fig = regime("more_info", 2)
    assert (fig.dof, fig.mode, fig.obs, fig.ranges) == (5, "single", "full", regime("good", 5).ranges)
    assert [r for r in ("none", "one", "good", "all", "bad") if regime(r, 2).trains_v_range] == ["good", "all", "bad"]
    assert fig.trains_v_range and not mi.trains_v_range
    assert regime("good", 2).env_params == {
        "P_lo": 0.905,
        "P_hi": 1.135,
        "D_lo": 0.15,
        "D_hi": 0.25,
        "v_lo": -1.5,
        "v_hi": 1.5,
    }
    full = suite_regimes(
        ["none", "one", "good", "all", "bad", "robot_robot", "more_info_text", "more_info"], [2, 3, 4, 5, 6]
    )
    assert len(full) == 28
    groups = by_group(full)  # one jit per DOF (5 regimes each) + robot_robot + the two more_info
    assert {k: len(v) for k, v in groups.items()} == {
        "dof2": 5,
        "dof3": 5,
        "dof4": 5,
        "dof5": 5,
        "dof6": 5,
        "robot_robot_dof5": 1,
        "full_obs_dof5": 2,
    }
    with pytest.raises(ConfigError, match="regimes: unknown regime 'great'"):
        regime("great", 2)


@pytest.mark.slow
def test_none_as_pd_with_zero_gains_equals_static_collaborator():
    """The ``none`` regime runs in the PD env with P = D = 0; same physics as collaborator='static'."""
    pd_env, static_env = BallTable(dof=2, collaborator="pd"), BallTable(dof=2, collaborator="static")
    prm = pd_env.default_params().replace(**regime("none", 2).env_params)
    actions = jax.random.uniform(jax.random.PRNGKey(3), (15, 2), minval=-1, maxval=1)

    def roll(env):
        def run(key):
            _, s = env.reset(key, prm)

            def body(s, a):
                obs, s, r, *_ = env.step(key, s, a, prm)
                return s, (obs, r)

            return jax.lax.scan(body, s, actions)[1]

        return jax.jit(run)(jax.random.PRNGKey(7))

    (o1, r1), (o2, r2) = roll(pd_env), roll(static_env)
    np.testing.assert_array_equal(np.asarray(o1), np.asarray(o2))
    np.testing.assert_array_equal(np.asarray(r1), np.asarray(r2))


def _policies(env, params, n):
    """``n`` random (untrained) PPO policies stacked on a leading axis, without a vmapped init."""
    config = nets.NetConfig.for_env(env, params)
    one = [
        PolicyParams(nets.init_networks(jax.random.PRNGKey(i), config)["policy"], obs_norm_init(config.obs_dim), config)
        for i in range(n)
    ]
    # larger weights so the untrained policies actually move the grip
    return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs) * 3.0 if xs[0].ndim == 2 else jnp.stack(xs), *one)


@pytest.mark.slow
def test_grid_eval_equals_independent_per_cell_loop():
    env = BallTable(dof=3, collaborator="pd")
    params = env.default_params().replace(max_steps=25)
    policies = _policies(env, params, 2)
    cells = grid_eval.grid_cells([0.1, 1.25], [1.1], [grid_eval.ALONE])
    got = grid_eval.evaluate_cells(env, params, policies, cells, 1.0, trials=2, seed=5)
    assert got.shape == (2, 3, 2)

    # reference: plain Python loop over policy, cell and trial, one jitted step at a time
    step = jax.jit(env.step)
    reset = jax.jit(env.reset)
    pick = jax.jit(lambda pol, obs: act(pol, obs, jax.random.PRNGKey(0), True))
    want = np.zeros_like(got)
    for b in range(2):
        pol = jax.tree_util.tree_map(lambda x: x[b], policies)
        for c, (p, d) in enumerate(cells):
            prm = params.replace(P_lo=p, P_hi=p, D_lo=d, D_hi=d, v_lo=1.0, v_hi=1.0)
            for t, key in enumerate(jax.random.split(jax.random.PRNGKey(5), 2)):
                obs, state = reset(key, prm)
                for k in jax.random.split(key, params.max_steps):
                    obs, state, r, term, _, _ = step(k, state, pick(pol, obs), prm)
                    want[b, c, t] += float(r)
                    if bool(term):
                        break
    # the same simulations in other batch shapes: float32 rounding of the Fetch model's solver
    # differs by up to 5e-5 relative over 25 steps (seen with mujoco-mjx 3.17.0)
    np.testing.assert_allclose(got, want, rtol=2e-4, atol=1e-4)
    assert np.ptp(got) > 0.1  # the cells and policies really differ


@pytest.mark.slow
def test_grid_eval_sampled_actions_keep_the_env_keys():
    """deterministic=False samples the Gaussian with keys of its own: a vanishing log-std gives
    the greedy returns (same starts, same collaborator), a wide one other returns."""
    env = BallTable(dof=3, collaborator="pd")
    params = env.default_params().replace(max_steps=25)
    policies = _policies(env, params, 2)
    cells = grid_eval.grid_cells([0.1, 1.25], [1.1], [grid_eval.ALONE])
    greedy = grid_eval.evaluate_cells(env, params, policies, cells, 1.0, trials=2, seed=5)
    sampled = jax.jit(grid_eval.make_cell_returns(env, params, grid_eval.sampled_act))
    keys = grid_eval.start_keys(2, 5)

    def with_log_std(value):
        net = dict(policies.net, log_std=jnp.full_like(policies.net["log_std"], value))
        return np.asarray(sampled(policies.replace(net=net), cells, 1.0, keys))

    np.testing.assert_allclose(with_log_std(-30.0), greedy, rtol=1e-5, atol=1e-4)
    assert np.max(np.abs(with_log_std(0.5) - greedy)) > 0.05


def test_grid_cells_order_and_shared_start_keys():
    """The section 5.1 grid: P slowest, then the extra (robot alone) cells; every cell shares
    the same episode keys."""
    p, d = grid_eval.grid_values()
    assert (p[0], p[-1], len(p), d[0], d[-1], len(d)) == (0.1, 1.25, 10, 0.1, 1.1, 10)
    cells = grid_eval.grid_cells([0.1, 1.25], [0.2, 1.1], [grid_eval.ALONE])
    np.testing.assert_array_equal(cells, [[0.1, 0.2], [0.1, 1.1], [1.25, 0.2], [1.25, 1.1], [0.0, 0.0]])
    assert grid_eval.grid_cells([0.5], [0.5]).shape == (1, 2)
    keys = np.asarray(grid_eval.start_keys(3, seed=5))
    np.testing.assert_array_equal(keys, np.asarray(grid_eval.start_keys(3, seed=5)))
    assert keys.shape[0] == 3 and len({tuple(k) for k in keys}) == 3
    assert not np.array_equal(keys, np.asarray(grid_eval.start_keys(3, seed=6)))


def test_binned_learning_curve_by_hand():
    """Mean return per env-step bin per seed, then mean and s.e. over the seeds that have it."""
    steps = np.array([10, 20, 60, 70, 90, 100])
    returns = np.array([1.0, 3.0, 10.0, 4.0, 6.0, 8.0])
    seeds = np.array([0, 0, 0, 1, 1, 1])
    x, mean, sem = binned_curve(steps, returns, seeds, n_bins=2)
    np.testing.assert_allclose(x, [25.0, 75.0])
    # bin 0: seed 0 only (mean 2); bin 1: seed 0 has 10, seed 1 has mean(4, 6, 8) = 6
    np.testing.assert_allclose(mean, [2.0, 8.0])
    np.testing.assert_allclose(sem, [0.0, 2.0 / np.sqrt(2)])


def test_relative_figures_by_hand():
    pd = np.array([[100.0, 200.0], [300.0, 50.0]])
    seeds = np.array([[[110.0, 190.0], [300.0, 70.0]], [[130.0, 170.0], [310.0, 50.0]]])
    f = relative_figures(seeds, pd)
    np.testing.assert_allclose(f["mean"], [[120, 180], [305, 60]])
    np.testing.assert_allclose(f["relative"], [[20, -20], [5, 10]])
    np.testing.assert_array_equal(f["improved"], [[True, False], [True, True]])
    assert f["frac_improved"] == 0.75
    np.testing.assert_allclose(f["frac_improved_per_seed"], [0.5, 0.5])  # ties (300 = 300, 50 = 50) are not gains
    np.testing.assert_allclose(f["sem"], np.abs(seeds[0] - seeds[1]) / 2)
    assert (f["mean_return"], f["min_return"], f["max_return"]) == (166.25, 60.0, 305.0)
    # evaluation layout: [regime x seed, grid cells + alone cell, trials]
    r = np.arange(2 * 3 * (4 + 1) * 2).reshape(6, 5, 2)
    parts = split_returns(r, n_regimes=2, seeds=3, n_p=2, n_d=2)
    np.testing.assert_array_equal(parts[1][0][2, 1, 0], r[5, 2])  # regime 1, seed 2, cell (P1, D0)
    np.testing.assert_array_equal(parts[0][1], r[:3, 4])


def test_suite_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"^eval\.trials: expected int in \[1, inf\], got 0$"):
        parse_suite({"eval": {"trials": 0}})
    with pytest.raises(ConfigError, match=r"^ppo\.static\.num_env: unknown key"):
        parse_suite({"ppo": {"static": {"num_env": 4}}})
    with pytest.raises(ConfigError, match=r"^regimes: expected items among"):
        parse_suite({"regimes": ["none", "some"]})
    with pytest.raises(ConfigError, match=r"^dofs: expected list of int with values in \[2, 6\], got 7"):
        parse_suite({"dofs": [2, 7]})
    with pytest.raises(ConfigError, match=r"^env\.robot: expected one of"):
        parse_suite({"env": {"robot": "ur5"}})
    with pytest.raises(ConfigError, match=r"^eval\.curve_starts"):
        parse_suite({"eval": {"curve_starts": 0}})
    with pytest.raises(ConfigError, match=r"^run\.precompile: expected one of"):
        parse_suite({"run": {"precompile": "yes"}})
    for name in ("configs/hrc_suite.yaml", "configs/quick/hrc_suite.yaml"):
        load_suite(name)


TINY = {
    "experiment": "hrc_tiny",
    "seeds": 2,
    "dofs": [2],
    "regimes": ["none", "one", "bad"],
    "ppo": {
        "static": {
            "total_steps": 256,
            "num_envs": 4,
            "num_steps": 32,
            "num_epochs": 1,
            "num_minibatches": 2,
            "hidden": [16],
            "max_episodes": 64,
            "n_eval_episodes": 0,
            "normalize_reward": True,
            "snapshot_every": 1,
        }
    },
    "env": {"robot": "mocap"},  # the CPU-cheaper model; the suite's code does not depend on it
    "eval": {"n_p": 2, "n_d": 3, "trials": 2, "v_extra": [1.5], "curve_starts": 2},
    "run": {"chunks": 2, "plots": True, "precompile": "on"},  # the GPU's way, on the CPU
}


@pytest.mark.slow
def test_suite_writes_well_formed_hrc_json_and_resumes(tmp_path, capsys):
    cfg = parse_suite(TINY)
    # the PD-alone grid alone first (as scripts/gpu/experiments_a.sh does before its processes)
    assert run_suite(cfg, tmp_path, show_progress=False, pd_alone_only=True) is None
    pd_file = tmp_path / "eval" / "pd_alone.npz"
    assert pd_file.exists() and not (tmp_path / "train").exists() and not (tmp_path / "hrc.json").exists()
    pd_written = pd_file.stat().st_mtime_ns
    capsys.readouterr()
    summary = run_suite(cfg, tmp_path, show_progress=False)
    first_out = capsys.readouterr().out
    assert pd_file.stat().st_mtime_ns == pd_written  # reused, not recomputed
    on_disk = json.loads((tmp_path / "hrc.json").read_text())
    assert on_disk["runs"] == json.loads(json.dumps(summary["runs"]))
    assert [r["variant"] for r in on_disk["runs"]] == ["none", "one", "bad"]
    pd = np.asarray(on_disk["pd_alone"]["grid_return_mean"])
    assert pd.shape == (2, 3) and np.all((pd >= 0) & (pd <= 400))
    for run in on_disk["runs"]:
        ex = run["extra"]
        assert run["n_seeds"] == 2 and ex["dof"] == 2 and ex["trials_per_cell"] == 2
        grid, rel = np.asarray(ex["grid_return_mean"]), np.asarray(ex["grid_relative_mean"])
        assert grid.shape == rel.shape == (2, 3)
        np.testing.assert_allclose(rel, grid - pd, atol=2e-3)
        assert ex["frac_cells_improved"] == pytest.approx(np.mean(grid > pd))
        assert ex["return_min"] <= ex["return_mean"] <= ex["return_max"]
        assert run["final_return_mean"] == pytest.approx(grid.mean(), abs=1e-2)
        assert len(ex["alone_returns"]) == 2 and np.isfinite(run["auc_mean"])
        # the evaluation curve: initial policy and after each of the 2 updates (128 env steps each)
        c = ex["eval_curve"]
        assert c["steps"] == [0, 128, 256] and np.asarray(c["seed_curves"]).shape == (2, 3)
        assert c["initial_mean"] == pytest.approx(np.mean(np.asarray(c["seed_curves"])[:, 0]), abs=2e-3)
        # bad, trained over v in [-1.5, 1.5], is on the grid at v = 1.5 too
        assert ("v_extra" in ex) == (run["variant"] == "bad")
    vx = on_disk["runs"][2]["extra"]["v_extra"]
    assert vx["v"] == [1.5] and np.asarray(vx["grid_return_mean"]).shape == (1, 2, 3)
    pd_fast = np.asarray(on_disk["pd_alone"]["v_extra"]["grid_return_mean"])  # PD alone at v = 1.5
    assert pd_fast.shape == (1, 2, 3) and vx["pd_alone_return_mean"][0] == pytest.approx(pd_fast.mean())
    # none's curve ends with the final policy, human still (P = D = 0, v = 1) from the grid's two
    # starts (curve_starts = trials, same seed): the alone cell's episodes, in another batch shape
    # (float32 rounding, 8e-5 relative seen) and rounded to 3 decimals in hrc.json
    none = on_disk["runs"][0]["extra"]
    np.testing.assert_allclose(
        np.asarray(none["eval_curve"]["seed_curves"])[:, -1],
        np.asarray(none["alone_returns"]).mean(-1),
        rtol=2e-4,
        atol=2e-3,
    )
    assert (tmp_path / "plots" / "eval_curves_one.png").stat().st_size > 1000
    for kind in ("heatmaps", "distributions", "learning_curves"):
        assert (tmp_path / "plots" / f"{kind}_one.png").stat().st_size > 1000
    # the same start positions as the PD-alone baseline script: PD alone, robot still
    from scripts.ball_table_pd_baseline import run_grid

    ret, *_ = run_grid(on_disk["pd_alone"]["P"], on_disk["pd_alone"]["D"], 2, robot=cfg.env["robot"])
    # the same simulations in other batch shapes: float32 returns of ~300 over 400 steps differ in
    # rounding (7e-6 relative seen with the 2026-12-17 wheels), and hrc.json keeps 3 decimals
    np.testing.assert_allclose(ret.mean(-1), pd, rtol=2e-5, atol=2e-3)
    # the policies evaluated are those the sweep trained: the checkpoints' final carries
    from jaxrl_hrc.studies.hrc.suite import final_policies
    from jaxrl_hrc.studies.hrc.suite_config import group_experiment

    exp = group_experiment(cfg, "dof2", suite_regimes(cfg.regimes, cfg.dofs))
    policies, env, params = final_policies(exp, tmp_path / "train" / "dof2")
    assert jax.tree_util.tree_leaves(policies.net)[0].shape[0] == 6  # 3 regimes x 2 seeds
    # greedy vs sampled over the same grid: the greedy half reproduces the suite's own numbers
    from scripts.hrc_eval_modes import main as eval_modes

    assert (
        eval_modes(
            [
                str(tmp_path),
                "--group",
                "dof2",
                "--regimes",
                "one",
                "--trials",
                "2",
                "--out",
                str(tmp_path / "modes.json"),
            ]
        )
        == 0
    )
    modes = json.loads((tmp_path / "modes.json").read_text())
    one = next(r for r in on_disk["runs"] if r["variant"] == "one")
    assert modes["regimes"]["one"]["greedy"]["grid_mean"] == pytest.approx(one["final_return_mean"], abs=1e-3)
    assert modes["pd_alone_grid_mean"] == pytest.approx(pd.mean(), abs=1e-3)
    assert 0 <= modes["regimes"]["one"]["sampled"]["grid_mean"] <= 400
    # rerun: nothing is trained or evaluated again, the numbers are identical
    capsys.readouterr()
    again = run_suite(cfg, tmp_path, show_progress=False)
    assert "train_dof2: finished earlier, skipped" in capsys.readouterr().out
    assert again["runs"] == summary["runs"]
    # the stage times are those of the run that did the work, not of the rerun that skipped it
    assert set(summary["stages_s"]) == {"pd_alone", "train_dof2", "eval_dof2", "eval_dof2_curves", "eval_dof2_v_extra"}
    assert summary["missing_stages"] == {} and summary["missing_groups"] == []
    # the evaluation programs compiled while the group trained were the ones used
    assert "precompile" not in first_out and "did not fit" not in first_out
    assert all(t > 0 for t in summary["stages_s"].values())
    assert again["stages_s"] == summary["stages_s"] and "train_dof2" not in again["this_run_s"]
    # assemble only (e.g. on a CPU after a GPU run): a group without results is listed, not trained
    import shutil

    cfg_more = parse_suite(dict(TINY, regimes=["none", "one", "bad", "more_info_text"]))
    capsys.readouterr()
    partial = run_suite(cfg_more, tmp_path, show_progress=False, assemble_only=True)
    assert "not finished, left out (assemble only)" in capsys.readouterr().out
    assert partial["missing_groups"] == ["full_obs_dof5"] and partial["runs"] == summary["runs"]
    # evaluations made with other eval settings are not reused (assemble only: nothing to show)
    other_eval = parse_suite(dict(TINY, eval=dict(TINY["eval"], trials=3)))
    with pytest.raises(FileNotFoundError, match="eval settings"):
        run_suite(other_eval, tmp_path, show_progress=False, assemble_only=True)
    # a run cut after the grid stage: the assembly reports the group without the later stages
    (tmp_path / "eval" / "dof2_v_extra.npz").unlink()
    cut = run_suite(cfg, tmp_path, show_progress=False, assemble_only=True)
    assert cut["missing_stages"] == {"dof2": ["v_extra"]}
    assert [r["variant"] for r in cut["runs"]] == ["none", "one", "bad"] and "v_extra" not in cut["runs"][2]["extra"]
    assert cut["runs"][2]["extra"]["eval_curve"] == on_disk["runs"][2]["extra"]["eval_curve"]
    # groups only (a process beside others): no hrc.json written; only the missing stage is redone
    (tmp_path / "hrc.json").unlink()
    grid_written = (tmp_path / "eval" / "dof2.npz").stat().st_mtime_ns
    assert run_suite(cfg, tmp_path, show_progress=False, groups_only=True) is None
    assert (tmp_path / "eval" / "dof2_v_extra.npz").exists() and not (tmp_path / "hrc.json").exists()
    assert (tmp_path / "eval" / "dof2.npz").stat().st_mtime_ns == grid_written
    shutil.rmtree(tmp_path / "train" / "dof2")
    assert run_suite(cfg_more, tmp_path, show_progress=False, assemble_only=True)["runs"] == []


def test_eval_files_are_reused_only_for_their_fingerprint(tmp_path, capsys):
    from jaxrl_hrc.studies.hrc.suite import _save_npz, eval_fingerprint, load_current

    cfg = parse_suite(TINY)
    train = tmp_path / "train"
    train.mkdir()
    (train / "config.yaml").write_text("static: {total_steps: 1000}\n")
    fp = eval_fingerprint(cfg, train)
    path = tmp_path / "g.npz"
    assert load_current(path, fp) is None  # no file yet
    _save_npz(path, returns=np.arange(3.0), curves=np.ones(2), fingerprint=fp, wall_s=1.0)
    found = load_current(path, fp)
    assert set(found) == {"returns", "curves"}
    np.testing.assert_array_equal(found["returns"], np.arange(3.0))
    # each stage depends on its own eval keys: the curves' starts change the curves only
    more_starts = parse_suite(dict(TINY, eval=dict(TINY["eval"], curve_starts=3)))
    assert eval_fingerprint(more_starts, train) == fp
    assert eval_fingerprint(more_starts, train, "curves") != eval_fingerprint(cfg, train, "curves")
    assert eval_fingerprint(cfg, train, "v_extra") != fp
    # another eval setting, or the group retrained with another config: not reused
    assert load_current(path, eval_fingerprint(parse_suite(dict(TINY, eval=dict(TINY["eval"], seed=1))), train)) is None
    (train / "config.yaml").write_text("static: {total_steps: 2000}\n")
    assert eval_fingerprint(cfg, train) != fp and load_current(path, eval_fingerprint(cfg, train)) is None
    assert eval_fingerprint(cfg) != fp  # the PD-alone grid depends on the eval settings only
    # and on the robot model
    fetch = parse_suite(dict(TINY, env={"robot": "fetch"}))
    assert eval_fingerprint(fetch) != eval_fingerprint(cfg)
    # a file without a fingerprint is not reused, and said so
    _save_npz(path, returns=np.ones(2))
    capsys.readouterr()
    assert load_current(path, fp) is None
    assert "not reused" in capsys.readouterr().out
