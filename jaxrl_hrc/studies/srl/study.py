"""One table of Ren et al. 2021 (Tables 3-5): datasets -> SRL models -> metrics -> RL.

Per task: collect the datasets the table needs (``data``), train the SRL models of every
value (``representations``), score them, then train each RL algorithm on the frozen
representations (one program per architecture, ``rl.run_learned``) and on the baselines the
config names (ground truth, raw pixels). Writes ``OUT/srl.json`` (= the summary; rewritten with
``"partial": true`` after every finished run, so a stopped run keeps what it finished) and,
with ``plots``, ``OUT/plots/``; every stage's time is in ``stages_s``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import yaml

from jaxrl_hrc.engine.store.atomic import atomic_write_json, atomic_write_text
from jaxrl_hrc.engine.store.run_info import device_name, run_info
from jaxrl_hrc.studies.srl import rl
from jaxrl_hrc.studies.srl.claims import table_claims
from jaxrl_hrc.studies.srl.config import SRLStudyConfig
from jaxrl_hrc.studies.srl.data import build_datasets, make_env
from jaxrl_hrc.studies.srl.representations import history_figures, score, train_models

AXIS = {"network": "conv_config", "dimension": "state_dim", "sample_quality": "sampling"}


def _say(msg: str) -> None:
    print(f"[srl] {msg}", flush=True)


def _mean_sem(x) -> tuple[float, float]:
    x = np.asarray(x, np.float64)
    x = x[np.isfinite(x)]
    if not x.size:
        return math.nan, math.nan
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else 0.0)


def _run_entry(task, variant, fig, extra) -> dict:
    f_mean, f_sem = _mean_sem(fig["final"])
    a_mean, a_sem = _mean_sem(fig["auc"])
    extra = dict(
        extra, final_per_seed=np.round(fig["final"], 3).tolist(), n_episodes=np.asarray(fig["n_episodes"]).tolist()
    )
    if "curve" in fig:  # Figs. 5-9: seed mean per twentieth of rl.total_steps (None: no episode ended there)
        with np.errstate(all="ignore"):
            curve = np.nanmean(fig["curve"], 0) if np.isfinite(fig["curve"]).any() else fig["curve"][0]
        extra["curve_mean"] = [None if not np.isfinite(c) else round(float(c), 3) for c in curve]
    return {
        "variant": variant,
        "env": task,
        "n_seeds": int(len(fig["final"])),
        "final_return_mean": f_mean,
        "final_return_sem": f_sem,
        "auc_mean": a_mean,
        "auc_sem": a_sem,
        "extra": extra,
    }


def _models(cfg: SRLStudyConfig, task: str, n_actions: int, stages: dict):
    """Datasets, then per value the trained SRL models and their scores: (models, dataset info)."""
    samplings = list(dict.fromkeys(cfg.sampling_for(v) for v in cfg.values))
    t0 = time.perf_counter()
    datasets, dinfo = build_datasets(cfg, task, samplings, _say)
    stages[f"{task}/datasets"] = round(time.perf_counter() - t0, 2)
    models = {}
    for v in cfg.values:
        spec = cfg.spec_for(v)
        data = datasets[cfg.sampling_for(v)]
        net, srls, hist, timing = train_models(spec, data, n_actions, cfg.srl_seeds)
        scores = score(net, srls, data, cfg.metrics["knn_k"], cfg.metrics["max_samples"])
        models[v] = (net, srls, {**scores, "srl_timing": timing, **history_figures(hist, srls)})
        stages[f"{task}/srl_{v}"] = round(timing["compile_s"] + timing["train_s"], 2)
        _say(
            f"{task} {AXIS[cfg.table]}={v}: GTC_mean {scores['gtc_mean']:.3f}, KNN-MSE {scores['knn_mse']:.4g}, "
            f"{timing['images_per_s']:.0f} images/s"
        )
    return models, dinfo


def _task(cfg: SRLStudyConfig, task: str, stages: dict, add) -> None:
    """Every run of one task, each handed to ``add`` when done; without ``srl`` among
    ``rl.inputs`` only the baselines (no SRL)."""
    env, params = make_env(task, cfg.image_size)
    n_actions = int(env.action_space(params).n)
    learned = "srl" in cfg.rl["inputs"]
    models, dinfo = _models(cfg, task, n_actions, stages) if learned else ({}, {})
    for algo in cfg.rl["algos"]:
        if learned:
            _learned_runs(cfg, task, algo, models, dinfo, stages, add)
        for kind in (k for k in cfg.rl["inputs"] if k != "srl"):
            fig, timing = rl.run_baseline(cfg, task, algo, kind)
            stages[f"{task}/{algo}_{kind}"] = round(timing["compile_s"] + timing["run_s"], 2)
            extra = {"input": kind, "algo": algo, "rl_timing": timing, "rl_total_steps": cfg.rl["total_steps"]}
            run = _run_entry(task, f"{kind}/{algo}", fig, extra)
            add(run)
            _say(f"{task} {kind}/{algo}: final {run['final_return_mean']:.1f}")


def _learned_runs(cfg, task, algo, models, dinfo, stages, add) -> None:
    groups = {}  # same spec -> same architecture -> one RL program
    for v in cfg.values:
        groups.setdefault(models[v][0].spec, []).append(v)
    for values in groups.values():
        net = models[values[0]][0]
        figs, timing = rl.run_learned(cfg, task, algo, net, [models[v][1] for v in values])
        stages[f"{task}/{algo}_srl_{'+'.join(map(str, values))}"] = round(timing["compile_s"] + timing["run_s"], 2)
        for v, fig in zip(values, figs):
            extra = {
                AXIS[cfg.table]: v,
                "input": "srl",
                "algo": algo,
                **models[v][2],
                "rl_timing": timing,
                "rl_total_steps": cfg.rl["total_steps"],
                "rl_group": [str(x) for x in values],
                "dataset": dinfo,
            }
            run = _run_entry(task, f"{AXIS[cfg.table]}={v}/{algo}", fig, extra)
            add(run)
            _say(f"{task} {AXIS[cfg.table]}={v}/{algo}: final {run['final_return_mean']:.1f}")


def run_srl_study(cfg: SRLStudyConfig, out_dir, show_progress: bool = True) -> dict:
    """Run one table into ``out_dir``; return its summary (docs/guide/results.md format)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "srl_config.yaml", yaml.safe_dump(cfg.resolved(), sort_keys=False))
    atomic_write_json(out / "run_info.json", run_info())
    t0 = time.perf_counter()
    stages, runs = {}, []

    def current(partial: bool) -> dict:
        return {
            "experiment": cfg.experiment,
            "device": device_name(),
            "wall_s": round(time.perf_counter() - t0, 2),
            "partial": partial,
            "table": cfg.table,
            "runs": runs,
            "claims": table_claims(cfg.table, runs),
            "stages_s": stages,
            "config": cfg.resolved(),
        }

    def add(run):  # every finished run is on disk at once: a run stopped later keeps it
        runs.append(run)
        atomic_write_json(out / "srl.json", current(True))

    for task in cfg.tasks:
        _task(cfg, task, stages, add)
    summary = current(False)
    if cfg.plots:
        from jaxrl_hrc.studies.srl.plots import plot_table

        plot_table(out / "plots", summary)
    summary["wall_s"] = round(time.perf_counter() - t0, 2)
    atomic_write_json(out / "srl.json", summary)
    _say(f"wrote {out / 'srl.json'} ({len(runs)} runs) in {summary['wall_s']:.1f} s")
    return summary
