"""Every shipped config (full size, quick twins, the embedded demo) validates through the runner's
one loader without compiling; every full-size experiment has a CPU-sized twin of the same name
and shape; a couple of twins run end to end (slow tier)."""

import json
from pathlib import Path

import pytest

from jaxrl_hrc.engine.runner import KINDS, load_any

ROOT = Path(__file__).resolve().parents[2]
# configs/ and its subfolders (configs/paper/, ...); the twin of configs/A/B.yaml is configs/quick/A/B.yaml
FULL = sorted(p for p in (ROOT / "configs").rglob("*.yaml") if "quick" not in p.relative_to(ROOT / "configs").parts)
QUICK = sorted((ROOT / "configs" / "quick").rglob("*.yaml"))
EMBEDDED = sorted((ROOT / "jaxrl_hrc" / "configs").glob("*.yaml"))


def _id(path):
    return str(path.relative_to(ROOT))


def test_the_config_folders_are_populated():
    assert len(FULL) >= 5 and len(QUICK) >= len(FULL) - 1 and EMBEDDED


@pytest.mark.parametrize("path", FULL + QUICK + EMBEDDED, ids=_id)
def test_config_validates(path):
    kind, cfg, source = load_any(path)
    assert kind in KINDS and source == path
    if kind == "experiment":
        assert cfg.variants and cfg.seeds >= 1
        assert len({v.name for v in cfg.variants}) == len(cfg.variants)
    elif kind == "collection":
        assert cfg["members"] and set(cfg["members"]) == set(cfg["configs"])
        assert all(m.variants for m in cfg["members"].values())
    elif kind == "hrc_suite":
        assert cfg.regimes and cfg.dofs and cfg.seeds >= 1
    else:  # another study kind: its own parser validated it
        assert cfg is not None


def test_every_kind_is_shipped():
    kinds = {load_any(p)[0] for p in FULL + QUICK}
    assert kinds == set(KINDS), kinds


def _kinds(paths, base):
    return {str(p.relative_to(base)): load_any(p) for p in paths}


def test_every_full_experiment_has_a_quick_twin_of_the_same_shape():
    """A quick twin keeps the name, the kind, the env and the variants (names and algorithms) of
    its full-size config and shrinks only budgets. The HRC suite's reduced-size stand-ins
    (hrc_suite_*.yaml) share hrc_suite.yaml's twin."""
    full, quick = _kinds(FULL, ROOT / "configs"), _kinds(QUICK, ROOT / "configs" / "quick")
    missing = sorted(name for name, (kind, *_) in full.items() if kind != "hrc_suite" and name not in quick)
    assert not missing, f"no twin in configs/quick/: {missing}"
    assert "hrc_suite.yaml" not in full or "hrc_suite.yaml" in quick
    for name, (kind, cfg, _) in full.items():
        if name not in quick:
            continue
        q_kind, q_cfg, _ = quick[name]
        assert q_kind == kind, name
        if kind == "experiment":
            shape = [(v.name, v.algo, v.env_name) for v in cfg.variants]
            assert [(v.name, v.algo, v.env_name) for v in q_cfg.variants] == shape, name
            assert q_cfg.seeds <= cfg.seeds, name
        elif kind == "collection":
            assert set(q_cfg["members"]) == set(cfg["members"]) and q_cfg["collect"] == cfg["collect"], name
            # the quick collection gathers the quick members, not the full-size ones
            for member, path in q_cfg["configs"].items():
                assert (ROOT / "configs" / "quick" / Path(name).parent / path).is_file(), (name, member)
        elif kind == "hrc_suite":
            assert set(q_cfg.regimes) <= set(cfg.regimes) and set(q_cfg.dofs) <= set(cfg.dofs), name


SHRINK = ["run.plots=false", "run.chunks=1"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["qlearning_mountaincar2d", "idrrl_swimmer3"])
def test_quick_twin_runs_end_to_end(name, tmp_path):
    """A quick twin as shipped (only plots off, one chunk) through the public entry point."""
    import jaxrl_hrc

    path = ROOT / "configs" / "quick" / f"{name}.yaml"
    _, cfg, _ = load_any(path)
    summary = jaxrl_hrc.run_experiment(str(path), tmp_path, overrides=SHRINK, show_progress=False)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert [r["variant"] for r in on_disk["runs"]] == [v.name for v in cfg.variants]
    assert on_disk["runs"] == json.loads(json.dumps(summary["runs"]))
    for run in on_disk["runs"]:
        assert run["n_seeds"] == cfg.seeds and run["final_return_mean"] is not None
