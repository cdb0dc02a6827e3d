"""Keeper learners on tiny data: CMAC-QL's tiles and α / 416 step, VQQL's cells, 2SRL's leaves,
the SMDP terminal updates, the recorder, evolution's selection, and the config's errors."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envs_mjx.keepaway import features
from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.studies.keepaway import config, evolve, learners, play

A, N = 3, 3
LOW, HIGH = features.feature_bounds(3, 2, 25.0, 25.0)


def _obs(seed):
    return jnp.asarray(np.random.default_rng(seed).uniform(LOW, HIGH), jnp.float32)


@pytest.fixture(scope="module")
def coder():
    return learners.cmac_coder(3, 2, 25.0, 25.0, 32, 6, 11, 18)


def test_cmac_tilings_are_table5s(coder):
    assert coder.n_active == 13 * 32  # 416 active tiles per action
    assert coder.tiles_per_dim == (6,) * 5 + (11,) * 6 + (18,) * 2
    # Table 5's nominal count is 32 x 132 = 4224 tiles per action; each offset tiling needs its
    # partial edge tile too, so the dense table has 32 x (132 + 13)
    assert coder.n_features == 32 * (132 + 13)
    widths = (np.asarray(coder.high) - np.asarray(coder.low)) / np.asarray(coder.tiles_per_dim)
    np.testing.assert_allclose(widths[[0, 5, 11]], [17.6777 / 6, 35.3553 / 11, 10.0], rtol=1e-4)


@pytest.mark.slow  # compiles the tile coder and the learner: seconds on a busy 2-core CPU
def test_cmac_step_is_alpha_over_active_tiles_and_bootstraps_unless_terminal(coder):
    ln = learners.cmac(coder, A, 0.125, 1.0, 1e-4)
    q_of = lambda lp, k, o: jnp.sum(lp["q"][k][coder.active_tiles(o)], axis=0)

    @jax.jit
    def scenario(lp, s, s2):  # one compile for the whole story
        lp1 = ln.learn(lp, 2, s, 1, 4.0, s2, True, True)
        lp2 = ln.learn(lp1, 2, s2, 1, 1.0, s, False, True)
        end = ln.learn(lp1, 2, s2, 1, 1.0, s, True, True)
        same = ln.learn(lp1, 2, s2, 1, 1.0, s, False, False)
        greedy = ln.act(lp2, 2, jax.random.PRNGKey(0), s, 0, 0.0)
        explore = jax.vmap(lambda k: ln.act(lp2, 2, k, s, 0, 1.0))(jax.random.split(jax.random.PRNGKey(1), 40))
        qs = [q_of(lp1, 2, s), q_of(lp1, 2, s2), q_of(lp2, 2, s2), q_of(end, 2, s2)]
        return lp1["q"], same["q"], qs, greedy, explore

    q1, same, (q1_s, q1_s2, q2_s2, qe_s2), greedy, explore = scenario(learners.cmac_init(coder, N, A), _obs(0), _obs(1))
    assert float(q1_s[1]) == pytest.approx(0.125 * 4.0, rel=1e-5)  # 416 tiles x α/416 x δ
    assert float(jnp.abs(q1[:2]).sum()) == 0.0  # other keepers untouched
    assert float(jnp.abs(q1[2][:, [0, 2]]).sum()) == 0.0  # other actions untouched
    # s2 shares some 1-D tiles with s: Q(s', 1) at s' = s2 moves by α δ from where generalisation
    # put it, δ = r + max_a Q(s, a) - Q(s', 1) (bootstrapped: not terminal)
    before, boot = float(q1_s2[1]), float(q1_s.max())
    assert float(q2_s2[1]) == pytest.approx(before + 0.125 * (1.0 + boot - before), rel=1e-4)
    assert float(qe_s2[1]) == pytest.approx(before + 0.125 * (1.0 - before), rel=1e-4)  # terminal
    np.testing.assert_array_equal(np.asarray(same), np.asarray(q1))  # masked: no change
    assert int(greedy) == 1 and set(np.asarray(explore).tolist()) == {0, 1, 2}  # explore = 1: uniform


def test_vqql_updates_the_cell_of_the_nearest_standardised_centroid():
    ln = learners.vqql(0.125, 1.0, 1e-4)
    cent = jnp.asarray(np.random.default_rng(0).normal(size=(N, 8, 13)), jnp.float32)
    mean, std = jnp.full((N, 13), 5.0), jnp.full((N, 13), 2.0)
    lp = {"centroids": cent, "mean": mean, "std": std, "q": jnp.zeros((N, 8, A))}
    s = mean[1] + std[1] * cent[1, 5] + 0.01  # next to centroid 5 of keeper 1
    lp = jax.jit(ln.learn)(lp, 1, s, 2, 2.0, s, True, True)
    q = np.asarray(lp["q"])
    assert q[1, 5, 2] == pytest.approx(0.25) and np.count_nonzero(q) == 1


def test_srl2_learner_uses_one_leaf_per_action():
    ln = learners.srl2("srl2_m5", 0.5, 1.0, 1e-4)
    inf = np.inf
    # action 0 splits on feature 0 at 1.0, action 1 on feature 1 at 2.0, action 2 has one leaf
    lo = np.full((N, A, 2, 13), inf, np.float32)
    hi = np.full((N, A, 2, 13), -inf, np.float32)
    for k in range(N):
        lo[k, :, 0], hi[k, :, 0] = -inf, inf
        hi[k, 0, 0, 0], lo[k, 0, 1], hi[k, 0, 1], lo[k, 0, 1, 0] = 1.0, -inf, inf, 1.0
        hi[k, 1, 0, 1], lo[k, 1, 1], hi[k, 1, 1], lo[k, 1, 1, 1] = 2.0, -inf, inf, 2.0
    q0 = np.array([[1.0, 2.0, 3.0], [10.0, 20.0, 0.0]], np.float32)
    lp = {"lo": jnp.asarray(lo), "hi": jnp.asarray(hi), "q": jnp.asarray(np.stack([q0] * N))}
    s = jnp.zeros(13).at[0].set(1.5)  # action 0: leaf 1; action 1: leaf 0; action 2: leaf 0
    assert int(jax.jit(ln.act)(lp, 0, jax.random.PRNGKey(0), s, 0, 0.0)) == 0  # Q = (10, 2, 3)
    lp2 = jax.jit(ln.learn)(lp, 0, s, 1, 4.0, s, True, True)  # Q(s, 1) = 2 + 0.5 (4 - 2) = 3
    assert float(lp2["q"][0, 0, 1]) == pytest.approx(3.0) and float(lp2["q"][0, 1, 1]) == 20.0


def test_finish_gives_every_keeper_that_decided_its_terminal_reward():
    calls = []

    def learn(lp, k, s, a, r, s2, terminal, mask):
        calls.append(k)
        return {"r": lp["r"].at[k].add(jnp.where(mask & terminal, r, 0.0))}

    ln = play.Learner("probe", None, learn)
    game = play.Game(None, jnp.zeros((N, 13)), jnp.array([2, -1, 0]), jnp.int32(0), jnp.int32(0))
    end_r = jnp.array([1.5, 9.0, 0.7])
    out = play.finish(ln, {"r": jnp.zeros(N)}, game, jnp.bool_(True), end_r)
    np.testing.assert_allclose(np.asarray(out["r"]), [1.5, 0.0, 0.7])  # keeper 1 never decided
    none = play.finish(ln, {"r": jnp.zeros(N)}, game, jnp.bool_(False), end_r)  # truncated: none
    assert float(none["r"].sum()) == 0.0 and calls == [0, 1, 2, 0, 1, 2]


def test_recorder_stores_masked_tuples_until_full():
    ln = learners.recorder(N)
    buf = learners.recorder_init(N, 13, 2)
    learn = jax.jit(ln.learn)
    for i in range(4):
        buf = learn(buf, 1, _obs(i), i % 3, float(i), _obs(i + 10), i == 3, i != 1)
    got = learners.tuples_of({k: v[None] for k, v in buf.items()}, 0, 1)
    assert int(buf["n"][1]) == 2 and int(buf["n"][0]) == 0
    np.testing.assert_allclose(got["r"], [0.0, 2.0])  # tuple 1 masked, tuple 3 past capacity
    np.testing.assert_allclose(got["s2"][1], np.asarray(_obs(12)))


@pytest.mark.slow  # compiles jax.random.choice and the mutations
def test_evolution_keeps_the_elite_and_never_picks_a_zero_fitness_parent():
    pop = jnp.arange(6.0)[:, None] * jnp.ones((6, 4))
    fit = jnp.array([0.0, 0.0, 5.0, 1.0, 0.0, 0.0])
    hp = {"sigma_soft": 0.0, "sigma_strong": 0.0, "p_strong": 0.0}
    new = np.asarray(jax.jit(evolve.proportional, static_argnums=3)(jax.random.PRNGKey(0), pop, fit, 1, hp))
    assert new[0, 0] == 2.0 and set(new[1:, 0].tolist()) <= {2.0, 3.0}
    fit = jnp.array([4.0, 1.0, 5.0, 3.0, 2.0, 4.5])  # the 2 best: individuals 2 and 5
    step = evolve.make_evolve(2, "elite")  # parents from the n_elite best only
    new = np.asarray(step(jax.random.PRNGKey(1), pop[None, None], fit[None, None], hp))[0, 0]
    assert new[:2, 0].tolist() == [2.0, 5.0] and set(new[2:, 0].tolist()) == {2.0, 5.0}
    games = evolve.to_games(jnp.arange(2 * 3 * 4 * 5.0).reshape(2, 3, 4, 5))  # [R, N, I, P]
    assert games.shape == (8, 3, 5) and float(games[5, 2, 0]) == float(((1 * 3 + 2) * 4 + 1) * 5)
    fit_g = jnp.arange(8 * 3.0).reshape(8, 3)
    assert float(evolve.fitness_of(fit_g, 2, 4)[1, 2, 1]) == float(fit_g[5, 2])


def test_network_learner_sums_rewards_and_uses_a_14_8_3_network():
    from envs_mjx.keepaway import Keepaway

    env = Keepaway(3, 2)
    pol = evolve.make_policy(env, env.default_params(), 8)
    assert (pol.n_in, pol.hidden, pol.n_actions) == (14, 8, 3)
    ln = evolve.network_learner(pol)
    lp = {"theta": jnp.zeros((N, pol.n_params)), "fit": jnp.zeros(N)}
    lp = ln.learn(ln.learn(lp, 2, None, 0, 1.5, None, False, True), 2, None, 0, 2.0, None, True, False)
    assert float(lp["fit"][2]) == 1.5 and float(lp["fit"][:2].sum()) == 0.0


@pytest.mark.parametrize(
    "raw,key",
    [
        ({"variants": ["cmac", "sarsa"]}, "variants.1"),
        ({"variants": ["cmac", "cmac"]}, "variants"),
        ({"evolution": {"population": 10, "n_elite": 10}}, "evolution.n_elite"),
        ({"curve_points": 3, "final_points": 4}, "final_points"),
        ({"srl2": {"n_classes": 1}}, "srl2.n_classes"),
        ({"td": {"epsilon": 0.1}}, "td.epsilon"),
        ({"evolution": {"selection": "tournament"}}, "evolution.selection"),
    ],
)
def test_config_errors_name_the_key(raw, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        config.parse({"kind": "keepaway", **raw})


def test_config_defaults_are_section_7s():
    cfg = config.parse({"kind": "keepaway"})
    assert cfg["td"] == {"alpha": 0.125, "gamma": 1.0, "anneal": 1e-4}
    assert cfg["vqql"]["n_centroids"] == 64 and cfg["srl2"]["n_classes"] == 88 and cfg["runs"] == 10
    assert (cfg["evolution"]["population"], cfg["evolution"]["episodes"], cfg["evolution"]["hidden"]) == (100, 5, 8)


def test_shared_sum_adds_up_the_updates_of_a_runs_games_from_the_same_parameters():
    def fn(lp, x):  # an update that depends on the parameters it starts from
        return {"q": lp["q"] + x * (1.0 + lp["q"])}, 10 * x

    lp = {"q": jnp.array([1.0, 2.0])}  # 2 runs
    x = jnp.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])  # 3 games per run
    new, out = jax.jit(lambda lp, x: play.shared(fn, lp, 3, x, merge="sum"))(lp, x)
    np.testing.assert_allclose(np.asarray(new["q"]), [1.0 + 2.0 * 6.0, 2.0 + 3.0 * 15.0])
    np.testing.assert_allclose(np.asarray(out), 10 * np.asarray(x))
    one, _ = play.shared(fn, {"q": jnp.arange(6.0)}, 1, x)  # one game per run: a plain vmap
    np.testing.assert_allclose(np.asarray(one["q"]), np.arange(6.0) + np.asarray(x) * (1.0 + np.arange(6.0)))
    np.testing.assert_array_equal(np.asarray(play.run_episodes(jnp.array([1, 2, 3, 0, 0, 5]), 3)), [6, 6, 6, 5, 5, 5])
    with pytest.raises(ValueError, match="merge"):
        play.shared(fn, lp, 3, x, merge="max")


def test_shared_mean_moves_a_row_by_the_mean_change_of_the_games_that_moved_it():
    def fn(lp, x):  # game x moves row x % 2 by x; x = 0 moves nothing
        return {"q": lp["q"].at[x % 2].add(jnp.where(x > 0, x, 0).astype(lp["q"].dtype))}, x

    lp = {"q": jnp.zeros((1, 2))}
    new, _ = play.shared(fn, lp, 4, jnp.array([0, 1, 3, 4]), merge="mean")  # row 1: games 1, 3; row 0: game 4
    np.testing.assert_allclose(np.asarray(new["q"]), [[4.0, 2.0]])


def test_shared_updates_keep_2srl_leaf_boxes_with_infinite_bounds():
    # 2SRL's boxes hold +-inf (unbounded sides, padded leaves): inf - inf was NaN, which sent
    # every state to leaf 0 once 2 or more games fed a run (its tables then never learned)
    ln = learners.srl2("srl2_m5", 0.5, 1.0, 1e-4)
    lo = np.full((N, A, 2, 13), np.inf, np.float32)
    hi = np.full((N, A, 2, 13), -np.inf, np.float32)
    lo[:, :, 0], hi[:, :, 0] = -np.inf, np.inf  # leaf 0: everything; leaf 1: padding
    lp = {"lo": jnp.asarray(lo)[None], "hi": jnp.asarray(hi)[None], "q": jnp.zeros((1, N, 2, A))}
    s = jnp.zeros((2, 13))
    fn = lambda p, s, r: (ln.learn(p, 0, s, 1, r, s, True, True),)
    for merge, q in (("sum", 3.0), ("mean", 1.5)):  # 0.5 x 2 + 0.5 x 4, and their mean
        (new,) = jax.jit(lambda lp, s, r: play.shared(fn, lp, 2, s, r, merge=merge))(lp, s, jnp.array([2.0, 4.0]))
        np.testing.assert_array_equal(np.asarray(new["lo"]), np.asarray(lp["lo"]))
        np.testing.assert_array_equal(np.asarray(new["hi"]), np.asarray(lp["hi"]))
        assert float(new["q"][0, 0, 0, 1]) == pytest.approx(q)


def _summary(**finals):
    runs = [{"variant": v, "final_return_mean": f, "extra": {"initial_return_mean": 7.0}} for v, f in finals.items()]
    return {"runs": runs}


def test_claims_verdicts_follow_the_tolerance_and_the_ranking():
    from jaxrl_hrc.studies.keepaway import claims

    rows = {r["id"]: r for r in claims.check(_summary(cmac=24.0, vqql=25.0, srl2_m5=10.0, evolution=16.5))}
    assert rows["cmac_final"]["holds"] is True and rows["cmac_best"]["holds"] is False  # vqql is higher
    assert rows["vqql_final"]["holds"] is False  # 25 is more than 20% above 18
    assert rows["srl2_m5_final"]["holds"] is False and rows["evolution_final"]["holds"] is True  # 16.5 <= 16.8
    assert rows["srl2_j48_final"]["holds"] is None and "not run" in rows["srl2_j48_final"]["why"]
    assert rows["cmac_start"]["holds"] is True
    text = claims.table(list(rows.values()))
    assert "does not hold" in text and "not tested" in text and "12-14 s" in text


def test_pool_games_puts_a_runs_random_play_games_together():
    from jaxrl_hrc.studies.keepaway import phases

    # 2 runs x 2 games, 1 keeper, capacity 3 per game; game j of run r stored n[r, j] tuples
    n = np.array([[2], [1], [0], [3]], np.int32)
    s = np.arange(4 * 3, dtype=np.float32).reshape(4, 1, 3, 1)
    buf = {"s": s, "a": s[..., 0].astype(np.int32), "n": n}
    out = phases.pool_games(buf, runs=2, games=2)
    np.testing.assert_array_equal(out["n"], [[3], [3]])
    np.testing.assert_array_equal(out["s"][0, 0, :, 0], [0, 1, 3, 0, 0, 0])  # game 0: 0, 1; game 1: 3
    np.testing.assert_array_equal(out["a"][1, 0], [9, 10, 11, 0, 0, 0])  # run 1: game 1's three
