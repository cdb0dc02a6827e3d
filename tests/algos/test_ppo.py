"""PPO pieces against hand-computed values and NumPy references (Haslum 2019 §2.3.5)."""

import math
import re

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from jaxrl_hrc.algos.ppo import networks as nets
from jaxrl_hrc.algos.ppo import snapshots
from jaxrl_hrc.algos.ppo.episodes import vec_log_init, vec_log_step
from jaxrl_hrc.algos.ppo.gae import gae
from jaxrl_hrc.algos.ppo.loss import clipped_surrogate, ppo_loss, value_loss
from jaxrl_hrc.algos.ppo.normalize import normalize, obs_norm_init, obs_norm_update, ret_norm_init, ret_norm_step

BOX = nets.NetConfig(
    obs_dim=3, action_kind="box", action_dim=2, hidden=(8, 8), action_low=(-1.0, -1.0), action_high=(1.0, 1.0)
)
DISC = nets.NetConfig(obs_dim=3, action_kind="discrete", action_dim=3, hidden=(8,))


def test_clipped_surrogate_hand_values():
    ratio = jnp.array([1.5, 0.5, 1.5, 0.5, 1.1])
    adv = jnp.array([2.0, 2.0, -1.0, -1.0, 3.0])
    # max(-A r, -A clip(r, 0.8, 1.2)) worked out by hand
    expected = [-2.4, -1.0, 1.5, 0.8, -3.3]
    np.testing.assert_allclose(clipped_surrogate(ratio, adv, 0.2), expected, rtol=1e-6)


def test_value_loss_hand_values():
    v, v_old, ret = jnp.array([1.0, 0.6]), jnp.array([0.5, 0.5]), jnp.array([2.0, 0.0])
    # clipped: v_c = [0.7, 0.6] -> max(1, 1.69) = 1.69 and max(0.36, 0.36) = 0.36
    np.testing.assert_allclose(value_loss(v, v_old, ret, 0.2, True), [0.845, 0.18], rtol=1e-6)
    np.testing.assert_allclose(value_loss(v, v_old, ret, 0.2, False), [0.5, 0.18], rtol=1e-6)


def test_gaussian_entropy_and_log_prob():
    mean, log_std = jnp.array([0.3, -1.0]), jnp.array([0.0, math.log(2.0)])
    # 2 * 0.5 * ln(2 pi e) + ln 2
    assert float(nets.entropy(BOX, (mean, log_std))) == pytest.approx(3.531024247, abs=1e-6)
    a = jnp.array([1.3, -5.0])  # z = (1, -2)
    ref = stats.norm.logpdf(1.3, 0.3, 1.0) + stats.norm.logpdf(-5.0, -1.0, 2.0)
    assert float(nets.log_prob(BOX, (mean, log_std), a)) == pytest.approx(ref, abs=1e-5)


def test_categorical_entropy_and_log_prob():
    logits = jnp.log(jnp.array([0.5, 0.25, 0.25])) + 7.0  # shift must not matter
    assert float(nets.entropy(DISC, (logits, None))) == pytest.approx(1.5 * math.log(2.0), abs=1e-6)
    assert float(nets.log_prob(DISC, (logits, None), jnp.int32(1))) == pytest.approx(math.log(0.25), abs=1e-6)


def test_sample_statistics_and_mode():
    mean, log_std = jnp.array([0.5, -0.5]), jnp.array([math.log(0.1), math.log(0.3)])
    dist = (jnp.broadcast_to(mean, (20000, 2)), jnp.broadcast_to(log_std, (20000, 2)))
    x = np.asarray(nets.sample(BOX, dist, jax.random.PRNGKey(0)))
    np.testing.assert_allclose(x.mean(0), mean, atol=0.01)
    np.testing.assert_allclose(x.std(0), [0.1, 0.3], rtol=0.03)
    logits = jnp.broadcast_to(jnp.log(jnp.array([0.2, 0.7, 0.1])), (20000, 3))
    counts = np.bincount(np.asarray(nets.sample(DISC, (logits, None), jax.random.PRNGKey(1))), minlength=3)
    np.testing.assert_allclose(counts / 20000, [0.2, 0.7, 0.1], atol=0.015)
    assert int(nets.mode(DISC, (logits[0], None))) == 1


