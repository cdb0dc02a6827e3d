"""Curran et al.'s plotted metric (their ``utils::moving_average``) and the figure from run folders."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from jaxrl_hrc.studies.curran import blocks, figures, report


def test_authors_blocks_edge_cases():
    # 11 episodes, bins of 3: episode 0 alone; (0+1+2+3)/3; (4+5+6)/3; (7+8+9)/3; then 10 / (10 % 3)
    x, y = blocks.authors_blocks(np.arange(11.0), 3)
    assert list(x) == [0, 3, 6, 9, 10]
    np.testing.assert_allclose(y, [0.0, 2.0, 5.0, 8.0, 10.0])
    # 20 blocks of B give 21 points, as in the authors' CSV files
    assert len(blocks.authors_blocks(np.ones(200), 10)[1]) == 21


def test_equal_blocks():
    x, y = blocks.equal_blocks(np.arange(10.0), 3)  # the 10th episode is dropped
    assert list(x) == [3, 6, 9]
    np.testing.assert_allclose(y, [1.0, 4.0, 7.0])


def _cols(counts, variant="q"):
    rows = [(variant, s, e, float(s + e)) for s, c in enumerate(counts) for e in range(c)]
    v, s, e, r = zip(*rows)
    n = len(v)
    return {
        "variant": np.asarray(v, object),
        "env": np.asarray(["MountainCar3D"] * n, object),
        "seed": np.asarray(s),
        "point": np.zeros(n, int),
        "episode": np.asarray(e),
        "return": np.asarray(r),
        "end_step": 10 * (np.asarray(e) + 1),
    }


def test_run_blocks_cut_to_the_shortest_seed():
    out = blocks.run_blocks(_cols([45, 50, 61]), n_blocks=4)["q"]
    assert out["n_seeds"] == 3 and out["n_episodes"] == 44  # 45 cut to whole blocks of 11
    # seed s returns s + e: block means are s + (block centre); the mean over seeds adds 1
    np.testing.assert_allclose(out["blocks"]["mean"], [5.0 + 1, 16.0 + 1, 27.0 + 1, 38.0 + 1])
    np.testing.assert_allclose(out["blocks"]["sem"], np.std([0, 1, 2], ddof=1) / np.sqrt(3))
    assert out["blocks"]["x"] == [11, 22, 33, 44] and len(out["authors"]["x"]) == 5
    assert blocks.run_blocks(_cols([5, 6]), n_blocks=4) == {}  # fewer than 2 episodes per block


@pytest.fixture
def run_dir(tmp_path):
    cols = _cols([40, 40])
    pq.write_table(pa.table({k: pa.array(v.tolist()) for k, v in cols.items()}), tmp_path / "metrics.parquet")
    ev = {
        "variant": ["q"] * 4,
        "seed": [0, 0, 1, 1],
        "point": [0] * 4,
        "eval": [0, 1, 0, 1],
        "eval_step": [100, 400, 100, 400],
        "eval_return": [1.0, 3.0, 2.0, 4.0],
    }
    pq.write_table(pa.table(ev), tmp_path / "eval.parquet")
    return tmp_path


@pytest.mark.slow
def test_figure_from_run_folders(run_dir, tmp_path):
    png, js = tmp_path / "fig.png", tmp_path / "fig.json"
    assert figures.main([str(png), "--set", f"paper={run_dir}", "--blocks", "4", "--json", str(js)]) == 0
    data = json.loads(js.read_text())
    ev = data["paper"]["q"]["eval"]
    assert ev["x"] == [10.0, 40.0]  # 100 and 400 steps = 10 and 40 episodes of 10 steps done
    np.testing.assert_allclose(ev["mean"], [1.5, 3.5])
    assert png.stat().st_size > 1000
    again = tmp_path / "again.png"
    assert figures.main([str(again), "--from-json", str(js)]) == 0 and again.stat().st_size > 1000
    with pytest.raises(SystemExit):
        figures.main([str(png), "--set", "no-equals-sign"])


def test_report_entry_of_a_stopped_run(run_dir, tmp_path):
    tree = tmp_path / "out" / "authors" / "mc3d_fig2" / "q"
    tree.mkdir(parents=True)
    for name in ("metrics.parquet", "eval.parquet"):
        (tree / name).write_bytes((run_dir / name).read_bytes())
    (tree / "prefix.json").write_text(json.dumps({"q": {"updates_done": 3, "n_updates": 10}}))
    out = report.collect(tmp_path / "out")
    (entry,) = out["runs"]
    assert entry["variant"] == "q" and entry["n_seeds"] == 2
    assert entry["extra"]["config_set"] == "authors" and entry["extra"]["figure"] == "mc3d_fig2"
    assert entry["extra"]["finished"] is False and entry["extra"]["updates_done"] == 3
    np.testing.assert_allclose(entry["final_return_mean"], 3.5)  # the last evaluation's mean over seeds
    np.testing.assert_allclose(entry["auc_mean"], np.mean([19.5, 20.5]))  # seed s returns s + e, 40 episodes
    assert entry["extra"]["episodes_min"] == 40 and len(entry["extra"]["block_mean"]) == 20
