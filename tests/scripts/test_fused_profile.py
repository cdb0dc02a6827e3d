"""scripts/bench/fused_profile.py: PTX entries and counts, ptxas -v parsing, H100 occupancy."""

import json
import os
import stat

from scripts.bench import fused_profile as fp

PTX = """
.version 8.4
.target sm_90
.visible .entry fusion_1(
)
{
\tld.global.f32 %f1, [%rd1];
\tst.global.f32 [%rd2], %f1;
\tret;
}
.visible .entry fused_learner(
)
.maxntid 512, 1, 1
{
\tld.global.v4.f32 {%f1, %f2, %f3, %f4}, [%rd1];
\tld.global.f32 %f5, [%rd2];
\tatom.global.add.f32 %f6, [%rd3], %f5;
\tred.global.add.f32 [%rd3], %f5;
\tbar.sync 0;
\tret;
}
"""

PTXAS_OUT = """ptxas info    : 0 bytes gmem
ptxas info    : Compiling entry function 'fusion_1' for 'sm_90'
ptxas info    : Function properties for fusion_1
    0 bytes stack frame, 0 bytes spill stores, 0 bytes spill loads
ptxas info    : Used 8 registers
ptxas info    : Compiling entry function 'fused_learner' for 'sm_90'
ptxas info    : Function properties for fused_learner
    64 bytes stack frame, 120 bytes spill stores, 96 bytes spill loads
ptxas info    : Used 128 registers, 4608 bytes smem, 384 bytes cmem[0]
"""


def test_entries_and_counts_split_the_module_per_kernel():
    got = fp.entries(PTX)
    assert list(got) == ["fusion_1", "fused_learner"]
    c = fp.counts(got["fused_learner"])
    assert (c["ld_global"], c["atom_global"], c["bar_sync"], c["threads_per_block"]) == (2, 2, 1, 512)
    assert fp.counts(got["fusion_1"])["atom_global"] == 0


def test_occupancy_follows_the_h100_register_file():
    # 128 regs x 32 lanes = 4096 per warp; 16 warps -> 65,536: one block of 16 warps per SM
    assert fp.occupancy(128, 512, 4608) == {"warps_per_block": 16, "blocks_per_sm": 1, "occupancy": 0.25}
    # 40 regs round up to 48 per lane (256-register units per warp): 65536 // 1536 = 42 -> 32 blocks cap
    one_warp = fp.occupancy(40, 32, 0)
    assert one_warp["blocks_per_sm"] == 32 and one_warp["occupancy"] == 0.5
    assert fp.occupancy(32, 32, 100 * 1024)["blocks_per_sm"] == 2  # shared memory bounds it


def test_profile_reads_the_fused_modules_ptx_with_ptxas(tmp_path, monkeypatch):
    dump = tmp_path / "dump"
    dump.mkdir()
    (dump / "module_0042.jit_swimmer6_idrrl_fused.sm_9.0_gpu_after_optimizations.ptx").write_text(PTX)
    (dump / "module_0043.jit_swimmer6_idrrl_xla.ptx").write_text(PTX)  # not a fused module
    fake = tmp_path / "ptxas"
    fake.write_text("#!/bin/sh\ncat >&2 <<'E'\n" + PTXAS_OUT + "E\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    rows, ptxas = fp.profile(str(dump), "sm_90")
    assert ptxas == str(fake)
    assert len(rows) == 1, json.dumps(rows)
    r = rows[0]
    assert (r["module"], r["entry"], r["registers"], r["smem"]) == ("swimmer6_idrrl", "fused_learner", 128, 4608)
    assert (r["spill_stores"], r["spill_loads"], r["stack"], r["occupancy"]) == (120, 96, 64, 0.25)
