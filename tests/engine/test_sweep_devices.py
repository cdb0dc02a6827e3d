"""Sweep engine across processes and devices: resume under another device count, kill -9 then
resume, four host devices equal one, two jax.distributed processes equal one."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jax
import numpy as np
import pytest
import yaml

from jaxrl_hrc.engine.config import parse_config
from jaxrl_hrc.engine.sweep import RunDirError, run_experiment
from tests.engine.sweep_configs import ROOT
from tests.engine.sweep_configs import read_table as _table
from tests.engine.sweep_configs import sweep_config as _cfg


@pytest.mark.slow
def test_resume_across_device_counts_matches_uninterrupted(tmp_path, monkeypatch):
    """A group checkpointed with one run's padding resumes under another's: killed on 1 device
    (6 rows) it resumes on 4 (8 rows), and a file with 4 devices' padding resumes on 1."""
    import shutil

    from jaxrl_hrc.engine import group
    from jaxrl_hrc.engine.store.checkpoint import load_checkpoint, read_checkpoint_meta, save_checkpoint

    raw = _cfg(seeds=3, axes={"env.force": [0.001, 0.0015]}, chunks=3)  # 6 elements, 10 updates in 3 chunks
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(raw))

    def killed_after_first_save(path, carry, meta):
        save_checkpoint(path, carry, meta)
        raise KeyboardInterrupt("killed after the first chunk's checkpoint")

    with monkeypatch.context() as m:
        m.setattr(group, "save_checkpoint", killed_after_first_save)
        with pytest.raises(KeyboardInterrupt):
            run_experiment(parse_config(raw), tmp_path / "on1", show_progress=False)
    ckpt = Path("checkpoints") / "random__g0.npz"
    meta = read_checkpoint_meta(tmp_path / "on1" / ckpt)
    assert meta["updates_done"] == 4 and len(meta["nan_flag"]) == 6
    # the same file as 4 devices would have written it: 6 rows padded to 8 by repeating row 0
    shutil.copytree(tmp_path / "on1", tmp_path / "on4")
    with np.load(tmp_path / "on1" / ckpt) as z:
        leaves = [z[f"leaf_{i}"] for i in range(sum(k.startswith("leaf_") for k in z.files))]
    pad = np.array([0, 1, 2, 3, 4, 5, 0, 0])
    save_checkpoint(tmp_path / "on4" / ckpt, [x[pad] for x in leaves], dict(meta, nan_flag=[False] * 8))
    like = [jax.ShapeDtypeStruct(x[pad].shape, x.dtype) for x in leaves]
    assert load_checkpoint(tmp_path / "on4" / ckpt, like)[0][0].shape[0] == 8

    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxrl_hrc.engine.cli",
            "run",
            str(tmp_path / "c.yaml"),
            "--out",
            str(tmp_path / "on1"),
            "--quiet",
            "--resume",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4"),
    )
    assert res.returncode == 0, res.stderr
    assert len(yaml.safe_load((tmp_path / "on1" / "run_info.json").read_text())["devices"]) == 4
    run_experiment(parse_config(raw), tmp_path / "on4", resume=True, show_progress=False)
    run_experiment(parse_config(raw), tmp_path / "whole", show_progress=False)
    whole = _table(tmp_path / "whole" / "metrics.parquet")
    assert _table(tmp_path / "on1" / "metrics.parquet") == whole
    assert _table(tmp_path / "on4" / "metrics.parquet") == whole
    # a checkpoint of another group plan is refused, not loaded into the wrong elements
    save_checkpoint(tmp_path / "on4" / ckpt, leaves, dict(meta, group=[0, 3]))
    with pytest.raises(RunDirError, match=r"holds batch elements \[0, 3\].*max_batch_per_group"):
        run_experiment(parse_config(raw), tmp_path / "on4", resume=True, show_progress=False)


def _run_cli(cfg_path, out, env=None, wait=True):
    cmd = [sys.executable, "-m", "jaxrl_hrc.engine.cli", "run", str(cfg_path), "--out", str(out), "--quiet"]
    full_env = dict(os.environ, **(env or {}))
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, env=full_env, cwd=ROOT)
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=full_env, cwd=ROOT)


@pytest.mark.slow
def test_kill_9_then_resume_matches_uninterrupted(tmp_path):
    cfg_path = tmp_path / "long.yaml"
    cfg_path.write_text(yaml.safe_dump(_cfg(total=2_000_000, per=20_000, seeds=4, chunks=25, max_episodes=20000)))
    proc = _run_cli(cfg_path, tmp_path / "killed", wait=False)
    ckpt = tmp_path / "killed" / "checkpoints" / "random__g0.npz"
    deadline = time.time() + 120
    while not ckpt.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "killed" / "summary.json").exists()
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxrl_hrc.engine.cli",
            "run",
            str(cfg_path),
            "--out",
            str(tmp_path / "killed"),
            "--quiet",
            "--resume",
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert res.returncode == 0, res.stderr
    res = _run_cli(cfg_path, tmp_path / "whole")
    assert res.returncode == 0, res.stderr
    assert _table(tmp_path / "killed" / "metrics.parquet") == _table(tmp_path / "whole" / "metrics.parquet")


@pytest.mark.slow
def test_four_host_devices_equal_one_device(tmp_path):
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(yaml.safe_dump(_cfg(seeds=3, axes={"env.force": [0.001, 0.0015]})))  # 6 elements: padded to 8
    res4 = _run_cli(cfg_path, tmp_path / "d4", env={"XLA_FLAGS": "--xla_force_host_platform_device_count=4"})
    res1 = _run_cli(cfg_path, tmp_path / "d1")
    assert res4.returncode == 0 and res1.returncode == 0, res4.stderr + res1.stderr
    info = yaml.safe_load((tmp_path / "d4" / "run_info.json").read_text())
    assert len(info["devices"]) == 4
    assert _table(tmp_path / "d4" / "metrics.parquet") == _table(tmp_path / "d1" / "metrics.parquet")


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("localhost", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_two_processes_jax_distributed_match_single_process(tmp_path):
    """Two localhost processes (CPU collectives) run one sweep sharded across both."""
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(yaml.safe_dump(_cfg(seeds=3)))  # 3 elements over 2 devices: padded to 4
    port = _free_port()
    base = [
        sys.executable,
        "-m",
        "jaxrl_hrc.engine.cli",
        "run",
        str(cfg_path),
        "--out",
        str(tmp_path / "mh"),
        "--quiet",
        "--coordinator",
        f"localhost:{port}",
        "--num-processes",
        "2",
    ]
    procs = [
        subprocess.Popen(
            base + ["--process-id", str(i)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
        )
        for i in range(2)
    ]
    outs = [p.communicate(timeout=240) for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    info = yaml.safe_load((tmp_path / "mh" / "run_info.json").read_text())
    assert len(info["devices"]) == 2
    res = _run_cli(cfg_path, tmp_path / "single")
    assert res.returncode == 0, res.stderr
    assert _table(tmp_path / "mh" / "metrics.parquet") == _table(tmp_path / "single" / "metrics.parquet")
