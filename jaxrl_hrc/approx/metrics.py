"""State-representation metrics of the SRL study §4: KNN-MSE (eq. 13), GTC (eqs. 14-15), GTC_mean (eq. 16)."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def _pearson(a, b):
    """Correlation matrix [n_b, n_a] between columns of ``b`` [N, n_b] and ``a`` [N, n_a]."""
    a = a - a.mean(0)
    b = b - b.mean(0)
    sa = jnp.sqrt(jnp.mean(a**2, 0))
    sb = jnp.sqrt(jnp.mean(b**2, 0))
    cov = jnp.matmul(b.T, a, precision="highest") / a.shape[0]  # full f32 on GPUs too (not TF32)
    denom = sb[:, None] * sa[None, :]
    # a constant component carries no information: correlation 0, not NaN
    return jnp.where(denom > 0, cov / jnp.where(denom > 0, denom, 1.0), 0.0)


def gtc(embedding, states):
    """GTC_i = max_j |rho(s_i, phi_j)| for every ground-truth component i -> [n_states]."""
    return jnp.max(jnp.abs(_pearson(jnp.asarray(embedding), jnp.asarray(states))), axis=1)


def gtc_mean(embedding, states):
    """GTC_mean = mean_i GTC_i (eq. 16)."""
    return jnp.mean(gtc(embedding, states))


def knn_mse(embedding, states, k: int = 5, block: int = 1024):
    """Mean over samples of (1/k) sum ||s - s'||^2 over the k nearest neighbours of phi(s) in
    the embedding (eq. 13), the sample itself excluded. Blocked so memory is O(block * N)."""
    emb = jnp.asarray(embedding)
    st = jnp.asarray(states)
    n = emb.shape[0]
    if emb.ndim == 1:
        emb = emb[:, None]
    # distances do not change under a shift; centring keeps |a|^2 + |b|^2 - 2ab from cancelling
    # in float32 when the embedding lies far from the origin
    emb = emb - jnp.mean(emb, 0)
    sq = jnp.sum(emb**2, 1)

    def one_block(start):
        idx = start + jnp.arange(block)
        rows = emb[jnp.minimum(idx, n - 1)]
        d2 = jnp.sum(rows**2, 1)[:, None] + sq[None, :] - 2 * jnp.matmul(rows, emb.T, precision="highest")
        d2 = d2.at[jnp.arange(block), jnp.minimum(idx, n - 1)].set(jnp.inf)  # exclude self
        _, nn = jax.lax.top_k(-d2, k)
        err = jnp.sum((st[jnp.minimum(idx, n - 1)][:, None, :] - st[nn]) ** 2, -1).mean(1)
        return jnp.where(idx < n, err, 0.0)

    starts = jnp.arange(0, n, block)
    total = jax.lax.map(one_block, starts).sum()
    return total / n
