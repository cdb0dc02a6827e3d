#!/usr/bin/env bash
# The Haslum 2019 ball-table suite on one GPU, its groups split over seven `jaxrl-hrc run`
# processes under MPS: a group's batched step (25 learners x 64 envs) is latency bound on the
# card, so seven side by side fill it. The PD-alone baseline grid is computed once into
# $OUT/hrc, each process runs its groups in its own folder ($OUT/hrc_<letter>, seeded with that
# grid: a results folder has one writer), their groups are merged into $OUT/hrc, and a last
# `scripts/hrc_suite.py --assemble-only` on the whole config writes hrc.json (and the plots when
# run.plots is on): it trains nothing and lists the groups a process left unfinished. At the end
# the process folders and the checkpoints of evaluated groups are deleted (HRC_KEEP_CKPT=1 keeps
# both, to resume a stopped run with the same OUT); a group trained but not evaluated keeps its
# checkpoints in $OUT/hrc/train, so `scripts/hrc_suite.py` can evaluate it elsewhere.
#
#   OUT=runs/hrc_gpu LIMIT=1800 bash scripts/gpu/hrc_suite.sh
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. Rerun with the same
# OUT (and HRC_KEEP_CKPT=1 the first time) to continue a run that LIMIT stopped. HRC_CONFIG (default configs/hrc_suite.yaml; a CPU dry
# run: HRC_CONFIG=configs/quick/hrc_suite.yaml GPU=cpu). HRC_SET='{"env": {"robot": "fetch"},
# "seeds": 3}' merges top-level keys (one level deep) into the config of every process and of the
# assembly (the merged config is $OUT/parts/hrc_all.yaml). HRC_PARTS='{"A": [[4], ["none"]]}'
# picks other processes (letters A-Z, each [[DOF, ...], [regime, ...]]; a process trains its
# groups one after another, DOF groups in the order given, then robot_robot / more_info).
# The host needs, besides jax: mujoco, mujoco-mjx, flax, optax, gymnasium, gymnasium-robotics (the
# Fetch model's files), pyyaml, pyarrow, matplotlib, scipy (BUNDLE, or .whl/ installed on PYTHONPATH).
set -u
source scripts/gpu/common.sh
HRC_CONFIG=${HRC_CONFIG:-configs/hrc_suite.yaml}
RUN="python3 -m jaxrl_hrc.engine.cli run"
CORES=0-$(( $(nproc) - 1 ))
# HRC_MPS=0: leave MPS alone (say, when several jobs share the card and MPS is run for all of them)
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
for k, (dofs, regimes) in parts.items():  # only what the config asks for; a part left empty is not run
    dofs = [d for d in dofs if d in base.get("dofs", dofs)]
    regimes = [r for r in regimes if r in base.get("regimes", regimes)]
    if dofs and regimes:
        yaml.safe_dump(dict(base, dofs=dofs, regimes=regimes), open(f"{sys.argv[2]}/hrc_{k}.yaml", "w"), sort_keys=False)
PY
if ls $P/hrc_[A-Z].yaml >/dev/null 2>&1; then
  # the PD-alone grid once, before the processes (each would otherwise compute it); they find it in $OUT/hrc/eval
  job hrc_pd_alone $CORES $GPU python3 scripts/hrc_suite.py --config $P/hrc_all.yaml --out $OUT/hrc --quiet --pd-alone-only
  wait
  # the processes stop HRC_RESERVE s (default 60) before LIMIT, so the assembly always runs
  LIMIT_ALL=$LIMIT; LIMIT=$(( LIMIT - ${HRC_RESERVE:-60} ))
  # each process writes its own folder (a results folder has one writer: engine.store.lock),
  # seeded with the PD-alone grid, which it then reuses; the groups are merged below
  for k in {A..Z}; do
    [ -f $P/hrc_$k.yaml ] || continue
    mkdir -p $OUT/hrc_$k/eval && cp -n $OUT/hrc/eval/pd_alone.npz $OUT/hrc_$k/eval/
    job hrc_$k $CORES $GPU $RUN $P/hrc_$k.yaml --out $OUT/hrc_$k --quiet
  done
  wait
  LIMIT=$LIMIT_ALL
fi
[ "${HRC_MPS:-1}" = 0 ] || mps_stop
# merge every process's groups (training folders and evaluations) into $OUT/hrc
for d in $OUT/hrc_[A-Z]; do
  [ -d $d/train ] && mkdir -p $OUT/hrc/train && cp -r $d/train/. $OUT/hrc/train/
  for f in $d/eval/*.npz; do [ "$(basename $f)" = pd_alone.npz ] || cp $f $OUT/hrc/eval/; done
done
# assemble only: hrc.json from the groups that finished (the others are listed as missing)
job hrc_assemble $CORES $GPU python3 scripts/hrc_suite.py --config $P/hrc_all.yaml --out $OUT/hrc --quiet --assemble-only
wait
# checkpoints of evaluated groups stay out of what comes back; an unevaluated group keeps them, so
# it can still be evaluated elsewhere (HRC_KEEP_CKPT=1 keeps all)
if [ -z "${HRC_KEEP_CKPT:-}" ]; then
  for t in $OUT/hrc/train/*/; do g=$(basename $t); [ -f $OUT/hrc/eval/$g.npz ] && rm -rf $t/checkpoints; done
  rm -rf $OUT/hrc_[A-Z]
fi
cat $OUT/jobs.txt
