"""SRL training (jaxrl_hrc.srl.train), datasets (.dataset) and the frozen-encoder envs
(.obs_wrappers): transition indices, the minibatch layout, a learning threshold on the 1D
task (two vmapped seeds), best-epoch selection, vmap over seeds against the single-seed
program, and the observation views."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs_mjx
from jaxrl_hrc import metrics
from jaxrl_hrc.srl.dataset import collect, random_policy
from jaxrl_hrc.srl.encode import embed, embed_dataset
from jaxrl_hrc.srl.model import SRLNet
from jaxrl_hrc.srl.obs_wrappers import FlatPixels, FrozenEncoder
from jaxrl_hrc.srl.spec import parse_spec
from jaxrl_hrc.srl.train import layout, make_srl_train, valid_transitions


def test_transitions_never_cross_an_episode_start():
    starts = np.array([True, False, False, True, False, True])
    # pairs (0,1), (1,2), (3,4); (2,3) and (4,5) end where a new episode starts
    np.testing.assert_array_equal(valid_transitions(starts), [0, 1, 3])


def test_layout_splits_minibatches_and_rejects_too_few():
    spec = parse_spec({"batch_size": 10, "val_fraction": 0.2})
    lay = layout(spec, 105)  # 10 minibatches: 8 train, 2 validation, 5 transitions dropped
    assert (lay.n_train_batches, lay.n_val_batches, lay.images_per_epoch) == (8, 2, 2 * 8 * 10)
    with pytest.raises(ValueError, match="srl.batch_size"):
        layout(spec, 15)


@pytest.fixture(scope="module")
def robot1d():
    """A random-policy dataset of the 1D task at 16 x 16 pixels (1,500 images, 6 envs)."""
    env, params = envs_mjx.make("MobileRobot1D", image_size=16)
    data = jax.jit(lambda k: collect(env, params, random_policy(2), k, 6, 250))(jax.random.PRNGKey(0))
    data = {k: np.asarray(v) for k, v in data.items()}
    data["index"] = valid_transitions(data["episode_start"])
    return env, params, data


@pytest.mark.slow
def test_dataset_pairs_each_image_with_its_state(robot1d):
    _, _, d = robot1d
    assert d["obs"].shape == (1500, 16, 16, 3) and d["obs"].dtype == np.uint8
    assert d["episode_start"][::250].all()  # each env's first frame
    # within an episode the robot moves 0.1 m per step, or stays (a wall bump, reward -1)
    t = d["index"]
    dx = np.abs(d["ground_truth"][t + 1, 0] - d["ground_truth"][t, 0])
    assert np.all((np.abs(dx - 0.1) < 1e-4) | ((dx < 1e-6) & (d["reward"][t] == -1)))


@pytest.mark.slow
def test_autoencoder_learns_on_the_1d_task(robot1d):
    """Learning threshold after 3 epochs: the best validation loss is under half the first
    epoch's and the states correlate with the target's x (GTC >= 0.8), for both vmapped seeds;
    the best epoch is the one kept. (At 16 x 16 pixels the 1D task
    renders only a few distinct images, so this checks the training, not the representation's
    quality; the study runs at 64 x 64.)"""
    _, _, d = robot1d
    spec = parse_spec({"objectives": ["autoencoder"], "state_dim": 20, "conv_config": 1, "epochs": 3, "batch_size": 64})
    train = make_srl_train(spec, (16, 16, 3), 2, len(d["index"]))
    data = {k: jnp.asarray(d[k]) for k in ("obs", "action", "reward", "index")}
    keys = jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)])
    srl, hist = jax.jit(jax.vmap(train, in_axes=(0, None)))(keys, data)
    val = np.asarray(hist["val_loss"])
    np.testing.assert_array_equal(np.asarray(hist["best_epoch"]), np.argmin(val, 1))
    assert np.all(val.min(1) < 0.5 * val[:, 0])
    net = SRLNet(spec, (16, 16, 3), 2)
    first = jax.tree_util.tree_map(lambda a: a[0], srl)
    z = embed_dataset(net, first, jnp.asarray(d["obs"]))
    gt = jnp.asarray(d["ground_truth"])
    assert float(metrics.gtc(z, gt)[1]) >= 0.8


@pytest.mark.slow
def test_vmap_over_seeds_is_the_single_seed_program(robot1d):
    """At learning rate 0 the weights stay at their initial values and the BatchNorm averages
    record each seed's minibatches in its own shuffled order: the vmapped seed and the
    single-seed program agree on the first BatchNorm's averages and on the validation losses to
    float rounding, so keys, shuffles, split and reductions are per seed (statistics pooled over
    the seeds, or a shared shuffle, would move them by far more). With learning on, the two
    differ by float rounding that training on near-identical 16 x 16 images amplifies
    (docs/guide/srl.md, "vmap over seeds")."""
    _, _, d = robot1d
    raw = {"objectives": ["autoencoder"], "state_dim": 20, "conv_config": 1, "epochs": 2, "batch_size": 64}
    spec = parse_spec({**raw, "lr": 0.0})
    train = make_srl_train(spec, (16, 16, 3), 2, len(d["index"]))
    data = {k: jnp.asarray(d[k]) for k in ("obs", "action", "reward", "index")}
    keys = jnp.stack([jax.random.PRNGKey(0), jax.random.PRNGKey(1)])
    both, hist = jax.jit(jax.vmap(train, in_axes=(0, None)))(keys, data)
    one, hist1 = jax.jit(train)(keys[1], data)
    second = jax.tree_util.tree_map(lambda a: a[1], both)
    for a, b in zip(jax.tree_util.tree_leaves(one.params), jax.tree_util.tree_leaves(second.params)):
        np.testing.assert_array_equal(a, b)
    bn0, bn0_v = one.batch_stats["trunk"]["BatchNorm_0"], second.batch_stats["trunk"]["BatchNorm_0"]
    for name in ("mean", "var"):
        np.testing.assert_allclose(bn0_v[name], bn0[name], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(hist["val_loss"][1], hist1["val_loss"], rtol=1e-3)
    first = both.batch_stats["trunk"]["BatchNorm_0"]["mean"][0]
    assert float(jnp.max(jnp.abs(first - bn0["mean"]))) > 1e-4  # seed 0 saw other minibatches


@pytest.mark.slow
def test_observation_views_of_a_pixel_env():
    env, params = envs_mjx.make("MobileRobot1D", image_size=8)
    spec = parse_spec({"objectives": ["autoencoder"], "state_dim": 3, "conv_config": 1})
    net = SRLNet(spec, (8, 8, 3), 2)
    from jaxrl_hrc.srl.model import init_model
    from jaxrl_hrc.srl.train import SRLParams

    srl = SRLParams(*init_model(net, jax.random.PRNGKey(0)))
    fe = FrozenEncoder(env, net, srl)
    k = jax.random.PRNGKey(1)
    z, state = fe.reset(k, fe.default_params())
    img, _ = env.reset(k, params)
    np.testing.assert_allclose(z, embed(net, srl, img[None])[0], rtol=1e-6)
    assert fe.observation_space(fe.default_params()).shape == (3,)
    const = FrozenEncoder(env, net, srl, traced=False)  # the encoder as a constant: the same states
    np.testing.assert_allclose(const.reset(k, const.default_params())[0], z, rtol=1e-6)
    z2, _, r, term, trunc, _ = fe.step(k, state, jnp.int32(1), fe.default_params())
    assert z2.shape == (3,) and r.shape == ()
    flat = FlatPixels(env)
    x, _ = flat.reset(k, params)
    assert x.shape == (8 * 8 * 3,) and float(x.max()) <= 1.0
    np.testing.assert_allclose(x * 255.0, np.asarray(img, np.float32).reshape(-1), atol=1e-3)
