"""Merge suite folders that ran the same config for consecutive seed ranges into one folder.

A suite too large for one call runs as seed batches: the first with ``seeds: 3``, a later
one with ``seeds: 2, seed_offset: 3`` (same everything else). ``merge_seed_batches`` writes a
folder that looks as if one run had trained and evaluated all the seeds, so
``run_suite(..., assemble_only=True)`` on it writes one hrc.json:

- per group, each evaluation stage's arrays concatenated seed batch after seed batch within
  each regime (the sweep's batch is regime-major, seeds contiguous), saved under the merged
  run's fingerprint;
- the group's ``config.yaml`` rewritten for the merged seeds, ``metrics.parquet`` the batches'
  tables concatenated, and ``summary.json`` with each regime's training figures combined:
  seed-weighted means, and the standard error of that weighted mean from the batches' own
  (``sqrt(sum (n_i se_i)^2) / sum n_i``; the batches' seeds are independent);
- ``eval/pd_alone.npz`` from the first batch (it does not depend on seeds).

Only groups finished in every batch (training and the grid stage) are merged; a stage missing
from any batch is left out for that group.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from jaxrl_hrc.engine.store import results
from jaxrl_hrc.engine.store.atomic import atomic_write_json, atomic_write_text
from jaxrl_hrc.engine.sweep import resolved_config
from jaxrl_hrc.studies.hrc.group_eval import STAGES, eval_fingerprint, load_current, save_npz, stage_path
from jaxrl_hrc.studies.hrc.regimes import by_group, suite_regimes
from jaxrl_hrc.studies.hrc.suite_config import SuiteConfig, group_experiment, parse_suite
from jaxrl_hrc.studies.hrc.trained import training_finished


def _configs(parts) -> list[SuiteConfig]:
    """The parts' suite configs, checked: equal but for seeds, seed ranges consecutive."""
    cfgs = [parse_suite(yaml.safe_load((p / "suite_config.yaml").read_text())) for p in parts]
    strip = lambda c: {k: v for k, v in c.resolved().items() if k not in ("seeds", "seed_offset")}  # noqa: E731
    start = cfgs[0].seed_offset
    for p, c in zip(parts, cfgs):
        if strip(c) != strip(cfgs[0]):
            raise ValueError(f"{p}: its suite config differs from {parts[0]}'s in more than seeds")
        if c.seed_offset != start:
            raise ValueError(f"{p}: seeds start at {c.seed_offset}, expected {start} (consecutive batches, in order)")
        start += c.seeds
    return cfgs


def _per_regime(arrays, counts, n_regimes):
    """Concatenate [R * s_i, ...] arrays (one per batch) regime by regime -> [R * sum s_i, ...]."""
    split = [a.reshape((n_regimes, s) + a.shape[1:]) for a, s in zip(arrays, counts)]
    out = np.concatenate(split, axis=1)
    return out.reshape((-1,) + out.shape[2:])


def _combine_runs(runs_by_batch, counts) -> list[dict]:
    """Each regime's training summary entry, combined over seed batches (module docstring)."""
    n = np.asarray(counts, np.float64)
    out = []
    for entries in zip(*runs_by_batch):
        run = json.loads(json.dumps(entries[0]))
        run["n_seeds"] = int(n.sum())
        for key in ("final_return", "auc"):
            m = np.asarray([e[f"{key}_mean"] for e in entries], np.float64)
            se = np.asarray([e[f"{key}_sem"] for e in entries], np.float64)
            run[f"{key}_mean"] = float((n * m).sum() / n.sum())
            run[f"{key}_sem"] = float(np.sqrt(((n * se) ** 2).sum()) / n.sum())
        for key in ("initial_return_mean", "final_train_return_mean"):
            if all(key in e["extra"] for e in entries):
                run["extra"][key] = float(sum(c * e["extra"][key] for c, e in zip(counts, entries)) / n.sum())
        run["extra"]["n_nan_flagged"] = int(sum(e["extra"].get("n_nan_flagged", 0) for e in entries))
        out.append(run)
    return out


def _merge_train(cfg, group, regimes, parts, counts, out) -> None:
    exp = group_experiment(cfg, group, regimes)
    dst = out / "train" / group
    dst.mkdir(parents=True, exist_ok=True)
    atomic_write_text(dst / "config.yaml", yaml.safe_dump(resolved_config(exp), sort_keys=False))
    summaries = [json.loads((p / "train" / group / "summary.json").read_text()) for p in parts]
    summary = dict(summaries[0], runs=_combine_runs([s["runs"] for s in summaries], counts))
    summary["wall_s"] = round(sum(s.get("wall_s") or 0.0 for s in summaries), 3)
    atomic_write_json(dst / "summary.json", summary)
    tables = [results.read_parquet(p / "train" / group / "metrics.parquet") for p in parts]
    results.write_parquet(dst / "metrics.parquet", pa.concat_tables(tables, promote_options="default"))


def merge_seed_batches(parts, out) -> SuiteConfig:
    """Merge suite folders ``parts`` (seed batches, in order) into ``out``; return the merged config."""
    parts, out = [Path(p) for p in parts], Path(out)
    cfgs = _configs(parts)
    counts = [c.seeds for c in cfgs]
    raw = dict(cfgs[0].resolved(), seeds=sum(counts), seed_offset=cfgs[0].seed_offset)
    cfg = parse_suite(raw)
    (out / "eval").mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "suite_config.yaml", yaml.safe_dump(cfg.resolved(), sort_keys=False))
    for name in ("pd_alone.npz",):
        shutil.copyfile(parts[0] / "eval" / name, out / "eval" / name)
    if (parts[0] / "run_info.json").exists():
        shutil.copyfile(parts[0] / "run_info.json", out / "run_info.json")
    for group, regimes in by_group(suite_regimes(cfg.regimes, cfg.dofs)).items():
        found = []
        for p, c in zip(parts, cfgs):
            exp, train = group_experiment(c, group, regimes), p / "train" / group
            if not training_finished(exp, train):
                break
            found.append({s: load_current(stage_path(p, group, s), eval_fingerprint(c, train, s)) for s in STAGES})
        if len(found) < len(parts) or any(f["grid"] is None for f in found):
            continue  # not finished in every batch: left out (the assembly lists it as missing)
        _merge_train(cfg, group, regimes, parts, counts, out)
        n_v = sum(r.trains_v_range for r in regimes)
        for stage in STAGES:
            if any(f[stage] is None for f in found):
                continue
            arrays = {}
            for key in found[0][stage]:
                if key == "curve_steps":
                    arrays[key] = found[0][stage][key]
                else:
                    arrays[key] = _per_regime(
                        [f[stage][key] for f in found], counts, n_v if stage == "v_extra" else len(regimes)
                    )
            fp = eval_fingerprint(cfg, out / "train" / group, stage)
            save_npz(stage_path(out, group, stage), **arrays, fingerprint=fp)
    return cfg
