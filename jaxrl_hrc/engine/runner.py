"""One entry point for every config kind, shared by the CLI and the Python API.

A config's top-level ``kind`` picks how it runs:

- ``experiment`` (the default): one sweep (``jaxrl_hrc.engine.sweep.run_experiment``).
- a study kind of ``jaxrl_hrc.studies.STUDIES`` (``hrc_suite``: the ball-table study of
  Haslum 2019), parsed and run by that study's own module.
- ``collection``: several experiment configs run one after another into ``OUT/<name>/``,
  with their summaries gathered into ``OUT/<group>.json`` and ``OUT/summary.json``.

Every kind writes ``OUT/summary.json`` in the format of ``docs/guide/results.md``, and every
kind holds the lock of ``OUT`` (``engine.store.lock``) while it runs: the runs nested inside
(a collection's members, a suite's training folders) write under that one lock.
"""

from __future__ import annotations

import time
from pathlib import Path

from jaxrl_hrc.core.schema import ConfigError, Field, validate
from jaxrl_hrc.engine import interrupt
from jaxrl_hrc.engine.config import apply_overrides, parse_config, read_yaml, select_variants
from jaxrl_hrc.engine.store.atomic import atomic_write_json
from jaxrl_hrc.engine.store.lock import hold_folder
from jaxrl_hrc.studies import STUDIES, study_functions

KINDS = ("experiment", *STUDIES, "collection")
EMBEDDED_DIR = Path(__file__).resolve().parents[1] / "configs"
COLLECTION_SCHEMA = {
    "kind": Field(str, "collection", choices=("collection",)),
    "experiment": Field(str, doc="name of the collection"),
    "description": Field(str, ""),
    "configs": Field(dict, doc="member name -> experiment config path, relative to this file"),
    "collect": Field(dict, {}, doc="group name -> member names gathered into OUT/<group>.json"),
}


def resolve_config_path(config) -> Path:
    """A config path, or the name of an embedded config (``demo``)."""
    path = Path(config)
    embedded = EMBEDDED_DIR / f"{config}.yaml"
    if not path.exists() and embedded.exists():
        return embedded
    return path


def config_kind(raw) -> str:
    kind = raw.get("kind", "experiment") if isinstance(raw, dict) else "experiment"
    if kind not in KINDS:
        raise ConfigError(f"kind: {kind!r} is not allowed; allowed: {', '.join(KINDS)}")
    return kind


def load_any(config, overrides=()) -> tuple[str, object, Path | None]:
    """(kind, parsed config, source path) of a path, embedded name, raw dict or parsed config."""
    from jaxrl_hrc.engine.config import ExperimentConfig

    if isinstance(config, ExperimentConfig):
        return "experiment", config, None
    source = None
    if isinstance(config, dict):
        raw = config
    else:
        source = resolve_config_path(config)
        raw = read_yaml(source)
    kind = config_kind(raw)
    raw = apply_overrides(raw, list(overrides)) if raw and kind != "collection" else raw
    if kind == "experiment":
        return kind, parse_config(raw), source
    if kind in STUDIES:
        parse, _ = study_functions(kind)
        return kind, parse(raw), source
    top = validate("", raw, COLLECTION_SCHEMA)
    base = source.parent if source else Path(".")
    members = {name: base / str(rel) for name, rel in top["configs"].items()}
    for name, path in members.items():
        if not path.is_file():
            raise ConfigError(f"configs.{name}: no such file {str(path)!r}")
    for group, names in top["collect"].items():
        for name in names if isinstance(names, list) else [names]:
            if name not in members:
                raise ConfigError(f"collect.{group}: {name!r} is not a member; allowed: {', '.join(members)}")
    top["members"] = {name: _load_member(path, overrides) for name, path in members.items()}
    return kind, top, source


def _load_member(path: Path, overrides):
    raw = read_yaml(path)
    if config_kind(raw) != "experiment":
        raise ConfigError(f"configs: {str(path)!r} is not an experiment config")
    return parse_config(apply_overrides(raw, list(overrides)) if raw else raw)


def default_out_dir(kind: str, cfg) -> Path:
    name = cfg["experiment"] if kind == "collection" else cfg.experiment
    return Path("runs") / name


def run_config(
    config, out_dir=None, overrides=(), variants=(), resume: bool = False, show_progress: bool = True
) -> dict:
    """Validate ``config`` (path, embedded name, mapping or ExperimentConfig), run it into
    ``out_dir`` (default ``runs/<experiment>``) and return its summary dict."""
    kind, cfg, _ = load_any(config, overrides)
    if variants:
        if kind != "experiment":
            raise ConfigError(f"--variant: a {kind} config has no variants to select")
        cfg = select_variants(cfg, variants)
    out = Path(out_dir) if out_dir is not None else default_out_dir(kind, cfg)
    with hold_folder(out):  # the folder the user named: nested runs inside it lock nothing more
        if kind == "experiment":
            from jaxrl_hrc.engine.sweep import run_experiment

            return run_experiment(cfg, out, resume=resume, show_progress=show_progress)
        if kind in STUDIES:
            _, run = study_functions(kind)
            summary = run(cfg, out, show_progress=show_progress)
            atomic_write_json(out / "summary.json", summary)
            return summary
        return _run_collection(cfg, out, resume, show_progress)


def _run_collection(cfg: dict, out: Path, resume: bool, show_progress: bool) -> dict:
    from jaxrl_hrc.engine.store.run_info import device_name
    from jaxrl_hrc.engine.sweep import run_experiment

    t0 = time.perf_counter()
    summaries = {}
    for name, member in cfg["members"].items():
        signum = interrupt.requested()
        if signum:  # between members: nothing in flight, every finished member is on disk
            raise interrupt.Interrupted(signum, f"before member {name!r}; the finished members are kept")
        summaries[name] = run_experiment(member, out / name, resume=resume, show_progress=show_progress)
    for group, names in cfg["collect"].items():
        names = names if isinstance(names, list) else [names]
        atomic_write_json(out / f"{group}.json", _gathered(group, [summaries[n] for n in names], device_name()))
    summary = _gathered(cfg["experiment"], list(summaries.values()), device_name())
    summary["wall_s"] = round(time.perf_counter() - t0, 3)
    atomic_write_json(out / "summary.json", summary)
    return summary


def _gathered(name: str, summaries: list[dict], device: str) -> dict:
    return {
        "experiment": name,
        "device": device,
        "wall_s": round(sum(s["wall_s"] for s in summaries), 3),
        "runs": [r for s in summaries for r in s["runs"]],
    }
