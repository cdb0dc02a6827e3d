"""Which backend each tile-coded variant of some configs resolves to on this device.

    PYTHONPATH=. python3 scripts/bench/fused_coverage.py configs/idrrl_figures.yaml [--out coverage.json]

For every variant of the configs (a collection config stands for its members) whose algorithm
has the static ``backend`` option (qlearning, drrl, idrrl), resolves the static config and
calls ``qlearning.resolve_backend`` as the algorithm's ``make_trainer`` does (before any
demonstration is collected or anything compiles): ``auto`` is fused on a GPU where the kernel
covers the config. Prints one JSON row per variant (config, variant, algo, backend, and the
kernel's reason where it does not cover the config).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import yaml

import envs_mjx
from jaxrl_hrc.algos import qlearning as ql
from jaxrl_hrc.engine.config import load_config

ALGOS = ("qlearning", "drrl", "idrrl")


def member_paths(path: str) -> list[str]:
    """The config itself, or a collection's member configs (paths relative to it)."""
    doc = yaml.safe_load(Path(path).read_text())
    if doc.get("kind") != "collection":
        return [path]
    return [str(Path(path).parent / p) for p in doc["configs"].values()]


def resolve(v) -> dict:
    """One variant's resolved backend on this device, and why not fused where it is not."""
    from jaxrl_hrc.algos.drrl import drrl, idrrl
    from jaxrl_hrc.algos.fused.coverage import unsupported

    env, _ = envs_mjx.make(v.env_name, **v.env_static)
    if v.algo == "qlearning":
        cfg = ql.resolve_static(v.static)
    else:
        cfg = idrrl.resolve_static(v.static, drrl.STATIC_SCHEMA if v.algo == "drrl" else idrrl.STATIC_SCHEMA)
    return {"backend": ql.resolve_backend(cfg, env, v.algo), "fused_reason": unsupported(cfg, env, v.algo)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="+")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    rows = []
    for path in [m for c in a.configs for m in member_paths(c)]:
        for v in load_config(path).variants:
            if v.algo in ALGOS:
                rows.append(dict(config=path, variant=v.name, algo=v.algo, env=v.env_name, **resolve(v)))
                print(json.dumps(rows[-1]), flush=True)
    if a.out:
        Path(a.out).write_text(json.dumps({"rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
