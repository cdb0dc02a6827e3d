"""Measure a sweep's device memory against the preflight's estimate (``jaxrl_hrc.memory``).

The preflight plans memory groups from the carry's bytes per batch element times
``memory.PEAK_FACTOR`` (a guess, 3.0) and uses 60 % of the free memory. This script runs one
config through ``run_experiment`` and reports, for each variant, the carry's bytes per element,
the groups the preflight chose, and the device's peak bytes in use after the run, so that the
factor can be set from a measurement. Only the GPU allocator reports a peak (on the CPU the
peak is ``null``).

    PYTHONPATH=. python3 scripts/bench/sweep_memory.py configs/idrrl_swimmer6.yaml --variant idrrl \
        --set variants.1.static.total_steps=200000 --out sweep_memory.json
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

import jax  # noqa: E402

import envs_mjx  # noqa: E402
from jaxrl_hrc import memory  # noqa: E402
from jaxrl_hrc.algorithms import get_algorithm  # noqa: E402
from jaxrl_hrc.config import load_config, select_variants  # noqa: E402
from jaxrl_hrc.grid import build_batch, grid_points, take  # noqa: E402
from jaxrl_hrc.run_info import device_name, run_info  # noqa: E402
from jaxrl_hrc.sharding import batch_mesh  # noqa: E402
from jaxrl_hrc.sweep import run_experiment  # noqa: E402


def variant_plan(cfg, v, mesh, free: int) -> dict:
    """The preflight's view of one variant: bytes per element and the planned groups."""
    env, params = envs_mjx.make(v.env_name, **v.env_static)
    params = params.replace(**v.env_params)
    trainer = get_algorithm(v.algo).make_trainer(v.static, env)
    seeds = list(range(cfg.seed_offset, cfg.seed_offset + cfg.seeds))
    batch = build_batch(grid_points(cfg.axes, cfg.mode), seeds, v.hparams, params)
    one = jax.eval_shape(trainer.init, batch.keys[0], take(batch.hparams, 0), take(batch.env_params, 0))
    per = memory.tree_bytes(one)
    groups = memory.plan_groups(batch.size, per, mesh.devices.size, free, cfg.run["max_batch_per_group"])
    return {"variant": v.name, "batch": batch.size, "carry_bytes_per_element": per,
            "groups": [stop - start for start, stop in groups]}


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
    mesh = batch_mesh(None)
    free = memory.free_device_bytes(device)
    plans = [variant_plan(cfg, v, mesh, free) for v in cfg.variants]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_experiment(cfg, Path(tmp) / "run")  # progress on stderr: per-chunk times
    wall = time.perf_counter() - t0
    stats = device.memory_stats() or {}
    peak = stats.get("peak_bytes_in_use")
    for p in plans:
        largest = max(p["groups"]) * p["carry_bytes_per_element"]
        p["largest_group_carry_bytes"] = largest
        # the measured factor: peak bytes over the largest group's carry (an upper bound when
        # several variants ran, since the peak is over the whole run)
        p["measured_peak_factor"] = None if peak is None else round(peak / max(largest, 1), 3)
    record = {"config": args.config, "overrides": args.set, "device": device_name(), "free_bytes_before": free,
              "preflight_peak_factor": memory.PEAK_FACTOR, "peak_bytes_in_use": peak,
              "bytes_limit": stats.get("bytes_limit"), "wall_s": round(wall, 3), "variants": plans,
              "runs": summary["runs"], "versions": run_info().get("versions")}
    Path(args.out).write_text(json.dumps(record, indent=1))
    print(json.dumps({k: record[k] for k in ("device", "free_bytes_before", "peak_bytes_in_use", "wall_s")}))
    for p in plans:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
