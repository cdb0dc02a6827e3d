"""Registers, spills, shared memory and occupancy of the fused kernels as XLA compiled them.

    PYTHONPATH=. python3 scripts/bench/fused_profile.py --pairs swimmer3:q,swimmer6:q \
        --out profile.json [--ptx-dir DIR] [--time-branch]

For each case and algorithm of ``--pairs`` (``learner_step.CASES``: the figure configs' variants, 20
seeds, evaluations off)
builds the fused Trainer, compiles its vmapped update (nothing runs) and serializes the compiled
executable (``jax.experimental.serialize_executable``), which holds the module's PTX and cubin.
From the PTX: each ``.entry`` (the Pallas kernel is the one with the TD update's atomic adds) and
its static instruction counts (global loads, atomics, shared-memory loads and stores, barriers);
``ptxas -v`` on it (the CUDA toolkit's, found on PATH, in the nvidia pip wheels, or anywhere under
/) gives registers per thread, spill stores/loads, stack and shared memory; ``cuobjdump
--dump-resource-usage`` on the cubin gives the same for the binary XLA loads. Occupancy is the warps
an SM can hold (H100: 65,536 registers allocated per warp in units of 256, at most 64 warps and 32
blocks per SM, 228 KB of shared memory) over 64. ``--time-branch``: µs per step of the same update
with the work in branches (``fused.program.Program.branches``, the default: the reset's reads
only when an episode ended, a stage's only when a seed has reached it) and computed masked at
every step (``JAXRL_HRC_FUSED_BRANCHES=0``), median of 3 calls of ``--steps``.
"""

from __future__ import annotations

import argparse
import datetime
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import time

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


def _text(b: int) -> bool:
    return 32 <= b < 127 or b in (9, 10, 13)


def extract_ptx(blob: bytes) -> list[str]:
    """The PTX modules inside a serialized executable: the text run around each ``.version``
    (a protobuf length prefix may leave a stray character before the header's first ``//``)."""
    out, seen = [], -1
    for m in re.finditer(rb"\.version \d+\.\d+", blob):
        if m.start() < seen:
            continue
        start, end = m.start(), m.end()
        while start > 0 and _text(blob[start - 1]):
            start -= 1
        while end < len(blob) and _text(blob[end]):
            end += 1
        text = blob[start:end].decode("ascii")
        head = text.find("//", 0, 8)
        out.append(text[head:] if head > 0 else text)
        seen = end
    return out


def extract_cubins(blob: bytes) -> list[bytes]:
    """The cubins (ELF images for EM_CUDA) inside a serialized executable, cut at their
    section-header table's end."""
    out = []
    for m in re.finditer(rb"\x7fELF\x02\x01", blob):
        h = blob[m.start() : m.start() + 64]
        if len(h) < 64:
            continue
        shoff = int.from_bytes(h[0x28:0x30], "little")
        shentsize, shnum = int.from_bytes(h[0x3A:0x3C], "little"), int.from_bytes(h[0x3C:0x3E], "little")
        size = shoff + shentsize * shnum
        if int.from_bytes(h[0x12:0x14], "little") != 190:  # e_machine EM_CUDA: a cubin, not host code
            continue
        if 64 < size <= len(blob) - m.start():
            out.append(blob[m.start() : m.start() + size])
    return out


def resource_usage(tool: str, path: str) -> dict[str, dict]:
    """``{function: {REG, STACK, SHARED, LOCAL}}`` from ``cuobjdump --dump-resource-usage``."""
    out = subprocess.run([tool, "--dump-resource-usage", path], capture_output=True, text=True)
    info, fn = {}, None
    for line in out.stdout.splitlines():
        m = re.search(r"Function (\S+):", line)
        if m:
            fn = m.group(1)
        r = re.search(r"REG:(\d+) STACK:(\d+) SHARED:(\d+) LOCAL:(\d+)", line)
        if r and fn:
            info[fn] = dict(zip(("REG", "STACK", "SHARED", "LOCAL"), map(int, r.groups())))
    return info


def kernel_rows(ptx_texts, cubins, ptxas, cuobjdump, arch: str, stem: str, ptx_dir: str) -> list[dict]:
    """One row per kernel entry (an entry with global atomics) of the module's PTX."""
    rows, usage = [], {}
    os.makedirs(ptx_dir, exist_ok=True)
    for i, cubin in enumerate(cubins):
        path = os.path.join(ptx_dir, f"{stem}_{i}.cubin")
        with open(path, "wb") as f:
            f.write(cubin)
        if cuobjdump:
            usage.update(resource_usage(cuobjdump, path))
    for i, text in enumerate(ptx_texts):
        path = os.path.join(ptx_dir, f"{stem}_{i}.ptx")
        with open(path, "w") as f:
            f.write(text)
        info = ptxas_info(ptxas, path, arch) if ptxas else {}
        for name, body in entries(text).items():
            c = counts(body)
            if not c["atom_global"]:  # XLA's own fusions; the kernel does the TD update's atomic adds
                continue
            row = {"module": stem, "ptx": os.path.basename(path), "entry": name, **c, **info.get(name, {})}
            row["cubin_resource_usage"] = usage.get(name)
            if "registers" in row and c["threads_per_block"]:
                row.update(occupancy(row["registers"], c["threads_per_block"], row.get("smem", 0)))
            rows.append(row)
    return rows


