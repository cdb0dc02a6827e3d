"""Registers, spills, shared memory and occupancy of the fused kernels, from an XLA dump's PTX.

    XLA_FLAGS="--xla_dump_to=DUMP --xla_dump_hlo_module_re=.*fused.*" python3 scripts/bench/learner_step.py ...
    PYTHONPATH=. python3 scripts/bench/fused_profile.py DUMP --out profile.json [--arch sm_90]

``learner_step.py`` names each jitted update ``<case>_<algo>_<backend>``, so its module's PTX in
the dump is ``*jit_<case>_<algo>_fused*.ptx``; the Pallas kernel is the PTX ``.entry`` whose
name does not come from XLA's own fusions (it holds the ``atom.global`` of the TD update).
``ptxas -v`` (the CUDA toolkit's, found on PATH, in the nvidia pip wheels, or anywhere under /)
gives registers per thread, spill stores/loads, stack and shared memory; occupancy is then
the warps an SM can hold (H100: 65,536 registers allocated per warp in units of 256, at most
64 warps and 32 blocks per SM, 228 KB of shared memory) over 64. Static PTX instruction counts
(global loads, atomics, barriers) of the kernel show how many table reads a step issues.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys

SM = {"regs": 65536, "warps": 64, "blocks": 32, "smem": 228 * 1024, "reg_unit": 256}


def find_ptxas() -> str | None:
    """ptxas on PATH, in an nvidia wheel beside this Python, or anywhere under / (slow)."""
    hit = shutil.which("ptxas")
    if hit:
        return hit
    for sp in sys.path:
        for cand in glob.glob(os.path.join(sp, "nvidia", "*", "bin", "ptxas")):
            return cand
    out = subprocess.run(["find", "/", "-name", "ptxas", "-type", "f"], capture_output=True, text=True, timeout=120)
    hits = [x for x in out.stdout.split() if x]
    return hits[0] if hits else None


def entries(ptx: str) -> dict[str, str]:
    """``{entry name: its PTX text}`` of every ``.entry`` in a PTX module."""
    out, pos = {}, [m for m in re.finditer(r"\.entry\s+(\w+)", ptx)]
    for i, m in enumerate(pos):
        end = pos[i + 1].start() if i + 1 < len(pos) else len(ptx)
        out[m.group(1)] = ptx[m.start() : end]
    return out


def counts(body: str) -> dict:
    """Static instruction counts of one entry's PTX."""
    pat = {
        "ld_global": r"\bld\.global",
        "st_global": r"\bst\.global",
        "atom_global": r"\b(?:atom|red)\.global",
        "ld_shared": r"\bld\.shared",
        "st_shared": r"\bst\.shared",
        "bar_sync": r"\bbar\.sync|\bbarrier\.sync",
        "instructions": r";\s*$",
    }
    out = {k: len(re.findall(p, body, flags=re.M)) for k, p in pat.items()}
    ntid = re.search(r"\.(?:maxntid|reqntid)\s+(\d+)", body)
    out["threads_per_block"] = int(ntid.group(1)) if ntid else None
    return out


def ptxas_info(ptxas: str, path: str, arch: str) -> dict[str, dict]:
    """``{function: {registers, spill_stores, spill_loads, stack, smem}}`` from ``ptxas -v``."""
    out = subprocess.run([ptxas, "-v", f"--gpu-name={arch}", path, "-o", os.devnull], capture_output=True, text=True)
    info, fn = {}, None
    for line in (out.stderr + out.stdout).splitlines():
        m = re.search(r"Compiling entry function '(\w+)'", line) or re.search(r"Function properties for (\w+)", line)
        if m:
            fn = m.group(1)
            info.setdefault(fn, {})
        if fn is None:
            continue
        m = re.search(r"(\d+) bytes stack frame, (\d+) bytes spill stores, (\d+) bytes spill loads", line)
        if m:
            info[fn].update(stack=int(m.group(1)), spill_stores=int(m.group(2)), spill_loads=int(m.group(3)))
        m = re.search(r"Used (\d+) registers", line)
        if m:
            info[fn]["registers"] = int(m.group(1))
            s = re.search(r"(\d+) bytes smem", line)
            info[fn]["smem"] = int(s.group(1)) if s else 0
    if out.returncode and not info:
        info["_error"] = {"ptxas": out.stderr[-2000:]}
    return info


def occupancy(registers: int, threads: int, smem: int) -> dict:
    """Blocks and warps per SM (H100 limits, ``SM``) and the fraction of 64 warps."""
    warps = -(-threads // 32)
    per_warp = -(-registers * 32 // SM["reg_unit"]) * SM["reg_unit"]
    by_regs = SM["regs"] // (per_warp * warps) if registers else SM["blocks"]
    by_smem = SM["smem"] // smem if smem else SM["blocks"]
    blocks = min(by_regs, by_smem, SM["warps"] // warps, SM["blocks"])
    return {"warps_per_block": warps, "blocks_per_sm": blocks, "occupancy": blocks * warps / SM["warps"]}


def profile(dump: str, arch: str) -> tuple[list[dict], str | None]:
    ptxas = find_ptxas()
    rows = []
    for path in sorted(glob.glob(os.path.join(dump, "**", "*.ptx"), recursive=True)):
        m = re.search(r"jit_(\w+?)_fused", os.path.basename(path))
        if not m:
            continue
        text = open(path).read()
        info = ptxas_info(ptxas, path, arch) if ptxas else {}
        for name, body in entries(text).items():
            c = counts(body)
            if not c["atom_global"]:  # XLA's own fusions; the kernel does the TD update's atomic adds
                continue
            row = {"module": m.group(1), "ptx": os.path.basename(path), "entry": name, **c, **info.get(name, {})}
            if "registers" in row and c["threads_per_block"]:
                row.update(occupancy(row["registers"], c["threads_per_block"], row.get("smem", 0)))
            rows.append(row)
    return rows, ptxas


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dump")
    ap.add_argument("--out", required=True)
    ap.add_argument("--arch", default="sm_90")
    a = ap.parse_args()
    rows, ptxas = profile(a.dump, a.arch)
    files = glob.glob(os.path.join(a.dump, "**", "*"), recursive=True)
    ptx = [os.path.basename(f) for f in files if f.endswith(".ptx") and "_fused" in f]
    doc = {"ptxas": ptxas, "arch": a.arch, "dump_files": len(files), "fused_ptx_files": ptx, "kernels": rows}
    if ptxas:
        doc["ptxas_version"] = subprocess.run([ptxas, "--version"], capture_output=True, text=True).stdout.strip()
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    for r in rows:
        print(json.dumps(r))


if __name__ == "__main__":
    main()
