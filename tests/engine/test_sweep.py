"""Sweep engine in one process: grids, batch stacking, memory groups, chunking, NaN flags, refusals,
TensorBoard scalars (across processes and devices: test_sweep_devices.py)."""

import dataclasses
import json
import logging
import math
import re
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxrl_hrc.engine.config import parse_config
from jaxrl_hrc.engine.grid import grid_points
from jaxrl_hrc.engine.memory import MemoryError_, plan_groups
from jaxrl_hrc.engine.sweep import RunDirError, run_experiment
from tests.engine.sweep_configs import read_table as _table
from tests.engine.sweep_configs import sweep_config as _cfg


def test_grid_points_cartesian_and_zip():
    axes = {"hparams.a": [1, 2], "env.b": [3, 4, 5]}
    pts = grid_points(axes, "cartesian")
    assert len(pts) == 6 and pts[0] == {"hparams.a": 1, "env.b": 3} and pts[-1] == {"hparams.a": 2, "env.b": 5}
    z = grid_points({"hparams.a": [1, 2], "env.b": [3, 4]}, "zip")
    assert z == [{"hparams.a": 1, "env.b": 3}, {"hparams.a": 2, "env.b": 4}]
    assert grid_points({}, "cartesian") == [{}]


def test_results_folder_and_batch_equals_single_runs(tmp_path):
    cfg = parse_config(_cfg(axes={"env.max_steps": [100, 150]}))
    summary = run_experiment(cfg, tmp_path / "a", show_progress=False)
    for name in ("config.yaml", "metrics.parquet", "summary.json", "run_info.json"):
        assert (tmp_path / "a" / name).exists()
    assert len(summary["runs"]) == 2 and {r["extra"]["env.max_steps"] for r in summary["runs"]} == {100.0, 150.0}
    for r in summary["runs"]:
        assert set(r) == {
            "variant",
            "env",
            "n_seeds",
            "final_return_mean",
            "final_return_sem",
            "auc_mean",
            "auc_sem",
            "extra",
        }
    t = _table(tmp_path / "a" / "metrics.parquet")
    assert set(t) >= {"variant", "env", "seed", "point", "env.max_steps", "episode", "return", "length"}
    lengths = np.asarray(t["length"])[np.asarray(t["env.max_steps"]) == 100]
    assert lengths.max() == 100  # the grid value reached the env
    # one seed alone gives the same episodes as inside the batch (vmap consistency)
    one = parse_config(
        dict(
            _cfg(seeds=1, axes={"env.max_steps": [150]}),
            sweep={"seeds": 1, "seed_offset": 2, "axes": {"env.max_steps": [150]}},
        )
    )
    run_experiment(one, tmp_path / "b", show_progress=False)
    t1 = _table(tmp_path / "b" / "metrics.parquet")
    sel = (np.asarray(t["seed"]) == 2) & (np.asarray(t["env.max_steps"]) == 150)
    np.testing.assert_array_equal(np.asarray(t["return"])[sel], np.asarray(t1["return"]))


@pytest.mark.slow
def test_memory_groups_give_identical_results(tmp_path, caplog):
    run_experiment(parse_config(_cfg(seeds=5)), tmp_path / "a", show_progress=False)
    with jax.log_compiles(), caplog.at_level(logging.WARNING):
        run_experiment(parse_config(_cfg(seeds=5, group=2)), tmp_path / "b", show_progress=False)
    assert _table(tmp_path / "a" / "metrics.parquet") == _table(tmp_path / "b" / "metrics.parquet")
    # groups of 2, 2 and 1 (padded to 2) and chunks of 4, 4 and 2 updates share one program
    compiles = [r.getMessage() for r in caplog.records if r.getMessage().startswith("Compiling ")]
    assert sum("sweep_chunk" in m for m in compiles) == 1, compiles
    assert len(list((tmp_path / "b" / "checkpoints").glob("*.npz"))) == 3
    # each checkpoint records every chunk's wall time (10 updates in 3 chunks -> 3 entries)
    with np.load(tmp_path / "b" / "checkpoints" / "random__g0.npz") as z:
        meta = json.loads(bytes(z["__meta__"]).decode())
    assert meta["updates_done"] == 10 and len(meta["chunk_s"]) == 3 and all(t > 0 for t in meta["chunk_s"])


