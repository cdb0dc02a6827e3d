"""Trusted checkpoints: checksums, the previous file kept, fallback and one-line refusals on resume."""

import json
import logging
import shutil

import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from jaxrl_hrc.engine.config import parse_config
from jaxrl_hrc.engine.group import GroupJob, _usable_checkpoint
from jaxrl_hrc.engine.store.checkpoint import (
    CheckpointCorrupt,
    checksum,
    previous_path,
    read_checkpoint,
    read_checkpoint_meta,
    save_checkpoint,
)
from jaxrl_hrc.engine.store.errors import RunDirError
from jaxrl_hrc.engine.sweep import run_experiment

FP = "f" * 16


def _carry(seed=0):
    rng = np.random.default_rng(seed)
    return {"w": rng.normal(size=(3, 4)).astype(np.float32), "n": np.arange(3, dtype=np.int32)}


def _meta(done):
    return {"fingerprint": FP, "variant": "v", "group": [0, 3], "updates_done": done, "nan_flag": [False] * 3}


def _job(path):
    return GroupJob(
        "v", path, {"fingerprint": FP, "variant": "v", "group": [0, 3]}, chunks=5, checkpoint=True, resume=True
    )


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip(path, where=0.5):
    data = bytearray(path.read_bytes())
    data[int(len(data) * where)] ^= 0xFF
    path.write_bytes(bytes(data))


def test_save_keeps_the_previous_file_and_both_verify(tmp_path):
    path = tmp_path / "c.npz"
    save_checkpoint(path, _carry(0), _meta(2))
    assert not previous_path(path).exists()
    save_checkpoint(path, _carry(1), _meta(4))
    leaves, meta = read_checkpoint(path)
    prev_leaves, prev = read_checkpoint(previous_path(path))
    assert meta["updates_done"] == 4 and prev["updates_done"] == 2
    assert meta["checksum"].startswith("sha256:") and meta["checksum"] == checksum(meta, leaves)
    np.testing.assert_array_equal(prev_leaves[1], _carry(0)["w"])  # leaves in tree order: n, w
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz", "c.npz.prev"]  # no temporary file left


@pytest.mark.parametrize("damage", ["truncate", "flip_data", "flip_meta", "empty", "not_zip"])
def test_damaged_files_are_reported_as_corrupt(tmp_path, damage):
    path = tmp_path / "c.npz"
    save_checkpoint(path, _carry(), _meta(2))
    if damage == "truncate":
        _truncate(path)
    elif damage == "flip_data":
        _flip(path, 0.5)
    elif damage == "flip_meta":  # a digit of updates_done: still valid JSON, caught by the checksum
        data = path.read_bytes()
        path.write_bytes(data.replace(b'"updates_done": 2', b'"updates_done": 7'))
    elif damage == "empty":
        path.write_bytes(b"")
    else:
        path.write_text("hello")
    with pytest.raises(CheckpointCorrupt) as err:
        read_checkpoint(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_resume_falls_back_to_the_previous_checkpoint(tmp_path, caplog):
    path = tmp_path / "checkpoints" / "v__g0.npz"
    save_checkpoint(path, _carry(0), _meta(2))
    save_checkpoint(path, _carry(1), _meta(4))
    _truncate(path)
    with caplog.at_level(logging.WARNING, logger="jaxrl_hrc.engine.sweep"):
        leaves, meta, used = _usable_checkpoint(_job(path), k=2, n_updates=10)
    assert used == previous_path(path) and meta["updates_done"] == 2
    assert "resuming v from the previous checkpoint at update 2 of 10: 1 chunk (2 updates) redone" in caplog.text
    # the damaged file is set aside, so the next save keeps the good previous one
    assert not path.exists() and path.with_name("v__g0.npz.damaged").exists()
    save_checkpoint(path, _carry(2), _meta(4))
    assert read_checkpoint_meta(previous_path(path))["updates_done"] == 2


def test_missing_latest_falls_back_and_no_checkpoint_means_a_fresh_group(tmp_path, caplog):
    path = tmp_path / "checkpoints" / "v__g0.npz"
    assert _usable_checkpoint(_job(path), k=2, n_updates=10) is None  # a group not started yet
    save_checkpoint(path, _carry(0), _meta(6))
    save_checkpoint(path, _carry(1), _meta(8))
    path.unlink()  # as a kill between the two renames of a save leaves it, with its temporary file
    (path.parent / ".v__g0.npz.abc123.tmp").write_bytes(b"partial")
    with caplog.at_level(logging.WARNING, logger="jaxrl_hrc.engine.sweep"):
        _, meta, used = _usable_checkpoint(_job(path), k=2, n_updates=10)
    assert used == previous_path(path) and meta["updates_done"] == 6
    assert "v__g0.npz is missing; resuming v from the previous checkpoint at update 6 of 10" in caplog.text
    assert not list(path.parent.glob("*.tmp"))


@pytest.mark.parametrize("second", ["damaged", "missing"])
def test_no_usable_checkpoint_stops_with_one_line_and_the_choices(tmp_path, second):
    path = tmp_path / "out" / "checkpoints" / "v__g0.npz"
    save_checkpoint(path, _carry(0), _meta(2))
    save_checkpoint(path, _carry(1), _meta(4))
    _flip(path)
    if second == "damaged":
        _truncate(previous_path(path))
    else:
        previous_path(path).unlink()
    with pytest.raises(RunDirError) as err:
        _usable_checkpoint(_job(path), k=2, n_updates=10)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"{path}: no usable checkpoint to resume")
    assert "another --out" in msg and f"delete {tmp_path / 'out'} to start over" in msg


