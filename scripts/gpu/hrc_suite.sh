#!/usr/bin/env bash
# The Haslum 2019 ball-table suite on one GPU: its seven static groups (DOF 2-6, robot_robot,
# the two more_info readings) as seven processes side by side under MPS, each training its
# group (all its regimes x seeds in one vmapped program) and then evaluating it (grid, curves,
# v = +-1.5: one batched program each over all the group's learners, compiled in a background
# thread while the group trains), beside two small PD-alone processes. A group's batched step
# (15-25 learners x 64 envs of the Fetch model) is latency bound on the card, so seven side by
# side fill it.
#
#   OUT=runs/hrc_gpu LIMIT=570 bash scripts/gpu/hrc_suite.sh
#
# What lands under $OUT, as it finishes:
#   ball_table_pd_baseline.{json,png}  PD alone, 10 x 10 x 10 at v = 1 (docs/results format)
#   hrc/eval/pd_alone.npz              the suite's PD-alone grids (v = 1 and eval.v_extra)
#   hrc_<X>/train/<group>/             a group's sweep (config, summary.json, metrics.parquet,
#                                      checkpoints after every chunk), X = A..G
#   hrc_<X>/eval/<group>[_curves|_v_extra].npz   each evaluation stage when it ends
#   then (when every process has ended or stopped at LIMIT) everything merged into $OUT/hrc
#   and hrc/hrc.json, hrc/plots/*.png assembled from what finished (missing_groups and
#   missing_stages list the rest), logs/*.log, jobs.txt (each process's wall time), machine.txt.
#
# Resuming a cut run: rerun with the same OUT (HRC_KEEP_CKPT=1 both times keeps the process
# folders and every checkpoint): finished trainings and stages are skipped, a cut training
# continues from its last chunk. Or, on any machine with $OUT/hrc: `python3 scripts/hrc_suite.py
# --config $OUT/parts/hrc_all.yaml --out $OUT/hrc` trains and evaluates what is missing there (a
# group trained but not evaluated keeps its checkpoints in $OUT/hrc/train).
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. HRC_CONFIG (default
# configs/hrc_suite.yaml; a CPU dry run: HRC_CONFIG=configs/quick/hrc_suite.yaml GPU=cpu).
# HRC_SET='{"seeds": 3, "eval": {"v_extra_trials": 3}}' merges top-level keys (one level deep)
# into the config of every process and of the assembly (the merged config: $OUT/parts/hrc_all.yaml).
# HRC_PARTS='{"A": [[4], ["none"]]}' picks other processes (letters A-Z, each [[DOF, ...],
# [regime, ...]]; a process runs its groups one after another). HRC_RESERVE (default 45 s): the
# processes stop that long before LIMIT, so the merge and assembly always run. HRC_PD_JSON=0
# skips the docs-format PD grid; HRC_PD_ALT (a JSON list of BallTableParams overrides) adds the
# grid at other PD constants. HRC_MPS=0 leaves MPS alone.
# The host needs, besides jax: mujoco, mujoco-mjx, flax, optax, gymnasium, gymnasium-robotics (the
# Fetch model's files), pyyaml, pyarrow, matplotlib, scipy (BUNDLE, or .whl/ installed on PYTHONPATH).
set -u
source scripts/gpu/common.sh
HRC_CONFIG=${HRC_CONFIG:-configs/hrc_suite.yaml}
SUITE="python3 scripts/hrc_suite.py --quiet"
CORES=0-$(( $(nproc) - 1 ))
[ "${HRC_MPS:-1}" = 0 ] || mps_start
P=$OUT/parts; rm -rf "$P"; mkdir -p "$P"
python3 - "$HRC_CONFIG" "$P" <<'PY'
import json, os, sys, yaml
base = yaml.safe_load(open(sys.argv[1]))
for k, v in json.loads(os.environ.get("HRC_SET") or "{}").items():  # one level deep
    base[k] = dict(base.get(k) or {}, **v) if isinstance(v, dict) else v
yaml.safe_dump(base, open(f"{sys.argv[2]}/hrc_all.yaml", "w"), sort_keys=False)
base.setdefault("run", {})["plots"] = False
five = ["none", "one", "good", "all", "bad"]
parts = {"A": ([2], five), "B": ([3], five), "C": ([4], five), "D": ([5], five), "E": ([6], five),
         "F": ([5], ["robot_robot"]), "G": ([5], ["more_info_text", "more_info"])}
if os.environ.get("HRC_PARTS"):
    parts = {k: tuple(v) for k, v in json.loads(os.environ["HRC_PARTS"]).items()}
fixed = {"robot_robot", "more_info_text", "more_info"}  # 5 DOF whatever the config's dofs
for k, (dofs, regimes) in parts.items():  # only what the config asks for; a part left empty is not run
    regimes = [r for r in regimes if r in base.get("regimes", regimes)]
    dofs = [d for d in dofs if d in base.get("dofs", dofs)] or (base.get("dofs", [5])[:1] if fixed >= set(regimes) else [])
    if dofs and regimes:
        yaml.safe_dump(dict(base, dofs=dofs, regimes=regimes), open(f"{sys.argv[2]}/hrc_{k}.yaml", "w"), sort_keys=False)
PY
ROBOT=$(python3 -c "import yaml, sys; print((yaml.safe_load(open(sys.argv[1])).get('env') or {}).get('robot', 'fetch'))" $P/hrc_all.yaml)
# the processes stop HRC_RESERVE s before LIMIT, so the merge and the assembly always run
LIMIT_ALL=$LIMIT; LIMIT=$(( LIMIT - ${HRC_RESERVE:-45} ))
# PD alone (small programs, beside the groups' compiles): the docs-format grid and the suite's grids
[ "${HRC_PD_JSON:-1}" = 0 ] || job hrc_pd_json $CORES $GPU python3 -m scripts.ball_table_pd_baseline --robot $ROBOT --out $OUT/ball_table_pd_baseline.json
job hrc_pd_alone $CORES $GPU $SUITE --config $P/hrc_all.yaml --out $OUT/hrc --pd-alone-only
# HRC_PD_ALT='[{"roll_gain": 2.5}, ...]': the same 10 x 10 x 10 grid with other PD constants, one
# program for all (the calibration's neighbours at full size), one JSON line each in pd_alt.jsonl
if [ -n "${HRC_PD_ALT:-}" ]; then
  cat > "$OUT/pd_alt.py" <<'EOF'
import json, os, sys
import numpy as np
from envs_mjx.ball_table import BallTable
from scripts.ball_table_pd_baseline import grid_fn, run_grid
env = BallTable(dof=2, collaborator="pd", robot=sys.argv[2])
fn, p, d = grid_fn(env), np.linspace(0.1, 1.25, 10), np.linspace(0.1, 1.1, 10)
for s in json.loads(os.environ["HRC_PD_ALT"]):
    ret, length, wall, _ = run_grid(p, d, 10, env=env, fn=fn, **s)
    row = {"overrides": s, "grid_return_mean": ret.mean(-1).round(3).tolist(), "grid_length_mean": length.mean(-1).round(2).tolist(), "wall_s": round(wall, 2)}
    with open(sys.argv[1], "a") as f:
        f.write(json.dumps(row) + "\n")
EOF
  job hrc_pd_alt $CORES $GPU python3 $OUT/pd_alt.py $OUT/pd_alt.jsonl $ROBOT
fi
# each process writes its own folder (a results folder has one writer: engine.store.lock)
for k in {A..Z}; do
  [ -f $P/hrc_$k.yaml ] || continue
  job hrc_$k $CORES $GPU $SUITE --config $P/hrc_$k.yaml --out $OUT/hrc_$k --groups-only
done
wait
LIMIT=$LIMIT_ALL
[ "${HRC_MPS:-1}" = 0 ] || mps_stop
# merge every process's groups (training folders and evaluation stages) into $OUT/hrc
mkdir -p $OUT/hrc/eval $OUT/hrc/train
for d in $OUT/hrc_[A-Z]; do
  [ -d $d/train ] && cp -r $d/train/. $OUT/hrc/train/
  [ -d $d/eval ] && cp $d/eval/*.npz $OUT/hrc/eval/ 2>/dev/null
done
# assemble only: hrc.json from what finished (the rest listed in missing_groups / missing_stages)
job hrc_assemble $CORES cpu $SUITE --config $P/hrc_all.yaml --out $OUT/hrc --assemble-only
wait
# checkpoints of fully evaluated groups stay out of what comes back; a group not (fully)
# evaluated keeps them, so it can be evaluated elsewhere (HRC_KEEP_CKPT=1 keeps all)
if [ -z "${HRC_KEEP_CKPT:-}" ]; then
  python3 - $OUT/hrc <<'PY'
import json, shutil, sys
from pathlib import Path
out = Path(sys.argv[1])
s = json.loads((out / "hrc.json").read_text()) if (out / "hrc.json").exists() else None
left = set(s["missing_groups"]) | set(s.get("missing_stages", {})) if s else None  # None: keep all
for t in (out / "train").glob("*/checkpoints"):
    if left is not None and t.parent.name not in left:
        shutil.rmtree(t)
PY
  rm -rf $OUT/hrc_[A-Z]
fi
# what comes back from a GPU host is limited per file: the files over 8 MB (checkpoints of cut
# groups, say) are listed, so a copy can leave them out and say so
find $OUT -type f -size +8M -exec ls -l {} + > $OUT/big_files.txt 2>/dev/null
cat $OUT/jobs.txt
