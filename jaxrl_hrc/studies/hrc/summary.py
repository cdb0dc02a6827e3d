"""Per (regime, DOF) figures from grid evaluations, as hrc.json run entries.

Relative return (Fig. 5.5 right) is a choice: the thesis plots "relative return compared
to the PD controller acting alone" with white = equal, blue = better, red = worse, but
gives no formula. We use the difference in return, R_policy(P, D) − R_PD-alone(P, D)
(units of return, 0 = equal), which stays finite where PD alone scores little; a cell is
"improved" when the seed-mean return is strictly above PD alone.
"""

from __future__ import annotations

import math

import numpy as np


def relative_figures(grid_seeds, pd_grid) -> dict:
    """``grid_seeds`` [S, nP, nD] (per-seed cell means), ``pd_grid`` [nP, nD] -> figures.

    Returns numpy arrays ``mean`` [nP, nD] (over seeds), ``sem`` [nP, nD], ``relative``
    [nP, nD] = mean − pd_grid, ``improved`` [nP, nD] bool, and floats ``frac_improved``
    (of cells), ``frac_improved_per_seed`` [S], ``mean_return``, ``min_return``,
    ``max_return`` (over cells of ``mean``).
    """
    g = np.asarray(grid_seeds, np.float64)
    pd = np.asarray(pd_grid, np.float64)
    if g.ndim != 3 or g.shape[1:] != pd.shape:
        raise ValueError(f"grid_seeds {g.shape} does not match pd_grid {pd.shape}")
    mean = g.mean(0)
    sem = g.std(0, ddof=1) / math.sqrt(g.shape[0]) if g.shape[0] > 1 else np.zeros_like(mean)
    improved = mean > pd
    return {
        "mean": mean,
        "sem": sem,
        "relative": mean - pd,
        "improved": improved,
        "frac_improved": float(improved.mean()),
        "frac_improved_per_seed": (g > pd).mean((1, 2)),
        "mean_return": float(mean.mean()),
        "min_return": float(mean.min()),
        "max_return": float(mean.max()),
    }


def _mean_sem(x) -> tuple[float, float]:
    x = np.asarray(x, np.float64)
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else 0.0)


def _r(a, nd=3):
    return np.round(np.asarray(a, np.float64), nd).tolist()


def v_extra_entry(speeds, grid_returns, pd_grids) -> dict:
    """``extra["v_extra"]``: the grid at each speed. ``grid_returns`` [S, V, nP, nD, T],
    ``pd_grids`` [V, nP, nD] (PD alone at those speeds)."""
    g = np.asarray(grid_returns, np.float64).mean(-1)  # [S, V, nP, nD]
    figs = [relative_figures(g[:, k], pd_grids[k]) for k in range(len(speeds))]
    return {
        "v": [float(v) for v in speeds],
        "trials_per_cell": int(np.asarray(grid_returns).shape[-1]),
        "grid_return_mean": [_r(f["mean"]) for f in figs],
        "return_mean": [f["mean_return"] for f in figs],
        "seed_grid_return_mean": [_r(g[:, k].mean((1, 2))) for k in range(len(speeds))],
        "frac_cells_improved": [f["frac_improved"] for f in figs],
        "pd_alone_return_mean": [float(np.mean(pd_grids[k])) for k in range(len(speeds))],
    }


def curve_entry(returns, steps) -> dict:
    """``extra["eval_curve"]``: evaluation during training, ``returns`` [S, K, T] at ``steps`` [K]."""
    from jaxrl_hrc.studies.hrc.curves import curve_figures

    c = curve_figures(returns, steps)
    return {
        "steps": c["steps"],
        "mean": _r(c["mean"]),
        "sem": _r(c["sem"]),
        "seed_curves": _r(c["seed_curves"]),
        "seed_auc": _r(c["auc"]),
        "auc_mean": float(c["auc"].mean()),
        "final_mean": float(c["mean"][-1]),
        "initial_mean": float(c["mean"][0]),
        "starts": int(np.asarray(returns).shape[-1]),
    }


def regime_run(
    regime, grid_returns, alone_returns, pd_grid, p_values, d_values, train_run: dict, v_extra=None, curve=None
) -> dict:
    """One summary run for ``regime`` (a ``Regime``).

    ``grid_returns`` [S, nP, nD, T] with the PD collaborator, ``alone_returns`` [S, T]
    with the human still; ``train_run``: the training sweep's summary entry of this
    regime (for ``auc_*`` and the final training return). ``final_return_*`` is the
    mean grid return, mean and s.e. over seeds. ``v_extra``: ``(speeds, grid_returns
    [S, V, nP, nD, T], pd_grids [V, nP, nD])``; ``curve``: ``(returns [S, K, T], steps [K])``.
    """
    grid_seeds = np.asarray(grid_returns).mean(-1)
    fig = relative_figures(grid_seeds, pd_grid)
    f_mean, f_sem = _mean_sem(grid_seeds.mean((1, 2)))
    a_mean, a_sem = _mean_sem(np.asarray(alone_returns).mean(-1))
    extra = {
        "dof": regime.dof,
        "mode": regime.mode,
        "obs": regime.obs,
        "train_ranges": {k: list(v) for k, v in regime.ranges.items()},
        "with_collaborator": regime.with_collaborator,
        "P": _r(p_values, 4),
        "D": _r(d_values, 4),
        "trials_per_cell": int(np.asarray(grid_returns).shape[-1]),
        "grid_return_mean": _r(fig["mean"]),
        "grid_return_sem": _r(fig["sem"]),
        "grid_relative_mean": _r(fig["relative"]),
        "return_mean": fig["mean_return"],
        "return_min": fig["min_return"],
        "return_max": fig["max_return"],
        "frac_cells_improved": fig["frac_improved"],
        "frac_cells_improved_per_seed": _r(fig["frac_improved_per_seed"]),
        "seed_grid_return_mean": _r(grid_seeds.mean((1, 2))),
        "alone_return_mean": a_mean,
        "alone_return_sem": a_sem,
        "alone_returns": _r(alone_returns),
        "train_final_return_mean": train_run.get("final_return_mean"),
        "train_initial_return_mean": train_run.get("extra", {}).get("initial_return_mean"),
        "n_nan_flagged": train_run.get("extra", {}).get("n_nan_flagged"),
        "train_v_range": regime.trains_v_range,
    }
    if v_extra is not None:
        extra["v_extra"] = v_extra_entry(*v_extra)
    if curve is not None:
        extra["eval_curve"] = curve_entry(*curve)
    return {
        "variant": regime.name,
        "env": "BallTable",
        "n_seeds": int(grid_seeds.shape[0]),
        "final_return_mean": f_mean,
        "final_return_sem": f_sem,
        "auc_mean": train_run.get("auc_mean"),
        "auc_sem": train_run.get("auc_sem"),
        "extra": extra,
    }


def split_returns(returns, n_regimes: int, seeds: int, n_p: int, n_d: int):
    """Evaluation returns [B, nP·nD + 1, T] (grid cells then the alone cell, B = regime ×
    seed) -> per regime ``(grid [S, nP, nD, T], alone [S, T])``."""
    r = np.asarray(returns)
    if r.shape[0] != n_regimes * seeds or r.shape[1] != n_p * n_d + 1:
        raise ValueError(f"returns {r.shape} do not match {n_regimes} regimes x {seeds} seeds, {n_p}x{n_d}+1 cells")
    r = r.reshape(n_regimes, seeds, n_p * n_d + 1, -1)
    return [(r[i, :, :-1].reshape(seeds, n_p, n_d, -1), r[i, :, -1]) for i in range(n_regimes)]
