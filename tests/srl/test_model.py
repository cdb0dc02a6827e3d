"""SRL models on tiny images: each objective's loss against a hand-computable value or a property
that breaks when the loss is wired wrong, gradients reaching the encoder, the split model's
slices, the regularisation terms and the spec's validation (jaxrl_hrc.srl.model, .spec).
The network tests build conv models (seconds of compiling each on a 2-core CPU): slow tier."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxrl_hrc.core.schema import ConfigError
from jaxrl_hrc.srl import losses
from jaxrl_hrc.srl.model import SRLNet, init_model, loss_fn, to_float
from jaxrl_hrc.srl.spec import parse_spec

SHAPE = (8, 8, 3)
N_ACTIONS = 3


def _batch(b=6, seed=0):
    k1, k2 = jax.random.split(jax.random.PRNGKey(seed))
    return {
        "obs": jax.random.randint(k1, (b, *SHAPE), 0, 256).astype(jnp.uint8),
        "next_obs": jax.random.randint(k2, (b, *SHAPE), 0, 256).astype(jnp.uint8),
        "action": jnp.arange(b) % N_ACTIONS,
        "reward": jnp.array([0.0, 1.0, 0.0, -1.0, 1.0, 0.0])[:b],
    }


def _model(objectives, **kw):
    spec = parse_spec({"objectives": objectives, "state_dim": 4, "conv_config": 1, **kw})
    net = SRLNet(spec, SHAPE, N_ACTIONS)
    params, stats = init_model(net, jax.random.PRNGKey(0))
    return net, params, stats


@pytest.fixture(scope="module")
def combo():
    return _model(["autoencoder", "forward", "inverse", "reward", "priors"])


def _zero(tree):
    return jax.tree_util.tree_map(jnp.zeros_like, tree)


def _states(net, params, stats, batch):
    both = jnp.concatenate([to_float(batch["obs"]), to_float(batch["next_obs"])])
    z = net.apply({"params": params, "batch_stats": stats}, both, False)
    return z[: len(batch["obs"])], z[len(batch["obs"]) :]


@pytest.mark.slow
def test_heads_with_zero_weights_give_the_hand_values(combo):
    """Zeroed heads: inverse CE = log(n_actions), reward CE = log 2, forward = mse(s_t, s_t+1)."""
    net, params, stats = combo
    params = dict(params, inverse_net=_zero(params["inverse_net"]), forward_net=_zero(params["forward_net"]))
    params["reward_net"] = _zero(params["reward_net"])
    batch = _batch()
    _, (terms, _) = loss_fn(net, params, stats, batch, jax.random.PRNGKey(1), train=False)
    s, s_next = _states(net, params, stats, batch)
    assert float(terms["inverse"]) == pytest.approx(math.log(N_ACTIONS), rel=1e-5)
    assert float(terms["reward"]) == pytest.approx(math.log(2.0), rel=1e-5)
    assert float(terms["forward"]) == pytest.approx(float(jnp.mean((s - s_next) ** 2)), rel=1e-5)
    pri = losses.robotic_priors(s, s_next, batch["action"], batch["reward"])
    assert float(terms["temporal_coherence"]) == pytest.approx(float(pri["temporal_coherence"]), rel=1e-5)


@pytest.mark.slow
def test_total_is_the_weighted_sum_plus_regularisation(combo):
    net, params, stats = combo
    batch, key = _batch(), jax.random.PRNGKey(2)
    total, (terms, _) = loss_fn(net, params, stats, batch, key, train=False)
    assert float(total) == pytest.approx(float(sum(terms.values())), rel=1e-5)
    heavy = SRLNet(parse_spec({**net.spec.resolved(), "weights": {"inverse": 3.0}, "l1": 0.01}), SHAPE, N_ACTIONS)
    total2, _ = loss_fn(heavy, params, stats, batch, key, train=False)
    want = float(total) + 2.0 * float(terms["inverse"]) + 0.01 * float(losses.l1_penalty(params))
    assert float(total2) == pytest.approx(want, rel=1e-4)


@pytest.mark.slow
def test_every_objective_sends_gradient_to_the_encoder(combo):
    net, params, stats = combo

    def trunk_grad(names):
        def f(p):
            _, (terms, _) = loss_fn(net, p, stats, _batch(), jax.random.PRNGKey(3), train=True)
            return sum(v for k, v in terms.items() if k in names)

        g = jax.grad(f)(params)["trunk"]
        return sum(float(jnp.sum(jnp.abs(x))) for x in jax.tree_util.tree_leaves(g))

    for names in (["autoencoder"], ["inverse"], ["reward"], ["forward"], ["temporal_coherence", "repeatability"]):
        assert trunk_grad(names) > 0, names


@pytest.mark.slow
def test_dae_without_noise_is_the_autoencoder_and_noise_changes_it():
    net, params, stats = _model(["dae"], dae_noise=0.0)
    batch, key = _batch(), jax.random.PRNGKey(4)
    ae = SRLNet(parse_spec({"objectives": ["autoencoder"], "state_dim": 4, "conv_config": 1}), SHAPE, N_ACTIONS)
    clean, _ = loss_fn(net, params, stats, batch, key, train=False)
    plain, _ = loss_fn(ae, params, stats, batch, key, train=False)
    assert float(clean) == pytest.approx(float(plain), rel=1e-6)
    noisy = SRLNet(parse_spec({"objectives": ["dae"], "state_dim": 4, "conv_config": 1, "dae_noise": 0.5}), SHAPE, 3)
    assert float(loss_fn(noisy, params, stats, batch, key, train=False)[0]) != pytest.approx(float(clean), rel=1e-3)


@pytest.mark.slow
def test_vae_kl_and_reconstruction_of_the_mean():
    net, params, stats = _model(["vae"], vae_beta=2.0)
    batch = _batch()
    _, (terms, _) = loss_fn(net, params, stats, batch, jax.random.PRNGKey(5), train=False)
    both = jnp.concatenate([to_float(batch["obs"]), to_float(batch["next_obs"])])
    v = {"params": params, "batch_stats": stats}
    mu, logvar = net.apply(v, both, False, method=SRLNet.encode_dist)
    # eval mode decodes the mean; both frames: 2 x mean squared error over the stacked 2B
    rec = net.apply(v, mu, False, method=SRLNet.decode)
    assert float(terms["vae"]) == pytest.approx(2.0 * float(jnp.mean((rec - both) ** 2)), rel=1e-5)
    assert float(terms["kl"]) == pytest.approx(2.0 * 2.0 * float(losses.kl_standard_normal(mu, logvar)), rel=1e-5)


@pytest.mark.slow
def test_split_heads_read_their_slices():
    net, params, _ = _model(["autoencoder", "inverse", "reward"], split={"autoencoder": 3, "inverse": 1})
    assert params["decoder"]["Dense_0"]["kernel"].shape[0] == 3  # the decoder sees dims 0-2
    assert params["inverse_net"]["kernel"].shape[0] == 2 * 1  # [s_t, s_t+1] of dim 3
    assert params["reward_net"]["layers_0"]["kernel"].shape[0] == 2 * 4 + N_ACTIONS  # the whole state
    assert net.spec.slice_of("inverse") == slice(3, 4)


@pytest.mark.parametrize(
    "raw, key",
    [
        ({"objectives": ["autoencoder", "vae"]}, "srl.objectives"),
        ({"objectives": ["pixels"]}, "srl.objectives"),
        ({"objectives": ["autoencoder"], "conv_config": 4}, "srl.conv_config"),
        (
            {"objectives": ["autoencoder", "inverse"], "state_dim": 4, "split": {"autoencoder": 2, "inverse": 1}},
            "srl.split",
        ),
        ({"objectives": ["autoencoder"], "split": {"inverse": 2}}, "srl.split.inverse"),
        ({"objectives": ["autoencoder"], "weights": {"reward": 1.0}}, "srl.weights.reward"),
        ({"objectives": ["autoencoder"], "epochs": 0}, "srl.epochs"),
    ],
)
def test_bad_specs_name_the_key(raw, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_spec(raw)


def test_conv_configurations_scale_the_encoder():
    from jaxrl_hrc.srl.encoders import CONV_CONFIGS, conv_param_count, feature_shape

    counts = [conv_param_count(CONV_CONFIGS[c]) for c in (1, 2, 3)]
    assert counts == [1953, 83520, 787815]  # 3*7*49 + 7*7*9*2 + 2*21 = 1953, ...
    assert feature_shape((64, 64), CONV_CONFIGS[2]) == (2, 2, 64)
    np.testing.assert_equal(feature_shape((8, 8), (7, 7, 7)), (1, 1, 7))


def test_batch_norm_variance_survives_a_large_mean():
    """A channel of mean 1000 and std 0.1: the two-pass variance normalises it to unit spread;
    flax's one-pass E[x^2] - E[x]^2 loses it to float32 cancellation (ulp(1e6) = 0.06 ~ var)."""
    from jaxrl_hrc.srl.encoders import batch_norm

    x = 1000.0 + 0.1 * jax.random.normal(jax.random.PRNGKey(0), (256, 1, 1, 2))
    bn = batch_norm(True)
    y, _ = bn.init_with_output(jax.random.PRNGKey(1), x, mutable=["params", "batch_stats"])
    np.testing.assert_allclose(np.std(np.asarray(y), axis=(0, 1, 2)), 1.0, rtol=1e-2)
    np.testing.assert_allclose(np.mean(np.asarray(y), axis=(0, 1, 2)), 0.0, atol=2e-2)
