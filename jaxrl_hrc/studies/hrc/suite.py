"""Haslum 2019's suite: train every regime × DOF with PPO, evaluate on the P × D grid.

Stages, each timed and printed:
1. PD alone over the grid (§5.1 baseline), robot still.
2. Per static group (one DOF/obs/mode; ``regimes.by_group``): one ``run_experiment``
   sweep training all its regimes × seeds in one jit per chunk (regimes are zipped grid
   points of the traced P/D/v ranges), into ``OUT/train/<group>/``.
3. Per group: the final PPO carries (the sweep's last checkpoints) -> policies, all
   evaluated in one jit at the grid cells plus the alone cell (P = D = 0); the regimes
   trained over a v range also on the grid at each ``eval.v_extra`` speed (§4.3.1); and
   every learner's policy snapshots with its training partner from standard starts
   (``curves``, Figs. 5.2/5.4), when ``ppo.static.snapshot_every`` keeps them.
4. ``OUT/hrc.json`` (one run per regime × DOF, ``summary.regime_run``) and the figures
   in ``OUT/plots/``.

Resumable: a group whose training finished (``summary.json`` of the same config) is not
trained again, a killed one continues from its last checkpoint chunk
(``run_experiment(resume=True)``), and finished evaluation stages (``OUT/eval/*.npz``,
``group_eval``) are reused when they were made with the same ``eval`` settings and, for a
group, from the same training config (a fingerprint stored in each file); otherwise they
are redone. A group's grid, curves and v_extra stages are saved one by one, so a cut run
keeps what it finished; hrc.json lists what is left in ``missing_groups`` and
``missing_stages``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import jax
import numpy as np
import yaml

import envs_mjx
from jaxrl_hrc.engine.store.atomic import atomic_write_json, atomic_write_text
from jaxrl_hrc.engine.store.run_info import device_name, run_info
from jaxrl_hrc.engine.sweep import run_experiment
from jaxrl_hrc.studies.hrc import grid_eval
from jaxrl_hrc.studies.hrc.group_eval import (
    STAGES,
    Programs,
    by_speed,
    eval_fingerprint,
    evaluate_group,
    grid_cells,
    load_current,
    save_npz,
    stage_path,
    v_extra_cells,
    v_extra_learners,
)
from jaxrl_hrc.studies.hrc.regimes import by_group, suite_regimes
from jaxrl_hrc.studies.hrc.suite_config import SuiteConfig, group_experiment
from jaxrl_hrc.studies.hrc.summary import regime_run, split_returns
from jaxrl_hrc.studies.hrc.trained import final_carries, final_policies, training_finished

__all__ = ["final_carries", "final_policies", "training_finished", "v_extra_learners", "run_suite"]


def _say(msg: str) -> None:
    print(f"[hrc] {msg}", flush=True)


_save_npz = save_npz  # the names tests and scripts import from here
_cells = grid_cells
_v_extra_cells = v_extra_cells
_by_speed = by_speed


def _pd_alone(cfg: SuiteConfig, out: Path, assemble_only: bool = False):
    """PD alone over the grid: ``returns`` [nP, nD, T] at ``eval.v``, ``v_extra`` [V, nP, nD, T']."""
    path = out / "eval" / "pd_alone.npz"
    fingerprint = eval_fingerprint(cfg)
    found = load_current(path, fingerprint)
    if found is None and assemble_only:
        raise FileNotFoundError(f"{path}: no PD-alone grid for these eval settings (assemble only)")
    if found is None:
        t0 = time.perf_counter()
        p_values, d_values, cells = _cells(cfg)
        env, params = envs_mjx.make("BallTable", dof=2, collaborator="pd", robot=cfg.env["robot"])
        e, (n_p, n_d) = cfg.eval, (cfg.eval["n_p"], cfg.eval["n_d"])
        grid = cells[:-1]
        vx_cells, vx_speeds, vx_trials = _v_extra_cells(cfg)
        if vx_trials == e["trials"]:  # one program for both
            both = np.concatenate([grid, vx_cells])
            speeds = np.concatenate([np.full(len(grid), e["v"]), vx_speeds])
            r = grid_eval.pd_alone(env, params, both, speeds, e["trials"], e["seed"])
            main, vx = r[: len(grid)], r[len(grid) :]
        else:
            main = grid_eval.pd_alone(env, params, grid, e["v"], e["trials"], e["seed"])
            vx = grid_eval.pd_alone(env, params, vx_cells, vx_speeds, vx_trials, e["seed"])
        found = {"returns": main.reshape(n_p, n_d, e["trials"]), "v_extra": _by_speed(cfg, vx)}
        _save_npz(path, **found, P=p_values, D=d_values, wall_s=time.perf_counter() - t0, fingerprint=fingerprint)
    return found


def _work_times(out: Path, groups) -> dict:
    """Seconds each finished stage took when it ran (in whichever process or call ran it), read
    from its results: training from the sweep's summary.json, evaluations from their .npz."""
    paths = [("pd_alone", out / "eval" / "pd_alone.npz")]
    for g in groups:
        paths += [(f"eval_{g}" + ("" if s == "grid" else f"_{s}"), stage_path(out, g, s)) for s in STAGES]
    times = {}
    for name, path in paths:
        if path.exists():
            with np.load(path) as z:
                if "wall_s" in z:
                    times[name] = round(float(z["wall_s"]), 2)
    for g in groups:
        summary = out / "train" / g / "summary.json"
        if summary.exists():
            times[f"train_{g}"] = json.loads(summary.read_text()).get("wall_s")
    return times


def group_extras(cfg: SuiteConfig, regimes, found: dict, pd: dict) -> list[dict]:
    """Per regime of a group, the ``regime_run`` keywords of its v_extra grids and curves."""
    s, out, j = cfg.seeds, [], 0
    for i, r in enumerate(regimes):
        kw = {}
        if r.trains_v_range and "v_extra" in found:
            kw["v_extra"] = (list(cfg.eval["v_extra"]), found["v_extra"][j * s : (j + 1) * s], pd["v_extra"].mean(-1))
            j += 1
        if "curves" in found:
            kw["curve"] = (found["curves"][i * s : (i + 1) * s], found["curve_steps"])
        out.append(kw)
    return out


class _StageTimer:
    """Runs named stages, printing and recording how long each took (``this_run_s``)."""

    def __init__(self):
        self.seconds = {}

    def __call__(self, name, fn):
        t0 = time.perf_counter()
        result = fn()
        self.seconds[name] = round(time.perf_counter() - t0, 2)
        _say(f"{name}: {self.seconds[name]:.1f} s")
        return result


def _precompile(cfg: SuiteConfig) -> bool:
    """Whether a group's evaluation programs compile in the background while it trains: on a
    GPU the cores are idle meanwhile; on a CPU training itself needs them (``auto``)."""
    return cfg.run["precompile"] == "on" or (cfg.run["precompile"] == "auto" and jax.default_backend() != "cpu")


def _group_results(cfg: SuiteConfig, out: Path, group: str, regimes, stage, show_progress, assemble_only):
    """Train (or resume, or skip) one static group and evaluate it (``group_eval``); its
    evaluation programs compile in a background thread while it trains.

    Returns ``(regimes, found, train_dir)``, or None when ``assemble_only`` finds its
    training or grid evaluation unfinished."""
    exp = group_experiment(cfg, group, regimes)
    train_dir = out / "train" / group
    programs = None
    if training_finished(exp, train_dir):
        _say(f"train_{group}: finished earlier, skipped")
    elif assemble_only:
        _say(f"train_{group}: not finished, left out (assemble only)")
        return None
    else:
        programs = Programs(cfg, exp, regimes)
        if _precompile(cfg):
            programs.start(wait_for=train_dir / "checkpoints")  # after training's own compile
        stage(f"train_{group}", lambda: run_experiment(exp, train_dir, resume=True, show_progress=show_progress))
    found = stage(f"eval_{group}", lambda: evaluate_group(cfg, exp, regimes, train_dir, out, programs, assemble_only))
    if found is None:
        _say(f"eval_{group}: not finished, left out (assemble only)")
        return None
    return regimes, found, train_dir


def _summary(cfg: SuiteConfig, out: Path, groups, runs, devices, missing, pd, this_run_s) -> dict:
    """The hrc.json dict (``wall_s`` still None: set when the suite call ends)."""
    p_values, d_values, _ = _cells(cfg)
    pd_grid = pd["returns"].mean(-1)
    return {
        "experiment": cfg.experiment,
        # where the policies were trained (an assembly or resume elsewhere does not change it)
        "device": ", ".join(sorted({d for d in devices if d})) or device_name(),
        "wall_s": None,
        "runs": runs,
        "pd_alone": {
            "P": np.round(p_values, 4).tolist(),
            "D": np.round(d_values, 4).tolist(),
            "grid_return_mean": np.round(pd_grid, 3).tolist(),
            "trials_per_cell": cfg.eval["trials"],
            "v_rad_per_s": cfg.eval["v"],
            "v_extra": {
                "v": list(cfg.eval["v_extra"]),
                "grid_return_mean": np.round(pd["v_extra"].mean(-1), 3).tolist(),
                "trials_per_cell": int(pd["v_extra"].shape[-1]),
            },
        },
        "robot": cfg.env["robot"],
        # stages_s: what each stage took when it did its work; this_run_s: this call (0 = done before)
        "stages_s": _work_times(out, groups),
        "this_run_s": this_run_s,
        "config": cfg.resolved(),
        "missing_groups": missing,
    }


def _missing_stages(cfg: SuiteConfig, regimes, found: dict) -> list[str]:
    """The evaluation stages (``group_eval.STAGES``) a group should have but has not (a run cut before them)."""
    missing = []
    if cfg.ppo_static["snapshot_every"] > 0 and "curves" not in found:
        missing.append("curves")
    if any(r.trains_v_range for r in regimes) and cfg.eval["v_extra"] and "v_extra" not in found:
        missing.append("v_extra")
    return missing


def run_suite(
    cfg: SuiteConfig,
    out_dir,
    show_progress: bool = True,
    assemble_only: bool = False,
    pd_alone_only: bool = False,
    groups_only: bool = False,
) -> dict | None:
    """Run (or resume) the whole suite into ``out_dir``; return the hrc.json dict.

    ``assemble_only``: train and evaluate nothing; summarise and plot the groups whose
    training and evaluation already finished (say, on a GPU), listing the others.
    ``pd_alone_only``: compute (or reuse) the PD-alone baseline grid and stop, returning None.
    ``groups_only``: train and evaluate the groups, nothing else (no PD-alone grid, no
    hrc.json), returning None: a process running some of the groups beside others.
    """
    if sum((assemble_only, pd_alone_only, groups_only)) > 1:
        raise ValueError("run_suite: assemble_only, pd_alone_only and groups_only exclude each other")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "suite_config.yaml", yaml.safe_dump(cfg.resolved(), sort_keys=False))
    if not (out / "run_info.json").exists():  # a resume elsewhere (say, plotting on a CPU) keeps the first
        atomic_write_json(out / "run_info.json", run_info())
    t_start = time.perf_counter()
    stage = _StageTimer()
    groups = by_group(suite_regimes(cfg.regimes, cfg.dofs))
    if groups_only:
        for group, regimes in groups.items():
            _group_results(cfg, out, group, regimes, stage, show_progress, False)
        return None
    pd = stage("pd_alone", lambda: _pd_alone(cfg, out, assemble_only))
    if pd_alone_only:
        return None
    pd_grid = pd["returns"].mean(-1)
    p_values, d_values, _ = _cells(cfg)
    runs, curves, devices, missing, missing_stages = [], {}, [], [], {}
    for group, regimes in groups.items():
        done = _group_results(cfg, out, group, regimes, stage, show_progress, assemble_only)
        if done is None:
            missing.append(group)
            continue
        regimes, found, train_dir = done
        if _missing_stages(cfg, regimes, found):
            missing_stages[group] = _missing_stages(cfg, regimes, found)
        train_summary = json.loads((train_dir / "summary.json").read_text())
        devices.append(train_summary.get("device"))
        split = split_returns(found["returns"], len(regimes), cfg.seeds, cfg.eval["n_p"], cfg.eval["n_d"])
        extras = group_extras(cfg, regimes, found, pd)
        for i, (r, (grid, alone)) in enumerate(zip(regimes, split)):
            run = regime_run(r, grid, alone, pd_grid, p_values, d_values, train_summary["runs"][i], **extras[i])
            runs.append(run)
            curves[(r.name, r.dof)] = (train_dir / "metrics.parquet", i)
    summary = _summary(cfg, out, groups, runs, devices, missing, pd, stage.seconds)
    summary["missing_stages"] = missing_stages
    if cfg.run["plots"]:
        from jaxrl_hrc.studies.hrc import plots

        stage("plots", lambda: plots.plot_suite(out / "plots", summary, pd["returns"], curves))
    summary["wall_s"] = round(time.perf_counter() - t_start, 2)
    atomic_write_json(out / "hrc.json", summary)
    _say(f"wrote {out / 'hrc.json'} ({len(runs)} runs) in {summary['wall_s']:.1f} s")
    return summary
