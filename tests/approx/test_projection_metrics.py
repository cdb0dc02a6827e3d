"""PCA vs numpy.linalg.svd; projected ranges; the GTC / KNN-MSE metrics of
the SRL study ("An Experimental Study on State Representation Extraction for Vision-Based Deep RL") on constructed embeddings."""

import jax
import numpy as np
import pytest

from jaxrl_hrc.approx.metrics import gtc, gtc_mean, knn_mse
from jaxrl_hrc.approx.projection import box_range, demo_range, fit_pca, project


def _data(n=500, seed=0):
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 4)) * np.array([3.0, 1.5, 0.5, 0.1])
    rot = np.linalg.qr(rng.normal(size=(4, 4)))[0]
    return z @ rot.T + np.array([1.0, -2.0, 0.5, 0.0])


@pytest.mark.parametrize("scale", [False, True])
def test_pca_matches_numpy_svd(scale):
    x = _data()
    with jax.enable_x64(True):
        pca = fit_pca(x, scale=scale)
        z = (x - x.mean(0)) / (x.std(0) if scale else 1.0)
        _, s, vt = np.linalg.svd(z, full_matrices=False)
        signs = np.sign(vt[np.arange(4), np.argmax(np.abs(vt), 1)])
        vt = vt * signs[:, None]
        np.testing.assert_allclose(np.asarray(pca.components), vt, atol=1e-10)
        np.testing.assert_allclose(np.asarray(pca.explained_variance), s**2 / (len(x) - 1), rtol=1e-10)
        np.testing.assert_allclose(np.asarray(project(pca, x, 2)), z @ vt[:2].T, atol=1e-10)
        assert float(pca.explained_variance_ratio.sum()) == pytest.approx(1.0)


def test_ranges_cover_demonstrations_and_box():
    x = _data()
    pca = fit_pca(x)
    lo, hi = demo_range(pca, x, 2)
    z = np.asarray(project(pca, x, 2))
    assert np.all(z >= np.asarray(lo)) and np.all(z <= np.asarray(hi))
    blo, bhi = x.min(0), x.max(0)
    corners = np.array(np.meshgrid(*[[a, b] for a, b in zip(blo, bhi)])).reshape(4, -1).T
    zc = np.asarray(project(pca, corners, 3))
    rlo, rhi = box_range(pca, blo, bhi, 3)
    np.testing.assert_allclose(zc.min(0), np.asarray(rlo), atol=1e-4)
    np.testing.assert_allclose(zc.max(0), np.asarray(rhi), atol=1e-4)


def test_gtc_identity_noise_and_knn_mse():
    rng = np.random.default_rng(1)
    s = rng.uniform(-1, 1, size=(800, 3))
    assert float(gtc_mean(s, s)) == pytest.approx(1.0, abs=1e-5)
    noise = rng.normal(size=(800, 3))
    assert float(gtc_mean(noise, s)) < 0.15
    # a linear mix of two components: both correlate, the third does not
    g = np.asarray(gtc(s[:, :1] + s[:, 1:2], s))
    assert g[0] > 0.6 and g[1] > 0.6 and g[2] < 0.15
    # constant embedding: correlation defined as 0
    assert float(gtc_mean(np.ones((800, 2)), s)) == 0.0
    true = float(knn_mse(s, s, k=5, block=128))
    bad = float(knn_mse(noise, s, k=5, block=128))
    assert true < 0.1 * bad


def test_knn_mse_matches_brute_force():
    rng = np.random.default_rng(2)
    e, s = rng.normal(size=(150, 2)), rng.normal(size=(150, 3))
    d = ((e[:, None] - e[None]) ** 2).sum(-1)
    np.fill_diagonal(d, np.inf)
    nn = np.argsort(d, 1)[:, :4]
    ref = np.mean([((s[i] - s[nn[i]]) ** 2).sum(-1).mean() for i in range(150)])
    assert float(knn_mse(e, s, k=4, block=64)) == pytest.approx(ref, rel=1e-4)


def test_knn_mse_far_from_the_origin_equals_the_centred_value():
    """A shift of the embedding by 1e4 changes no distance; float32 must not lose the
    neighbours to cancellation (|a|^2 + |b|^2 - 2ab at 1e8 keeps ~3 digits of the 1e-2 gaps)."""
    rng = np.random.default_rng(1)
    s = rng.normal(size=(300, 2)).astype(np.float32)
    e = (s + 0.01 * rng.normal(size=s.shape)).astype(np.float32)
    near = float(knn_mse(e, s, k=5, block=128))
    far = float(knn_mse(e + np.float32(1e4), s, k=5, block=128))
    assert far == pytest.approx(near, rel=1e-3)
