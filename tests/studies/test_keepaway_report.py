"""The Keepaway results writer: the committed JSON keeps the summary format and adds the
command, date, versions and claims; curves and figures go to raw/keepaway_*."""

import json

import pytest

from jaxrl_hrc.studies.keepaway import report


def _run(variant, final, hours=50.0):
    extra = {"initial_return_mean": 6.0, "final_return_sd": 1.0, "hours_trained": hours}
    return {"variant": variant, "env": "Keepaway3v2", "n_seeds": 10, "final_return_mean": final,
            "final_return_sem": 0.3, "auc_mean": 10.0, "auc_sem": 0.2, "extra": extra}  # fmt: skip


def test_write_gathers_summary_claims_curves_and_figures(tmp_path):
    run = tmp_path / "run"
    (run / "plots").mkdir(parents=True)
    summary = {"experiment": "keepaway", "device": "NVIDIA H100 80GB HBM3", "wall_s": 400.0,
               "runs": [_run("cmac", 24.0), _run("vqql", 17.0), _run("evolution", 30.0, 20.0)]}  # fmt: skip
    (run / "summary.json").write_text(json.dumps(summary))
    (run / "run_info.json").write_text(json.dumps({"versions": {"jax": "0.11.2", "flax": "x"}, "date": "D"}))
    (run / "config.json").write_text(json.dumps({"runs": 10}))
    (run / "curves.json").write_text("{}")
    (run / "plots" / "fig14_cmac.png").write_bytes(b"png")
    doc = report.write(run, "bash scripts/gpu/keepaway.sh", tmp_path / "docs")
    on_disk = json.loads((tmp_path / "docs" / "keepaway.json").read_text())
    assert on_disk == json.loads(json.dumps(doc))
    assert on_disk["runs"] == summary["runs"] and on_disk["device"] == summary["device"]
    assert on_disk["command"] == "bash scripts/gpu/keepaway.sh" and on_disk["date"] == "D"
    assert on_disk["versions"] == {"jax": "0.11.2"}
    verdicts = {c["id"]: c["holds"] for c in on_disk["claims"]}
    assert verdicts["cmac_best"] is False and verdicts["cmac_final"] is True and verdicts["srl2_m5_final"] is None
    assert (tmp_path / "docs" / "raw" / "keepaway_fig14_cmac.png").read_bytes() == b"png"
    assert (tmp_path / "docs" / "raw" / "keepaway_curves.json").exists()
    md = report.numbers_markdown(doc)
    assert "| cmac | 10 | 50.0 | 6.00 | 24.00 ± 1.00 | 10.00 |" in md and "| evolution | 10 | 20.0 |" in md
    assert "does not hold" in md and "raw/keepaway_fig17_summary.png" in md


@pytest.mark.slow  # draws Figs. 13-17 with matplotlib: seconds on a busy CPU
def test_write_merges_the_value_based_and_evolution_folders(tmp_path):
    curve = {"hours": [1.0, 2.0], "duration": [[6.0, 9.0], [6.5, 10.0]]}
    for folder, runs, name, partial in (("td", [_run("cmac", 24.0)], "cmac", False), ("evo", [_run("evolution", 13.0)], "evolution", True)):  # fmt: skip
        d = tmp_path / folder
        d.mkdir()
        summary = {"experiment": "keepaway", "device": "H100", "wall_s": 100.0 if partial else 300.0, "runs": runs,
                   "timing": {name: {"wall_s": 1.0}}, **({"partial": True} if partial else {})}  # fmt: skip
        (d / "summary.json").write_text(json.dumps(summary))
        (d / "curves.json").write_text(json.dumps({"curves": {name: curve}}))
        (d / "run_info.json").write_text(json.dumps({"versions": {"jax": "0.11.2"}, "date": folder}))
    doc = report.write([tmp_path / "td", tmp_path / "evo"], "cmd", tmp_path / "docs")
    assert [r["variant"] for r in doc["runs"]] == ["cmac", "evolution"] and doc["date"] == "td"
    assert (
        doc["partial"] is True
        and doc["wall_s"] == 300.0
        and doc["timing"] == {"td": {"cmac": {"wall_s": 1.0}}, "evo": {"evolution": {"wall_s": 1.0}}}
    )
    assert {c["id"]: c["holds"] for c in doc["claims"]}["evolution_final"] is True
    raw = tmp_path / "docs" / "raw"
    assert set(json.loads((raw / "keepaway_curves.json").read_text())["curves"]) == {"cmac", "evolution"}
    assert (raw / "keepaway_fig16_evolution.png").exists() and (raw / "keepaway_fig17_summary.png").exists()
