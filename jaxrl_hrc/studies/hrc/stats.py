"""Statistics the claim rules use: Spearman's rank correlation, Sarle's bimodality coefficient, eta²."""

from __future__ import annotations

import math

import numpy as np


def spearman(x, y) -> float:
    """Spearman's rank correlation (average ranks for ties)."""

    def ranks(a):
        a = np.asarray(a, np.float64)
        order = a.argsort(kind="stable")
        r = np.empty(a.size)
        r[order] = np.arange(a.size)
        for v in np.unique(a):  # average ranks of ties
            r[a == v] = r[a == v].mean()
        return r

    rx, ry = ranks(x), ranks(y)
    if rx.std() == 0 or ry.std() == 0:
        return 0.0
    return float(np.corrcoef(rx, ry)[0, 1])


def bimodality_coefficient(x) -> float:
    """Sarle's sample bimodality coefficient (g² + 1) / (k + 3(n−1)²/((n−2)(n−3)))."""
    x = np.asarray(x, np.float64).ravel()
    n = x.size
    if n < 4 or x.std() == 0:
        return float("nan")
    z = (x - x.mean()) / x.std()
    g = (z**3).mean() * math.sqrt(n * (n - 1)) / (n - 2)  # adjusted skewness
    k = (n - 1) / ((n - 2) * (n - 3)) * ((n + 1) * ((z**4).mean() - 3) + 6)  # adjusted excess kurtosis
    return float((g**2 + 1) / (k + 3 * (n - 1) ** 2 / ((n - 2) * (n - 3))))


def eta_squared(grid, axis: int) -> float:
    """Share of the variance of ``grid`` [nP, nD] explained by its ``axis`` (0: P rows, 1: D columns)."""
    g = np.asarray(grid, np.float64)
    total = ((g - g.mean()) ** 2).sum()
    if total == 0:
        return 0.0
    means = g.mean(axis=1 - axis)
    return float(g.shape[1 - axis] * ((means - g.mean()) ** 2).sum() / total)
