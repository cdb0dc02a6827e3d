"""Keepers learning independently in real Keepaway games (García et al. §7.1): each keeper's
rewards are the cycles since its own last decision, every keeper that decided gets a
terminal reward at the episode's end, and vmapped games equal single games; the study
end to end through the runner (summary format, curves, Figs. 13-17)."""

import json

import jax
import numpy as np
import pytest

from envs_mjx.keepaway import Keepaway
from jaxrl_hrc.studies.keepaway import learners, play

T = 400  # cycles: several random-play episodes


def _scan_game(env, params, learner, n_cycles):
    def run(key, lp):
        k0, k_run = jax.random.split(key)
        g = play.new_game(env, params, k0)

        def body(carry, k):
            g, lp = carry
            d = play.pending(env, params, g)
            g2, lp2, ended, _ = play.game_cycle(env, params, learner, k, g, lp)
            return (g2, lp2), (d.decide, d.holder, g.s.cycle, ended)

        (_, lp), trace = jax.lax.scan(body, (g, lp), jax.random.split(k_run, n_cycles))
        return lp, trace

    return run


@pytest.fixture(scope="module")
def played():
    env = Keepaway(3, 2)
    params = env.default_params()
    run = _scan_game(env, params, learners.recorder(3), T)
    buf = learners.recorder_init(3, env.n_features, 256)
    keys = jax.random.split(jax.random.PRNGKey(3), 2)
    both = jax.jit(jax.vmap(run, in_axes=(0, None)))(keys, buf)
    single = jax.jit(run)(keys[1], buf)
    return both, single


def _expected(trace):
    """Per keeper, (rewards in s, terminal flags) from the decision trace, by §7.1's rule."""
    decide, holder, cycle, ended = (np.asarray(x) for x in trace)
    last, out = {}, {k: ([], []) for k in range(3)}
    for d, h, c, e in zip(decide, holder, cycle, ended):
        if d:
            if h in last:
                out[h][0].append((c - last[h]) * 0.1)
                out[h][1].append(False)
            last[h] = c
        if e:
            for k, t in last.items():
                out[k][0].append((c + 1 - t) * 0.1)
                out[k][1].append(True)
            last = {}
    return out


@pytest.mark.slow
def test_each_keeper_is_rewarded_for_the_time_since_its_own_last_decision(played):
    (buf, trace), _ = played
    for game in range(2):
        tr = [x[game] for x in trace]
        assert int(np.asarray(tr[3]).sum()) >= 2  # episodes ended inside the window
        want = _expected(tr)
        for k in range(3):
            got = learners.tuples_of(buf, game, k)
            np.testing.assert_allclose(got["r"], want[k][0], rtol=1e-5)
            np.testing.assert_array_equal(got["terminal"], want[k][1])
            # a non-terminal tuple's next state is the keeper's next decision state
            nxt = ~got["terminal"][:-1]
            np.testing.assert_allclose(got["s2"][:-1][nxt], got["s"][1:][nxt])
        rewards = np.concatenate([want[k][0] for k in range(3)])
        assert np.any(np.isclose(rewards, 0.1)) and np.any(rewards > 0.5)  # holds and passes


@pytest.mark.slow
def test_vmapped_games_equal_single_games(played):
    (buf, trace), (buf1, trace1) = played
    for a, b in zip(trace, trace1):
        np.testing.assert_array_equal(np.asarray(a)[1], np.asarray(b))
    for name in buf:
        np.testing.assert_allclose(np.asarray(buf[name])[1], np.asarray(buf1[name]), rtol=1e-6, atol=1e-6)


@pytest.mark.slow
def test_study_end_to_end_writes_the_summary_curves_and_figures(tmp_path):
    from jaxrl_hrc.engine.runner import run_config

    overrides = [
        "variants=[always_hold,cmac,vqql,srl2_j48,evolution]",
        "runs=2",
        "hours=0.02",
        "curve_points=2",
        "final_points=1",
        "explore.hours=0.02",
        "explore.capacity=500",
        "vqql.n_centroids=8",
        "srl2.iters=2",
        "srl2.min_samples_leaf=5",
        "srl2.max_leaf_nodes=16",
        "evolution.hours=0.02",
        "evolution.population=4",
        "evolution.n_elite=1",
        "evolution.episodes=1",
        "games_per_run=2",
        "single_game=[cmac]",
    ]
    summary = run_config("configs/quick/keepaway.yaml", tmp_path, overrides=overrides, show_progress=False)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    names = ["always_hold", "cmac", "vqql", "srl2_j48", "evolution", "cmac_1game"]
    assert [r["variant"] for r in on_disk["runs"]] == names
    assert on_disk["runs"] == json.loads(json.dumps(summary["runs"]))
    for r in on_disk["runs"]:
        assert r["n_seeds"] == 2 and 1.0 < r["final_return_mean"] < 60.0  # seconds per episode
        want = 0.01 if r["variant"] == "cmac_1game" else 0.02  # one game of two: half the play
        assert r["extra"]["hours_trained"] >= want - 1e-9
    curves = json.loads((tmp_path / "curves.json").read_text())["curves"]
    assert np.shape(curves["cmac"]["duration"]) == (2, 2)
    np.testing.assert_allclose(curves["cmac_1game"]["hours"], np.asarray(curves["cmac"]["hours"]) / 2)
    assert np.shape(curves["vqql"]["duration"])[0] == 2 and curves["vqql"]["hours"][-1] > curves["cmac"]["hours"][-1]
    pngs = sorted(p.name for p in (tmp_path / "plots").glob("*.png"))
    assert pngs == ["fig13_vqql.png", "fig14_cmac.png", "fig15_srl2.png", "fig16_evolution.png", "fig17_summary.png"]