@pytest.mark.slow
def test_memory_check_replans_from_the_compiled_program(tmp_path, monkeypatch, caplog):
    from jaxrl_hrc.engine import memory

    def peaks():  # what the memory check read, from the sweep's log
        return [int(m) for m in re.findall(r"compiled chunk peak (\d+) bytes", caplog.text)]

    class NoAnalysis:
        def memory_analysis(self):
            return None

    assert memory.compiled_peak_bytes(NoAnalysis()) is None
    monkeypatch.setattr(memory, "FIRST_GUESS_FACTOR", 1e-6)  # the first plan: all 5 seeds in one group
    with caplog.at_level(logging.INFO, logger="jaxrl_hrc.engine.sweep"):
        run_experiment(parse_config(_cfg(seeds=5)), tmp_path / "a", show_progress=False)
        first = peaks()
        assert len(first) == 1 and first[0] > 0 and "memory groups [5]" in caplog.text
        # now the usable memory is 80 % of that group's compiled peak: the sweep must split the seeds
        budget = int(first[0] * 0.8)
        monkeypatch.setattr(memory, "free_device_bytes", lambda device=None: int(budget / memory.USABLE_FRACTION) + 1)
        caplog.clear()
        run_experiment(parse_config(_cfg(seeds=5)), tmp_path / "b", show_progress=False)
    assert "replanned memory groups from the compiled program" in caplog.text
    assert "memory groups [5]" not in caplog.text and peaks()[-1] <= budget  # the group that ran fits
    assert _table(tmp_path / "a" / "metrics.parquet") == _table(tmp_path / "b" / "metrics.parquet")


def test_plan_groups():
    assert plan_groups(10, 100, 1, 10**9) == [(0, 10)]
    assert plan_groups(10, 100, 2, 10**9, max_per_group=4) == [(0, 4), (4, 8), (8, 10)]
    # balanced: room for 18 of 20 gives 10 + 10 (not 18 + 2); on 2 devices whole rows per device
    assert plan_groups(20, 100, 1, 18 * 300 / 0.6) == [(0, 10), (10, 20)]
    assert plan_groups(21, 100, 1, 18 * 300 / 0.6) == [(0, 11), (11, 21)]
    assert plan_groups(10, 100, 2, 4 * 300 / 0.6) == [(0, 6), (6, 10)]
    groups = plan_groups(100, 1000, 1, 3000 * 10 / 0.6)  # room for 10 elements
    assert groups[0] == (0, 10) and len(groups) == 10
    with pytest.raises(MemoryError_, match=r"one batch element needs about .* MiB .* the device has .* MiB free"):
        plan_groups(4, 2**30, 1, 2**20)


def test_check_group_peak_gives_the_replan_bytes():
    from jaxrl_hrc.engine import memory

    memory.check_group_peak(1000, 10.0, 4, budget=1000)  # fits exactly: no error
    with pytest.raises(memory.GroupTooLarge, match="needs 1001 bytes per device, 1000 usable") as err:
        memory.check_group_peak(1001, 10.0, 4, budget=1000)
    assert err.value.bytes_per_element == 251  # ceil(1001 / 4): the peak spread over the group
    with pytest.raises(memory.GroupTooLarge) as err:  # no analysis: the carry times PEAK_FACTOR
        memory.check_group_peak(None, 10.0, 4, budget=10**9)
    assert err.value.bytes_per_element == int(10.0 * memory.PEAK_FACTOR)
    # the replanned groups fit the budget by the peak they were planned from
    groups = plan_groups(20, 251, 1, 1000 / memory.USABLE_FRACTION, peak_factor=1.0)
    assert max(b - a for a, b in groups) * 251 <= 1000


def test_nan_elements_are_flagged_not_fatal(tmp_path):
    # 290-step updates: episodes (150 steps) do not end on update boundaries
    cfg = parse_config(_cfg(total=2900, per=290, axes={"env.gravity": [0.0025, 0.003]}))
    cfg = dataclasses.replace(cfg, axes={"env.gravity": [0.0025, math.nan]})
    summary = run_experiment(cfg, tmp_path / "n", show_progress=False)
    flagged = {r["extra"]["n_nan_flagged"] for r in summary["runs"]}
    assert flagged == {0, 3}
    t = _table(tmp_path / "n" / "metrics.parquet")
    assert np.any(t["nan_flag"]) and not np.all(t["nan_flag"])


