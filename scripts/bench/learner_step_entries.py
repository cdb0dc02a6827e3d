"""``learner_step_<env>_<algo>`` entries of ``docs/results/benchmarks.json`` from a
``scripts/bench/learner_step.py`` raw file (``collect_entries.collect`` calls it).

Each entry is the fused kernel's µs per batched learner step (``us_per_step``) beside the XLA
program's in the same run (``peer_us_per_step``); ``steps_per_s`` is agent-steps/s (seeds ×
steps per second), so the table's ratio is fused / XLA throughput. IDRRL is timed from its
first stage and from its last (every frozen stage read): the entry is the last stage (the
heavier one, where a long run spends most of its steps), the first stage's numbers are in
``us_per_step_first_stage`` / ``peer_us_per_step_first_stage``.

    PYTHONPATH=. python3 scripts/bench/learner_step_entries.py RUN/learner_step.json [RUN2/...] \
        [--raw docs/results/raw/learner_step.json] [--into docs/results/benchmarks.json]

merges runs (rows tagged ``run``) into the raw file and updates only these entries.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ALGO_TAG = {"qlearning": "q", "drrl": "drrl", "idrrl": "idrrl"}


def _key(r: dict) -> tuple:
    return (r.get("case"), r.get("algo"), r.get("stage", "first"))


def _check_note(c: dict | None) -> str:
    if not c or "max_abs_weight_diff" not in c:
        return ""
    same = c["n_episodes_equal"] and c["time_equal"] and c["tiles_equal"]
    return (
        f"; Q-learning kernel vs its reference on the card ({c['seeds']} seeds x {c['steps']} steps): episodes, "
        f"times and tiles equal {same}, max |weight difference| {c['max_abs_weight_diff']:.2g} of max |weight| "
        f"{c['max_abs_weight']:.2g}"
    )


def _notes(r: dict, peer: dict | None, first: tuple, check: str) -> str:
    compile_note = f", compile {r['compile_s']} s (xla {peer['compile_s']} s)" if peer and "compile_s" in r else ""
    if compile_note and "lower_s" in r:  # learner_step.py compiles every program on host threads at once
        compile_note += " (wall time of a compile beside the run's other compiles on the host's threads)"
    ret = (
        f"; mean training return of the episodes of the timed run: fused {r['mean_episode_return']:.4g}, "
        f"xla {peer['mean_episode_return']:.4g} (different random streams; one run of each)"
        if peer
        else ""
    )
    stage = (
        f"; every learner in its last stage (from the first stage: fused {first[0]} µs, xla {first[1]} µs)"
        if r.get("stage") == "last"
        else ""
    )
    return (
        f"{r['env']} {r['algo']} (configs' {r['variant']} variant), {r['steps']} steps per launch, median of "
        f"{len(r['us_per_step_each'])} timed calls, evaluations off{compile_note}{stage}; peer: backend xla in the "
        f"same process{ret}{check}; raw/learner_step.json"
    )


def learner_step_entries(ls: dict, entry) -> list[dict]:
    """The entries of raw file ``ls``; ``entry`` is ``collect_entries``' entry builder."""
    # a row marked invalid (a kernel past its int32 offsets) is no measurement
    rows = [r for r in ls["results"] if "us_per_step" in r and "num_warps" not in r and "invalid" not in r]
    fused, xla = {}, {}
    for r in rows:  # per key the latest run that timed both backends (else the latest fused row)
        (fused if r["backend"] == "fused" else xla).setdefault(_key(r), {})[r.get("run", 0)] = r
    checks = {c["case"]: c for c in ls.get("fused_check", [])}
    out = []
    for key, by_run in fused.items():
        case, algo, stage = key
        if stage == "first" and (case, algo, "last") in fused:
            continue  # the last-stage row stands for IDRRL
        both = [i for i in by_run if i in xla.get(key, {})]
        run = max(both) if both else max(by_run)
        r, peer = by_run[run], xla.get(key, {}).get(run)
        f0 = fused.get((case, algo, "first"), {}).get(run, {})
        x0 = xla.get((case, algo, "first"), {}).get(run, {})
        first = (f0.get("us_per_step"), x0.get("us_per_step"))
        check = _check_note(checks.get(case)) if algo == "qlearning" else ""
        e = entry(
            ls,
            f"learner_step_{r['env']}_{ALGO_TAG.get(algo, algo)}",
            r["seeds"],
            r["seeds"] * 1e6 / r["us_per_step"],
            r.get("compile_s", r.get("compile_plus_first_s")),
            notes=_notes(r, peer, first, check),
            peer="backend xla (lax.scan)" if peer else None,
            peer_steps_per_s=peer and r["seeds"] * 1e6 / peer["us_per_step"],
            us_per_step=r["us_per_step"],
            peer_us_per_step=peer and peer["us_per_step"],
        )
        if stage == "last":
            e.update(us_per_step_first_stage=first[0], peer_us_per_step_first_stage=first[1])
        out.append(dict(e, device=ls["device"], date=ls.get("date")))
    return out


def merge(paths: list[str]) -> dict:
    """One raw file from several learner_step.py runs on one kind of card: their rows, each
    tagged with its run's index (``run``), and the runs' commands, dates and versions."""
    docs = [json.loads(Path(p).read_text()) for p in paths]
    devices = {d["device"] for d in docs}
    if len(devices) != 1:
        raise ValueError(f"runs on different cards: {sorted(devices)}")
    out = {k: docs[-1][k] for k in ("device", "date", "versions")}
    out["command"] = " ; ".join(d["command"] for d in docs)
    out["runs"] = [{k: d.get(k) for k in ("command", "date", "versions")} for d in docs]
    for key in ("results", "scaling", "ablation", "fused_check"):
        out[key] = [dict(r, run=i) for i, d in enumerate(docs) for r in d.get(key, [])]
    return out


def main(argv=None) -> int:
    """Merge raw files into ``--raw`` and write their entries into ``--into`` (only the
    ``learner_step_*`` entries that have an XLA peer in the same run; the others are kept)."""
    from jaxrl_hrc.engine.store.atomic import atomic_write_json
    from scripts.bench.collect_entries import _measured
    from scripts.bench.timing import entry as _entry

    ap = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="learner_step.json files of one card kind")
    ap.add_argument("--raw", default="docs/results/raw/learner_step.json")
    ap.add_argument("--into", default="docs/results/benchmarks.json")
    a = ap.parse_args(argv)
    ls = merge(a.runs)
    Path(a.raw).write_text(json.dumps(ls, indent=1) + "\n")
    doc = json.loads(Path(a.into).read_text())
    new = [e for e in learner_step_entries(ls, lambda src, *x, **k: {**_entry(*x, **k), **_measured(src)}) if e["peer"]]
    names = {e["name"] for e in new}
    doc["entries"] = [e for e in doc["entries"] if e["name"] not in names] + new
    atomic_write_json(a.into, doc)  # as run_all.py writes it
    for e in new:
        print(e["name"], e["us_per_step"], e["peer_us_per_step"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