def _compile(case: str, algo: str, steps: int, seeds: int):
    from scripts.bench import learner_step as ls

    v = ls._variant(case, algo)
    row, job = ls.prepare(v, "fused", seeds, steps, 3, f"{case}_{algo}_fused")
    if job is None:
        return row, None
    return row, ls.compile_job(job)


def profile_case(case, algo, a, ptxas, cuobjdump) -> dict:
    """The compiled kernel's resources (and with ``--time-branch`` its step with and without the branch)."""
    from jax.experimental import serialize_executable

    from scripts.bench import learner_step as ls

    row, job = _compile(case, algo, a.steps, a.seeds)
    out = {"case": case, "algo": algo, "compile_s": job and round(job["compile_s"], 2)}
    if job is None:
        return dict(out, unavailable=row.get("unavailable"))
    blob = serialize_executable.serialize(job["update"])[0]
    ptx, cubins = extract_ptx(blob), extract_cubins(blob)
    out.update(serialized_bytes=len(blob), n_ptx=len(ptx), n_cubin=len(cubins))
    out["kernels"] = kernel_rows(ptx, cubins, ptxas, cuobjdump, a.arch, f"{case}_{algo}", a.ptx_dir)
    if a.time_branch:
        stages = ("first", "last") if algo == "idrrl" else ("first",)
        timed = {}
        for flag in ("1", "0"):
            os.environ["JAXRL_HRC_FUSED_BRANCHES"] = flag
            r, j = (row, job) if flag == "1" else _compile(case, algo, a.steps, a.seeds)
            timed["branch" if flag == "1" else "masked"] = [
                {k: x[k] for k in ("stage", "us_per_step", "us_per_step_each", "compile_s") if k in x}
                for x in ls.measure(r, j, 3, stages)
            ]
        os.environ.pop("JAXRL_HRC_FUSED_BRANCHES")
        out["branches_timing"] = timed
    return out


def main() -> None:
    import jax

    from jaxrl_hrc.engine.store.run_info import versions

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", default="swimmer3:q,swimmer3:idrrl,swimmer6:q,swimmer6:idrrl", help="case:algo,...")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--arch", default="sm_90")
    ap.add_argument("--ptx-dir", default="ptx")
    ap.add_argument("--time-branch", action="store_true")
    ap.add_argument("--dump", default="", help="also profile every .ptx under this XLA dump folder (--xla_dump_to)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    ptxas = find_ptxas()
    cuobjdump = shutil.which("cuobjdump") or (ptxas and os.path.join(os.path.dirname(ptxas), "cuobjdump"))
    cuobjdump = cuobjdump if cuobjdump and os.path.exists(cuobjdump) else None
    doc = {
        "command": f"scripts/bench/fused_profile.py --pairs {a.pairs} --seeds {a.seeds} "
        f"--steps {a.steps}" + (" --time-branch" if a.time_branch else ""),
        "device": jax.devices()[0].device_kind,
        "date": datetime.date.today().isoformat(),
        "versions": versions(),
        "ptxas": ptxas,
        "cuobjdump": cuobjdump,
        "arch": a.arch,
        "rows": [],
    }
    if ptxas:
        doc["ptxas_version"] = subprocess.run([ptxas, "--version"], capture_output=True, text=True).stdout.strip()
    for case, algo in (x.split(":") for x in a.pairs.split(",")):
        t0 = time.time()
        try:
            row = profile_case(case, algo, a, ptxas, cuobjdump)
        except Exception as err:  # one failing case keeps the others
            row = {"case": case, "algo": algo, "error": f"{type(err).__name__}: {str(err)[:3000]}"}
        row["wall_s"] = round(time.time() - t0, 1)
        doc["rows"].append(row)
        with open(a.out, "w") as f:
            json.dump(doc, f, indent=1)
        print(json.dumps(row), flush=True)
    if a.dump:  # the PTX XLA wrote to its dump, if any: the same rows per file
        paths = sorted(glob.glob(os.path.join(a.dump, "**", "*.ptx"), recursive=True))
        doc["dump_ptx"] = [os.path.basename(x) for x in paths]
        for path in paths:
            text = open(path).read()
            stem = os.path.basename(path)[:-4]
            doc["rows"].append({"dump": stem, "kernels": kernel_rows([text], [], ptxas, None, a.arch, stem, a.ptx_dir)})
        with open(a.out, "w") as f:
            json.dump(doc, f, indent=1)


if __name__ == "__main__":
    main()