def test_a_nan_return_stored_in_the_episode_log_flags_the_element():
    """Finished episodes' returns live in the log's integer rows (as float bits): the NaN check
    must read them, or a NaN episode that ended inside an update would pass unflagged."""
    from jaxrl_hrc.core.episode_log import episode_log_init, episode_log_step
    from jaxrl_hrc.engine.compiled import all_finite as _all_finite

    log = episode_log_init(4, jnp.float32)
    ok = episode_log_step(log, jnp.float32(1.5), jnp.bool_(True))
    bad = episode_log_step(log, jnp.float32(np.nan), jnp.bool_(True))
    assert float(bad.running_return) == 0.0 and bad.rows.dtype == jnp.int32  # the NaN is only in the rows
    assert bool(_all_finite({"log": ok, "w": jnp.ones(3)}))
    assert not bool(_all_finite({"log": bad, "w": jnp.ones(3)}))


def test_refusals_and_a_checkpoint_of_another_carry_layout(tmp_path):
    """A checkpoint whose arrays do not fit the carry (another code version's layout) is not
    unflattened into the wrong fields: --resume stops with the cause and what to do."""
    from jaxrl_hrc.engine.store.checkpoint import CheckpointMismatch, load_checkpoint, save_checkpoint

    run_experiment(parse_config(_cfg()), tmp_path / "r", show_progress=False)
    # a finished folder is not written again without --resume, nor resumed with another config
    with pytest.raises(RunDirError, match="pass --resume"):
        run_experiment(parse_config(_cfg()), tmp_path / "r", show_progress=False)
    with pytest.raises(RunDirError, match="different config"):
        run_experiment(parse_config(_cfg(seeds=4)), tmp_path / "r", resume=True, show_progress=False)
    ckpt = tmp_path / "r" / "checkpoints" / "random__g0.npz"
    with np.load(ckpt) as z:
        meta = json.loads(bytes(z["__meta__"]).decode())
        leaves = [z[f"leaf_{i}"] for i in range(sum(k.startswith("leaf_") for k in z.files))]
    like = [jax.ShapeDtypeStruct(x.shape, x.dtype) for x in leaves]
    assert all(
        np.array_equal(a, b) for a, b in zip(load_checkpoint(ckpt, like)[0], leaves)
    )  # the layout it was written in
    with pytest.raises(CheckpointMismatch, match="array 0 is"):  # same count, another dtype
        load_checkpoint(ckpt, [jax.ShapeDtypeStruct(leaves[0].shape, np.float16)] + like[1:])
    with pytest.raises(CheckpointMismatch, match=r"array 1 is .*expects .*\[7\]"):  # same count, another shape
        load_checkpoint(ckpt, like[:1] + [jax.ShapeDtypeStruct((7,), leaves[1].dtype)] + like[2:])
    save_checkpoint(ckpt, leaves + [np.zeros(3, np.int32)], meta)  # one array more, as an older carry had
    with pytest.raises(
        CheckpointMismatch, match=f"holds {len(leaves) + 1} arrays, the carry to resume has {len(leaves)}"
    ):
        load_checkpoint(ckpt, like)
    with pytest.raises(RunDirError, match="another version of jaxrl-hrc.*without --resume"):
        run_experiment(parse_config(_cfg()), tmp_path / "r", resume=True, show_progress=False)


def _read_events(folder):
    """(tag, step, value) of every scalar in the TFRecord event files under ``folder``."""
    import struct

    from tensorboardX.proto import event_pb2

    out = []
    for path in Path(folder).glob("events.out.tfevents.*"):
        data = path.read_bytes()
        pos = 0
        while pos < len(data):
            (length,) = struct.unpack("<Q", data[pos : pos + 8])
            record = data[pos + 12 : pos + 12 + length]  # skip the length's crc
            pos += 12 + length + 4  # and the record's crc
            event = event_pb2.Event.FromString(record)
            for v in event.summary.value:
                out.append((v.tag, event.step, v.simple_value))
    return out


def test_tensorboard_scalars_match_the_tables(tmp_path):
    raw = _cfg(seeds=2)
    raw["run"]["tensorboard"] = True
    run_experiment(parse_config(raw), tmp_path / "tb", show_progress=False)
    scalars = _read_events(tmp_path / "tb" / "tensorboard")
    t = _table(tmp_path / "tb" / "metrics.parquet")
    ep, ret = np.asarray(t["episode"]), np.asarray(t["return"])
    first = [s for s in scalars if s[0] == "train_return/random"]
    assert len(first) == len(np.unique(ep))
    assert first[0][2] == pytest.approx(ret[ep == 0].mean())
