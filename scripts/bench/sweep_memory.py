"""Measure a sweep's device memory against what the memory check planned (``jaxrl_hrc.memory``).

The sweep plans memory groups from the carry's bytes per batch element times a first guess,
then reads the compiled chunk program's peak from XLA's memory analysis and replans if the
first group does not fit 60 % of the free memory. This script runs one config through
``run_experiment`` and reports the compiled peaks the check read, the groups it chose (from the
sweep's log), and the allocator's peak bytes in use after the run, which tells whether XLA's
analysis is a sound bound on this card. Only the GPU allocator reports a peak (on the CPU it is
``null``).

    PYTHONPATH=. python3 scripts/bench/sweep_memory.py configs/idrrl_swimmer6.yaml --variant idrrl \
        --set variants.1.static.total_steps=100000 --out sweep_memory.json
"""
from __future__ import annotations

import argparse
import json
import logging
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import jax  # noqa: E402

from jaxrl_hrc import memory  # noqa: E402
from jaxrl_hrc.config import load_config, select_variants  # noqa: E402
from jaxrl_hrc.run_info import device_name, run_info  # noqa: E402
from jaxrl_hrc.sweep import run_experiment  # noqa: E402


class _Lines(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.lines = []

    def emit(self, record):
        self.lines.append(record.getMessage())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", required=True, help="JSON file to write")
    args = ap.parse_args(argv)
    cfg = load_config(Path(args.config), args.set)
    if args.variant:
        cfg = select_variants(cfg, args.variant)
    device = jax.local_devices()[0]
    free = memory.free_device_bytes(device)
    lines = _Lines()
    logging.getLogger("jaxrl_hrc.sweep").addHandler(lines)
    logging.getLogger("jaxrl_hrc.sweep").setLevel(logging.INFO)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_experiment(cfg, Path(tmp) / "run")  # progress on stderr: per-chunk times
    wall = time.perf_counter() - t0
    stats = device.memory_stats() or {}
    peaks = [int(m) for line in lines.lines for m in re.findall(r"compiled chunk peak (\d+) bytes", line)]
    record = {"config": args.config, "overrides": args.set, "device": device_name(), "free_bytes_before": free,
              "usable_fraction": memory.USABLE_FRACTION, "first_guess_factor": memory.FIRST_GUESS_FACTOR,
              "compiled_peak_bytes_checked": peaks, "sweep_log": lines.lines,
              "allocator_peak_bytes_in_use": stats.get("peak_bytes_in_use"), "bytes_limit": stats.get("bytes_limit"),
              "wall_s": round(wall, 3), "runs": summary["runs"], "versions": run_info().get("versions")}
    Path(args.out).write_text(json.dumps(record, indent=1))
    print(json.dumps({k: record[k] for k in ("device", "free_bytes_before", "compiled_peak_bytes_checked",
                                             "allocator_peak_bytes_in_use", "wall_s")}))
    print("\n".join(lines.lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