def _gae_reference(r, v, v_next, term, done, gamma, lam):
    """Forward sums A_t = sum_k (gamma lam)^k delta_{t+k}, stopping after an episode's last step."""
    T = len(r)
    delta = [r[t] + gamma * (0.0 if term[t] else v_next[t]) - v[t] for t in range(T)]
    adv = np.zeros(T)
    for t in range(T):
        w = 1.0
        for k in range(t, T):
            adv[t] += w * delta[k]
            if done[k]:
                break
            w *= gamma * lam
    return adv


def test_gae_matches_reference_with_truncation_and_termination():
    rng = np.random.default_rng(0)
    T, N = 12, 3
    r, v, v_next = rng.normal(size=(T, N)), rng.normal(size=(T, N)), rng.normal(size=(T, N))
    term = np.zeros((T, N), bool)
    trunc = np.zeros((T, N), bool)
    term[3, 0] = term[7, 1] = True  # terminal states: no bootstrap
    trunc[5, 0] = trunc[2, 2] = trunc[9, 2] = True  # time limits: bootstrap from final_obs value
    done = term | trunc
    got = gae(jnp.asarray(r), jnp.asarray(v), jnp.asarray(v_next), jnp.asarray(term), jnp.asarray(done), 0.99, 0.95)
    for n in range(N):
        ref = _gae_reference(r[:, n], v[:, n], v_next[:, n], term[:, n], done[:, n], 0.99, 0.95)
        np.testing.assert_allclose(np.asarray(got[:, n]), ref, rtol=1e-5, atol=1e-5)
    # hand check at a truncation: A_5 of env 0 is its own TD error, bootstrapped
    assert float(got[5, 0]) == pytest.approx(r[5, 0] + 0.99 * v_next[5, 0] - v[5, 0], abs=1e-5)
    assert float(got[3, 0]) == pytest.approx(r[3, 0] - v[3, 0], abs=1e-5)


def test_obs_norm_matches_numpy():
    rng = np.random.default_rng(1)
    chunks = [rng.normal(3.0, 2.0, size=(64, 4)) for _ in range(5)]
    norm = obs_norm_init(4)
    for c in chunks:
        norm = obs_norm_update(norm, jnp.asarray(c))
    allx = np.concatenate(chunks)
    np.testing.assert_allclose(norm.mean, allx.mean(0), rtol=1e-4)
    np.testing.assert_allclose(norm.var, allx.var(0), rtol=1e-3)
    x = jnp.asarray([[3.0, 3.0, 3.0, 1e6]])
    z = np.asarray(normalize(norm, x))
    np.testing.assert_allclose(z[0, :3], (3.0 - allx.mean(0)[:3]) / allx.std(0)[:3], rtol=1e-3, atol=1e-4)
    assert z[0, 3] == 10.0  # clipped like baselines' VecNormalize


def _np_mlp(p, x):
    layers = sorted(p, key=lambda k: int(k.split("_")[1]))
    for name in layers[:-1]:
        x = np.tanh(x @ np.asarray(p[name]["kernel"]) + np.asarray(p[name]["bias"]))
    last = p[layers[-1]]
    return x @ np.asarray(last["kernel"]) + np.asarray(last["bias"])