def test_a_checkpoint_of_another_config_is_refused(tmp_path):
    path = tmp_path / "checkpoints" / "v__g0.npz"
    save_checkpoint(path, _carry(0), dict(_meta(2), fingerprint="0" * 16))
    with pytest.raises(RunDirError, match=r"v__g0.npz: checkpoint is from a different config; run into another"):
        _usable_checkpoint(_job(path), k=2, n_updates=10)


def test_a_file_without_checksum_is_still_read(tmp_path):
    """Checkpoints written before checksums existed resume as they are."""
    import io

    path = tmp_path / "old.npz"
    buf = io.BytesIO()
    np.savez(buf, __meta__=np.frombuffer(json.dumps(_meta(2)).encode(), np.uint8), leaf_0=np.ones(3))
    path.write_bytes(buf.getvalue())
    leaves, meta = read_checkpoint(path)
    assert meta["updates_done"] == 2 and leaves[0].tolist() == [1.0, 1.0, 1.0]


_dtypes = st.sampled_from([np.float32, np.float64, np.int32, np.uint8, np.bool_])
_arrays = st.builds(
    lambda dt, shape, seed: np.random.default_rng(seed).integers(0, 200, size=shape).astype(dt),
    _dtypes,
    st.lists(st.integers(0, 4), max_size=3).map(tuple),
    st.integers(0, 2**16),
)


def prop_damage_is_detected_or_harmless(tmp_path_factory, leaves, cut, flips):
    """Any truncation or flipped bytes: the file reads back exactly, or is reported corrupt."""
    path = tmp_path_factory.mktemp("ck") / "c.npz"
    save_checkpoint(path, leaves, {"updates_done": 1})
    data = bytearray(path.read_bytes())
    for pos in flips:
        data[pos % len(data)] ^= 0xA5
    data = data[: max(0, len(data) - cut)] if cut else data
    path.write_bytes(bytes(data))
    try:
        got, meta = read_checkpoint(path)
    except CheckpointCorrupt as err:
        assert "\n" not in str(err)
        return
    assert meta["updates_done"] == 1 and len(got) == len(leaves)
    for a, b in zip(got, leaves):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


_damage_args = (
    st.lists(_arrays, min_size=1, max_size=4),
    st.integers(0, 400),
    st.lists(st.integers(0, 10**6), max_size=3),
)


@settings(max_examples=60)
@given(*_damage_args)
@example([np.zeros(0, np.float32)], 1, [])
@example([np.arange(4, dtype=np.int32)], 0, [500])
@example([np.zeros(0, np.float32)], 0, [44570])  # found by the deep tier: zipfile's NotImplementedError
def test_checkpoint_damage_property(tmp_path_factory, leaves, cut, flips):
    prop_damage_is_detected_or_harmless(tmp_path_factory, leaves, cut, flips)


@pytest.mark.slow
def test_checkpoint_damage_property_deep(tmp_path_factory):
    """The property above with fresh random seeds and many more examples (slow tier)."""

    @settings(derandomize=False, max_examples=1500, database=None, deadline=None)
    @given(*_damage_args)
    def deep(leaves, cut, flips):
        prop_damage_is_detected_or_harmless(tmp_path_factory, leaves, cut, flips)

    deep()


def _cfg():
    return {
        "experiment": "ckpt_test",
        "env": {"name": "MountainCar3D", "params": {"max_steps": 150}},
        "variants": [{"name": "r", "algo": "random", "static": {"total_steps": 3000, "steps_per_update": 300}}],
        "sweep": {"seeds": 2},
        "run": {"chunks": 5, "plots": False},
    }


def test_resume_after_a_truncated_latest_checkpoint_equals_the_uninterrupted_run(tmp_path, caplog):
    run_experiment(parse_config(_cfg()), tmp_path / "whole", show_progress=False)
    shutil.copytree(tmp_path / "whole", tmp_path / "damaged")
    for name in ("metrics.parquet", "summary.json"):
        (tmp_path / "damaged" / name).unlink()
    _truncate(tmp_path / "damaged" / "checkpoints" / "r__g0.npz")
    with caplog.at_level(logging.WARNING, logger="jaxrl_hrc.engine.sweep"):
        run_experiment(parse_config(_cfg()), tmp_path / "damaged", resume=True, show_progress=False)
    assert "previous checkpoint at update 8 of 10: 1 chunk (2 updates) redone" in caplog.text
    table = pq.read_table(tmp_path / "damaged" / "metrics.parquet").to_pydict()
    assert table == pq.read_table(tmp_path / "whole" / "metrics.parquet").to_pydict()
