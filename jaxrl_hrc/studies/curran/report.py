"""The committed summary of the Curran et al. figure runs (``docs/results/idrrl_paper.json``).

``collect(out_dir)`` walks ``OUT/<set>/<figure>/<variant>/`` (the layout of
``scripts/gpu/curran_paper.sh``), reads each run's tables (``metrics.parquet``, ``eval.parquet``)
and its ``summary.json`` (finished) or ``prefix.json`` (stopped at a time limit), and returns one
summary in the results format of ``docs/guide/results.md``: per run, the final greedy return (last
evaluation) and the auc (mean training return over the recorded episodes), mean ± s.e. over seeds,
with ``extra``: the config set and figure, how far the run got (env steps and episodes of the
budget), the authors' block metric (20 equal blocks of ε-greedy training return, mean ± s.e.) and
the device.

    python -m jaxrl_hrc.studies.curran.report OUT > docs/results/idrrl_paper.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from jaxrl_hrc.studies.curran.blocks import run_blocks
from jaxrl_hrc.studies.curran.figures import read_columns


def _sem(x) -> float:
    x = np.asarray(x, float)
    return float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else 0.0


def run_entry(run_dir: Path, config_set: str, figure: str) -> dict | None:
    """One summary entry of a run folder, or None when it has no tables yet."""
    if not (run_dir / "metrics.parquet").exists():
        return None
    cols = read_columns(run_dir / "metrics.parquet")
    seeds = np.unique(cols["seed"])
    auc = [cols["return"][cols["seed"] == s].mean() for s in seeds]
    entry = {"variant": run_dir.name, "env": str(cols["env"][0]), "n_seeds": len(seeds)}
    entry.update(final_return_mean=None, final_return_sem=None)  # no evaluations: no greedy figure
    if (run_dir / "eval.parquet").exists():
        ev = read_columns(run_dir / "eval.parquet")
        last = ev["eval"] == ev["eval"].max()
        final = [ev["eval_return"][last & (ev["seed"] == s)].mean() for s in seeds]
        entry.update(final_return_mean=float(np.mean(final)), final_return_sem=_sem(final))
    entry.update(auc_mean=float(np.mean(auc)), auc_sem=_sem(auc))
    blocks = run_blocks(cols).get(run_dir.name)
    extra = {"config_set": config_set, "figure": figure, "finished": (run_dir / "summary.json").exists()}
    if (run_dir / "prefix.json").exists() and not extra["finished"]:
        extra.update(json.loads((run_dir / "prefix.json").read_text()).get(run_dir.name, {}))
    episodes = [int((cols["seed"] == s).sum()) for s in seeds]
    extra.update(episodes_min=min(episodes), episodes_mean=float(np.mean(episodes)))
    extra["env_steps_done_mean"] = float(np.mean([cols["end_step"][cols["seed"] == s].max() for s in seeds]))
    if blocks:
        b = blocks["blocks"]
        extra.update(block_episodes=b["x"], block_mean=b["mean"], block_sem=b["sem"])
        extra["authors_metric_last"] = [blocks["authors"]["mean"][-1], blocks["authors"]["sem"][-1]]
    info = run_dir / "run_info.json"
    if info.exists():
        extra["device"] = json.loads(info.read_text()).get("device")
    if (run_dir / "summary.json").exists():
        extra["wall_s"] = json.loads((run_dir / "summary.json").read_text()).get("wall_s")
    entry["extra"] = extra
    return entry


def collect(out_dir) -> dict:
    """The summary of every run under ``out_dir`` (layout ``<set>/<figure>/<variant>/``)."""
    out_dir = Path(out_dir)
    runs, devices = [], set()
    for run_dir in sorted(out_dir.glob("*/*/*/")):
        entry = run_entry(run_dir, run_dir.parent.parent.name, run_dir.parent.name)
        if entry is not None:
            runs.append(entry)
            devices.add(entry["extra"].get("device"))
    devices.discard(None)
    return {
        "experiment": "idrrl_paper",
        "device": ", ".join(sorted(devices)) or "unknown",
        "wall_s": None,
        "runs": runs,
    }


if __name__ == "__main__":
    print(json.dumps(collect(sys.argv[1]), indent=1))