def test_ppo_loss_matches_numpy():
    params = nets.init_networks(jax.random.PRNGKey(0), BOX)
    # perturb so the ratio moves away from 1 and some samples get clipped
    params = jax.tree_util.tree_map(lambda w: w + 0.3 * jnp.ones_like(w), params)
    rng = np.random.default_rng(2)
    B = 16
    batch = {
        "obs": rng.normal(size=(B, 3)),
        "action": rng.normal(size=(B, 2)),
        "logp": rng.normal(-2.5, 0.5, B),
        "value": rng.normal(size=B),
        "adv": rng.normal(1.0, 2.0, B),
        "ret": rng.normal(size=B),
    }
    hp = {"clip_eps": 0.2, "vf_coef": 0.5, "ent_coef": 0.01}
    total, st = ppo_loss(params, jax.tree_util.tree_map(jnp.asarray, batch), hp, BOX)

    mean = _np_mlp(params["policy"]["mlp"], batch["obs"])
    log_std = np.asarray(params["policy"]["log_std"])
    logp = stats.norm.logpdf(batch["action"], mean, np.exp(log_std)).sum(-1)
    v = _np_mlp(params["value"]["mlp"], batch["obs"])[:, 0]
    adv = (batch["adv"] - batch["adv"].mean()) / (batch["adv"].std() + 1e-8)
    ratio = np.exp(logp - batch["logp"])
    pg = np.mean(np.maximum(-adv * ratio, -adv * np.clip(ratio, 0.8, 1.2)))
    v_c = batch["value"] + np.clip(v - batch["value"], -0.2, 0.2)
    vf = 0.5 * np.mean(np.maximum((v - batch["ret"]) ** 2, (v_c - batch["ret"]) ** 2))
    ent = np.sum(log_std + 0.5 * np.log(2 * np.pi * np.e))
    assert 0.0 < float(st["clip_frac"]) < 1.0
    assert float(st["pg_loss"]) == pytest.approx(pg, rel=1e-4)
    assert float(st["v_loss"]) == pytest.approx(vf, rel=1e-4)
    assert float(total) == pytest.approx(pg + 0.5 * vf - 0.01 * ent, rel=1e-4)


def test_vec_log_matches_python_reference():
    rng = np.random.default_rng(3)
    T, N, cap = 40, 3, 16  # more episodes than capacity: later ones are counted, not stored
    rewards, dones = rng.normal(size=(T, N)), rng.random((T, N)) < 0.25
    log = vec_log_init(cap, N)
    for t in range(T):
        log = vec_log_step(log, jnp.asarray(rewards[t], jnp.float32), jnp.asarray(dones[t]))
    run, length, eps = np.zeros(N), np.zeros(N, int), []
    for t in range(T):
        run += rewards[t]
        length += 1
        for n in range(N):  # same step: env-index order
            if dones[t, n]:
                eps.append((run[n], length[n], (t + 1) * N))
                run[n], length[n] = 0.0, 0
    assert int(log.count) == len(eps) > cap
    ref = np.array(eps[:cap])
    np.testing.assert_allclose(log.returns, ref[:, 0], rtol=1e-5)
    np.testing.assert_array_equal(log.lengths, ref[:, 1])
    np.testing.assert_array_equal(log.end_step, ref[:, 2])
    assert int(log.steps) == T * N


def _qr_calls_and_reachability(hlo: str):
    """The LAPACK custom calls (QR: geqrf, orgqr) of an optimised HLO module, and the ops each depends on."""
    deps, qrs = {}, []
    for line in hlo.splitlines():
        m = re.match(r"\s*(?:ROOT )?(%[\w.\-]+) = .*?\((.*)", line)
        if not m:
            continue
        deps[m.group(1)] = set(re.findall(r"%[\w.\-]+", m.group(2)))
        if re.search(r'custom-call\(.*custom_call_target="lapack_', line):
            qrs.append(m.group(1))

    def ancestors(name, seen):
        for d in deps.get(name, ()):
            if d not in seen:
                seen.add(d)
                ancestors(d, seen)
        return seen

    return qrs, {q: ancestors(q, set()) for q in qrs}


