"""Benchmark helpers shared by ``scripts/bench/*``: timing of jitted programs, batch sweeps,
and the ``docs/results/benchmarks.json`` entry format (issue 10)."""
from __future__ import annotations

import datetime
import json
import os
import time

import jax
import numpy as np

from jaxrl_hrc.run_info import versions


def time_program(fn, key, repeats: int = 3):
    """(compile + first call seconds, fastest of ``repeats`` later calls) for ``fn(key)``.

    The minimum filters out noise from other processes; later calls use fresh keys so
    nothing is cached.
    """
    t0 = time.perf_counter()
    jax.block_until_ready(fn(key))
    compile_s = time.perf_counter() - t0
    best = np.inf
    for i in range(repeats):
        t1 = time.perf_counter()
        jax.block_until_ready(fn(jax.random.fold_in(key, i + 1)))
        best = min(best, time.perf_counter() - t1)
    return compile_s, best


def write_json(path, doc) -> None:
    """Write ``doc`` atomically, so a killed benchmark keeps the rows measured so far."""
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, path)


def sweep_batches(doc, out, impl, make, batches, steps, max_call_s, extra, repeats):
    """Time ``make(batch, steps)`` for every batch, shrinking steps so a call stays short.

    Appends rows ``{impl, batch, steps, compile_s, run_s, steps_per_s, **extra}`` to
    ``doc["results"]`` and rewrites ``out`` after each.
    """
    per_env_step = None
    for batch in batches:
        n_steps = steps
        if per_env_step is not None:  # linear extrapolation is an upper bound on accelerators
            est = per_env_step * batch * steps
            n_steps = int(min(steps, max(10, steps * max_call_s / max(est, 1e-9))))
        compile_s, run_s = time_program(make(batch, n_steps), jax.random.PRNGKey(batch), repeats)
        per_env_step = run_s / (batch * n_steps)
        row = dict(impl=impl, batch=batch, steps=n_steps, compile_s=round(compile_s, 3),
                   run_s=round(run_s, 5), steps_per_s=batch * n_steps / run_s, **extra)
        doc["results"].append(row)
        print(f"{impl} {extra} batch={batch:6d} steps={n_steps:5d} "
              f"{row['steps_per_s']:.3e} steps/s (compile {compile_s:.1f}s)", flush=True)
        write_json(out, doc)


def device_kind() -> str:
    dev = jax.devices()[0]
    return getattr(dev, "device_kind", str(dev)) if dev.platform != "cpu" else "cpu"


def entry(name: str, batch: int, steps_per_s: float, compile_s: float, notes: str = "", peer=None,
          peer_steps_per_s=None, n_devices: int = 1, **more) -> dict:
    """One ``benchmarks.json`` entry in the format of issue 10."""
    out = {"name": name, "device": device_kind(), "date": datetime.date.today().isoformat(),
           "versions": versions(), "batch": batch, "n_devices": n_devices, "steps_per_s": steps_per_s,
           "peer": peer, "peer_steps_per_s": peer_steps_per_s, "compile_s": compile_s, "notes": notes}
    out.update(more)
    return out
