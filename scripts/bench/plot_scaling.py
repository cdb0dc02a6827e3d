"""Scaling plots for docs/benchmarks.md from the raw benchmark files.

    PYTHONPATH=. python3 scripts/bench/plot_scaling.py --raw docs/results/raw --out docs/results/bench_scaling.png

Left: throughput (steps/s) against batch size, one line per implementation (ours and the
peers measured in the same run). Right: wall time of one batched step, batch / throughput
(µs); a flat line means a fixed per-step cost (launch/latency bound: more batch is free), a
line rising with batch means the card is saturated (throughput bound).
Each line's legend names the card its raw file was measured on.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def series(raw: Path):
    """(label, batches, steps_per_s) for every workload line in the raw files present."""
    out = []
    load = lambda n: json.loads((raw / n).read_text()) if (raw / n).exists() else None  # noqa: E731
    mc = load("mountain_car.json")
    if mc:
        for impl in sorted({r["impl"] for r in mc["results"]}):
            rows = sorted((r["batch"], r["steps_per_s"]) for r in mc["results"] if r["impl"] == impl)
            out.append((f"MountainCar2D {impl} [{mc['device']}]", *zip(*rows)))
    sw = load("swimmer.json")
    if sw:
        keys = sorted({(r["impl"], r.get("n_links"), r.get("solver")) for r in sw["results"]}, key=str)
        for impl, n, solver in keys:
            rows = sorted((r["batch"], r["steps_per_s"]) for r in sw["results"]
                          if (r["impl"], r.get("n_links"), r.get("solver")) == (impl, n, solver))
            out.append((f"swimmer{n} {impl}{'/' + solver if solver else ''} [{sw['device']}]", *zip(*rows)))
    bt = load("ball_table.json")
    if bt:
        rows = sorted((r["batch"], r["env_steps_per_s"]) for r in bt["rows"])
        out.append((f"BallTable [{bt['device']}]", *zip(*rows)))
    ql = load("qlearning.json")
    if ql:
        for ts in sorted({r["table_size"] for r in ql["results"]}):
            rows = sorted((r["n_seeds"], r["agent_steps_per_s"]) for r in ql["results"]
                          if r["table_size"] == ts and r.get("agent_steps_per_s"))
            if rows:
                name = "dense" if ts == 0 else f"hashed {ts}"
                out.append((f"Q-learning MC3D {name} (seeds) [{ql['device']}]", *zip(*rows)))
    return out


def plot(raw: Path, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5), dpi=110)
    for label, batch, rate in series(raw):
        a.loglog(batch, rate, "o-", ms=3, lw=1.2, label=label)
        b.loglog(batch, [n / r * 1e6 for n, r in zip(batch, rate)], "o-", ms=3, lw=1.2, label=label)
    a.set(xlabel="batch (envs, or seeds for Q-learning)", ylabel="steps / s", title="throughput")
    b.set(xlabel="batch (envs, or seeds for Q-learning)", ylabel="µs per batched step (batch / throughput)",
          title="time of one step of the whole batch")
    for ax in (a, b):
        ax.grid(alpha=0.3, which="both")
    a.legend(fontsize=6.5)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--raw", default="docs/results/raw")
    ap.add_argument("--out", default="docs/results/bench_scaling.png")
    a = ap.parse_args()
    print(plot(Path(a.raw), Path(a.out)))


if __name__ == "__main__":
    main()