@pytest.mark.slow
def test_batched_inits_run_their_qr_calls_one_after_another():
    """jaxlib 0.10's CPU QR deadlocks when two batched QRs run at once (networks._ordered_after):
    in the compiled vmapped init, every pair of QR custom calls must be ordered by a data
    dependency, and the ordering must not change the initial values."""
    config = nets.NetConfig(7, "box", 2, hidden=(16, 16, 16))
    init = jax.jit(jax.vmap(lambda k: nets.init_networks(k, config)))
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    qrs, anc = _qr_calls_and_reachability(init.lower(keys).compile().as_text())
    assert len(qrs) == 16  # a geqrf and an orgqr per layer: 4 layers x 2 networks
    for i, a in enumerate(qrs):
        for b in qrs[i + 1 :]:
            assert a in anc[b] or b in anc[a], f"LAPACK calls {a} and {b} can run concurrently"

    # the same values as flax's own orthogonal initialisers, unordered, from the same keys
    class PlainMLP(nn.Module):
        @nn.compact
        def __call__(self, x):
            for h in (16, 16, 16):
                x = jnp.tanh(nn.Dense(h, kernel_init=nn.initializers.orthogonal(math.sqrt(2.0)))(x))
            return nn.Dense(2, kernel_init=nn.initializers.orthogonal(0.01))(x)

    class PlainPolicy(nn.Module):
        @nn.compact
        def __call__(self, x):
            return PlainMLP(name="mlp")(x)

    params = init(keys)
    kp = jax.vmap(lambda k: jax.random.split(k)[0])(keys)
    ref = jax.jit(jax.vmap(lambda k: PlainPolicy().init(k, jnp.zeros(7))["params"]))(kp)
    for layer in ("Dense_0", "Dense_1", "Dense_2", "Dense_3"):
        got = np.asarray(params["policy"]["mlp"][layer]["kernel"])
        np.testing.assert_array_equal(got, np.asarray(ref["mlp"][layer]["kernel"]))


def _vecnormalize_rewards(rewards, dones, gamma):
    """baselines VecNormalize(ret=True) step by step in numpy (float64), as its step_wait does."""
    n = rewards.shape[1]
    ret, mean, var, count = np.zeros(n), 0.0, 1.0, 1e-4
    out = []
    for r, d in zip(rewards, dones):
        ret = ret * gamma + r
        b_mean, b_var, b_n = ret.mean(), ret.var(), ret.size
        delta, tot = b_mean - mean, count + b_n
        mean, var = mean + delta * b_n / tot, (var * count + b_var * b_n + delta**2 * count * b_n / tot) / tot
        count = tot
        out.append(np.clip(r / np.sqrt(var + 1e-8), -10, 10))
        ret[d] = 0.0
    return np.stack(out)


def test_reward_scaling_matches_vecnormalize():
    rng = np.random.default_rng(2)
    rewards = rng.uniform(0, 1, size=(50, 4))
    dones = rng.uniform(size=(50, 4)) < 0.1
    # the last step: one huge reward after many small ones, which the scaling clips at 10
    rewards = np.concatenate([rewards, np.array([[1e4, 0.0, 0.0, 0.0]])])
    dones = np.concatenate([dones, np.zeros((1, 4), bool)])

    def body(rn, x):
        return ret_norm_step(rn, x[0], x[1], 0.99)

    rn, got = jax.jit(lambda r, d: jax.lax.scan(body, ret_norm_init(4), (r, d)))(
        jnp.asarray(rewards, jnp.float32), jnp.asarray(dones)
    )
    want = _vecnormalize_rewards(rewards, dones, 0.99)
    np.testing.assert_allclose(np.asarray(got), want, rtol=1e-4)
    assert want[-1, 0] == 10.0 and float(got[-1, 0]) == 10.0
    np.testing.assert_array_equal(np.asarray(rn.ret)[dones[-2]], np.asarray(rewards[-1])[dones[-2]])


def test_snapshot_buffer_records_every_k_updates():
    net, norm = {"w": jnp.zeros(3)}, obs_norm_init(2)
    assert snapshots.n_snapshots(0, 10) == 0 and snapshots.snapshots_init(net, norm, 0) is None
    assert snapshots.n_snapshots(3, 10) == 4 and snapshots.snapshot_steps(3, 10, 8) == [0, 24, 48, 72]
    buf = snapshots.snapshots_init(net, norm, 4)
    record = jax.jit(snapshots.snapshots_record, static_argnums=4)
    for done in range(1, 11):  # after update `done` the weights read `done`
        buf = record(buf, {"w": jnp.full(3, float(done))}, norm, jnp.int32(done), 3)
    np.testing.assert_array_equal(np.asarray(buf["net"]["w"][:, 0]), [0.0, 3.0, 6.0, 9.0])
    assert buf["obs_norm"].mean.shape == (4, 2)
