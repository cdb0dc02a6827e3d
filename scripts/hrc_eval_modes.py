"""Greedy vs sampled actions: one trained HRC suite group's policies over the P x D grid both ways.

    PYTHONPATH=. python3 scripts/hrc_eval_modes.py SUITE_DIR [--config CONFIG] --group dof2 \
        --regimes one all --trials 2 --out docs/results/raw/hrc_eval_modes_dof2.json

The suite evaluates policies with their mean action (``eval.deterministic``, the default);
baselines' ``model.step`` samples. This evaluates the chosen regimes' finished policies of
one group both ways on the same start positions (``--trials`` per cell, the suite's grid)
and PD alone on the same starts, and reports per regime the grid mean and the fraction of
cells above PD alone, mean and s.e. over seeds.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import jax
import numpy as np

import envs_mjx
from jaxrl_hrc.engine.store.atomic import atomic_write_json
from jaxrl_hrc.engine.store.results import _mean_sem
from jaxrl_hrc.engine.store.run_info import device_name
from jaxrl_hrc.studies.hrc import grid_eval
from jaxrl_hrc.studies.hrc.regimes import by_group, suite_regimes
from jaxrl_hrc.studies.hrc.suite import _cells, final_policies
from jaxrl_hrc.studies.hrc.suite_config import group_experiment, load_suite


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("suite_dir")
    ap.add_argument("--config", help="the suite config (default: SUITE_DIR/suite_config.yaml)")
    ap.add_argument("--group", default="dof2")
    ap.add_argument("--regimes", nargs="+", default=["one", "all"])
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    suite = Path(a.suite_dir)
    cfg = load_suite(a.config or suite / "suite_config.yaml")
    groups = by_group(suite_regimes(cfg.regimes, cfg.dofs))
    if a.group not in groups:
        raise SystemExit(f"--group: expected one of {', '.join(groups)}, got {a.group!r}")
    regimes = groups[a.group]
    names = [r.name for r in regimes]
    unknown = [n for n in a.regimes if n not in names]
    if unknown:
        raise SystemExit(f"--regimes: {', '.join(unknown)} not in group {a.group} ({', '.join(names)})")
    exp = group_experiment(cfg, a.group, regimes)
    policies, env, params = final_policies(exp, suite / "train" / a.group)
    # batch element b is (regime b // seeds, seed b % seeds)
    idx = np.concatenate([names.index(n) * cfg.seeds + np.arange(cfg.seeds) for n in a.regimes])
    policies = jax.tree_util.tree_map(lambda x: x[idx], policies)
    p_values, d_values, cells = _cells(cfg)
    e = cfg.eval
    pd_env, pd_params = envs_mjx.make("BallTable", dof=2, collaborator="pd", robot=cfg.env["robot"])
    pd = grid_eval.pd_alone(pd_env, pd_params, cells[:-1], e["v"], a.trials, e["seed"]).mean(-1)  # [C]
    out = {
        "suite_dir": str(suite),
        "group": a.group,
        "trials_per_cell": a.trials,
        "device": device_name(),
        "cells": int(len(cells) - 1),
        "pd_alone_grid_mean": float(pd.mean()),
        "regimes": {},
    }
    for mode, det in (("greedy", True), ("sampled", False)):
        t0 = time.perf_counter()
        ret = grid_eval.evaluate_cells(env, params, policies, cells, e["v"], a.trials, e["seed"], deterministic=det)
        wall = time.perf_counter() - t0
        grid = ret[:, :-1].mean(-1)  # [B, C]: per-policy cell means (the alone cell dropped)
        for i, name in enumerate(a.regimes):
            g = grid[i * cfg.seeds : (i + 1) * cfg.seeds]
            m, se = _mean_sem(g.mean(1))
            f, fse = _mean_sem((g > pd).mean(1))
            out["regimes"].setdefault(name, {})[mode] = {
                "grid_mean": m,
                "grid_mean_sem": se,
                "frac_cells_above_pd": f,
                "frac_cells_above_pd_sem": fse,
            }
        out[f"{mode}_wall_s"] = round(wall, 1)
        atomic_write_json(a.out, out)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
