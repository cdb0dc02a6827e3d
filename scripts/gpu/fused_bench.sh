#!/usr/bin/env bash
# The fused backend on one GPU, in parts (PARTS, default "bench profile masked figures", in
# that order; each part's rows are in $OUT as soon as they exist, so a call cut short keeps
# what finished):
#   bench    µs per learner step at 20 seeds, fused beside XLA in ONE process, for
#            MC3D/MC4D/Swimmer3/Swimmer6 x Q/IDRRL (+ MC3D DRRL), compile times, MC3D Q
#            agent-steps/s at 1 ... 16,384 seeds (scripts/bench/learner_step.py: every program
#            prepared in one thread and compiled on host threads at once, timed one after another;
#            rows -> $OUT/learner_step.json as each finishes)
#   profile  registers, spills, shared memory and occupancy of the fused kernels (PROFILE_PAIRS,
#            default the swimmers' Q and Swimmer3 IDRRL) as XLA compiled them: ptxas -v and
#            cuobjdump on the PTX and cubin of the serialized executables, static global-load /
#            atomic / barrier counts (scripts/bench/fused_profile.py -> $OUT/profile.json, $OUT/ptx/);
#            PROFILE_TIME=1 also times each with the step's branches and without; PROFILE_BESIDE=1 runs
#            it in the background beside the figure set (it compiles only: host cores 0-1, not the card)
#   masked   the masked kernel (episode_budget, shared hashed table) on a quick authors config,
#            fused vs xla and kernel vs reference: scripts/bench/fused_masked_check.py -> $OUT/masked_check.json
#   figures  the seed-000 figure set (FIGURES, default configs/idrrl_figures.yaml) with every
#            variant's backend left at auto ($OUT/coverage.json: what each resolves to, from
#            scripts/bench/fused_coverage.py): the 16 runs at once under MPS
#            (scripts/gpu/idrrl_figures.sh -> $OUT/figures/), each collecting its own demonstrations
#            (fused demonstrators on a GPU: seconds; runs with the same spec share the cache; $OUT/demos_meta/:
#            each collection's metadata); FIG_DEMOS=first collects them before the runs start (one
#            process per config); FIG_MODE=sequential: `jaxrl-hrc run FIGURES`, one run after another.
#            First the MC3D IDRRL kernel is compiled ($OUT/smoke.json): if it fails, the runs compute
#            the step's branched work masked at every step instead (JAXRL_HRC_FUSED_BRANCHES=0).
# $OUT/wall.txt: seconds since the start at the end of each part.
#
#   OUT=runs/fused LIMIT=270 bash scripts/gpu/fused_bench.sh
#   PARTS=figures PROFILE_BESIDE=1 OUT=runs/fused_figures LIMIT=150 bash scripts/gpu/fused_bench.sh
#
# OUT, LIMIT (seconds), BUNDLE, GPU: see scripts/gpu/common.sh. Sizes (defaults are the full run):
#   SEEDS=20 STEPS=10000 REPEATS=3 SCALING=1,4,16,64,256,1024,4096,16384 SCALING_STEPS=2000
#   CASES=mc3d,mc4d,swimmer3,swimmer6 ALGOS=q,idrrl,drrl CHECK=1 ABLATE= (set CHECK empty to skip
#   learner_step.py's --check, CHECK_CASES=mc3d,... to check only those; ABLATE=1 adds the Swimmer6
#   ablation) BENCH_LIMIT (default: LIMIT - 60)
#   MASKED_CONFIG=configs/quick/authors/curran_mc3d_fig2.yaml MASKED_VARIANTS=q,drrl_d1 MASKED_SEEDS=4
#   PROFILE_PAIRS=swimmer3:q,swimmer3:idrrl,swimmer6:q PROFILE_TIME= PROFILE_BESIDE=
#   FIGURES=configs/idrrl_figures.yaml FIG_MODE=parallel|sequential FIG_DEMOS=inline|first
# A CPU dry run with tiny sizes (the kernel in Pallas' interpreter, quick configs):
#   GPU=cpu SEEDS=2 STEPS=40 REPEATS=1 SCALING=1,4 SCALING_STEPS=20 CASES=mc3d ALGOS=q,idrrl \
#     MASKED_VARIANTS=q MASKED_SEEDS=2 PROFILE_PAIRS=swimmer3:q FIGURES=configs/quick/idrrl_figures.yaml FIG_MODE=sequential \
#     LIMIT=900 OUT=runs/fused_dry bash scripts/gpu/fused_bench.sh
set -u
source scripts/gpu/common.sh
SEEDS=${SEEDS:-20} STEPS=${STEPS:-10000} REPEATS=${REPEATS:-3}
SCALING=${SCALING:-1,4,16,64,256,1024,4096,16384} SCALING_STEPS=${SCALING_STEPS:-2000}
CASES=${CASES:-mc3d,mc4d,swimmer3,swimmer6} ALGOS=${ALGOS:-q,idrrl,drrl} CHECK=${CHECK-1} ABLATE=${ABLATE:-}
FIGURES=${FIGURES:-configs/idrrl_figures.yaml} PARTS=${PARTS:-bench profile masked figures}
MASKED_CONFIG=${MASKED_CONFIG:-configs/quick/authors/curran_mc3d_fig2.yaml}
PROFILE_PAIRS=${PROFILE_PAIRS:-swimmer3:q,swimmer3:idrrl,swimmer6:q}
export SEEDS STEPS PROFILE_PAIRS PROFILE_TIME OUT T0
stamp() { echo "$1 $(( $(date +%s) - T0 ))" >> "$OUT/wall.txt"; }
has() { case " $PARTS " in *" $1 "*) return 0 ;; esac; return 1; }
: > "$OUT/wall.txt"
export JAX_PLATFORMS=$GPU
stamp start
if has bench; then
  timeout "${BENCH_LIMIT:-$(( $(left) - 60 ))}" python3 scripts/bench/learner_step.py --out "$OUT/learner_step.json" \
    --cases "$CASES" --algos "$ALGOS" --seeds "$SEEDS" --steps "$STEPS" --repeats "$REPEATS" --scaling "$SCALING" \
    --scaling-steps "$SCALING_STEPS" ${CHECK:+--check --check-cases "${CHECK_CASES:-$CASES}"} ${ABLATE:+--ablate} > "$OUT/logs/learner_step.log" 2>&1
  echo "learner_step rc=$?" >> "$OUT/jobs.txt"
  stamp bench_done
fi
profile() {  # also an XLA dump of its modules, in case the executables hold no PTX ($OUT/dump_files.txt lists it)
  rm -rf /tmp/fused_profile_dump
  XLA_FLAGS="${XLA_FLAGS:-} --xla_dump_to=/tmp/fused_profile_dump --xla_dump_hlo_module_re=.*fused.*" \
    python3 scripts/bench/fused_profile.py --pairs "$PROFILE_PAIRS" --seeds "$SEEDS" --steps "$STEPS" \
    --ptx-dir "$OUT/ptx" ${PROFILE_TIME:+--time-branch} --dump /tmp/fused_profile_dump --out "$OUT/profile.json" \
    > "$OUT/logs/profile.log" 2>&1
  echo "profile rc=$? wall_s=$(( $(date +%s) - T0 ))" >> "$OUT/jobs.txt"
  find /tmp/fused_profile_dump -type f -printf "%s %f\n" 2>/dev/null | sort -k2 | head -400 > "$OUT/dump_files.txt"
}
if has profile && [ -z "${PROFILE_BESIDE:-}" ]; then
  timeout "$(left)" bash -c "$(declare -f profile); profile"
  stamp profile_done
fi
if has masked; then
  timeout "$(left)" python3 scripts/bench/fused_masked_check.py "$MASKED_CONFIG" --variants "${MASKED_VARIANTS:-q,drrl_d1}" \
    --seeds "${MASKED_SEEDS:-4}" --out "$OUT/masked_check.json" > "$OUT/logs/masked_check.log" 2>&1
  echo "masked_check rc=$?" >> "$OUT/jobs.txt"
  stamp masked_done
fi
if has figures && [ "$(left)" -gt 20 ]; then
  if has profile && [ -n "${PROFILE_BESIDE:-}" ]; then  # compiles only, niced, on the cores of the first
    # (MountainCar3D) runs, which finish soonest; the swimmer runs, the longest, keep theirs
    ( timeout "$(left)" nice -n 19 taskset -c "0-$(( $(nproc) > 1 ? 1 : 0 ))" \
        bash -c "$(declare -f profile); profile" ) &
  fi
  s=$(date +%s)
  # which backend each variant resolves to here (backend auto: fused on a GPU where covered)
  timeout "$(left)" python3 scripts/bench/fused_coverage.py "$FIGURES" --out "$OUT/coverage.json" > "$OUT/logs/coverage.log" 2>&1 &
  # the MC3D IDRRL kernel compiled (not run) with its branches (stages, reset): if Triton refuses them, every run
  # computes that work masked at every step
  timeout 60 python3 scripts/bench/fused_profile.py --pairs mc3d:idrrl --seeds "$SEEDS" --steps "$STEPS" --ptx-dir "$OUT/ptx" \
    --out "$OUT/smoke.json" > "$OUT/logs/smoke.log" 2>&1
  if ! python3 -c "import json, sys; sys.exit(any('error' in r for r in json.load(open(sys.argv[1]))['rows']))" "$OUT/smoke.json"; then
    export JAXRL_HRC_FUSED_BRANCHES=0; echo "branches off (the smoke compile failed)" >> "$OUT/jobs.txt"
  fi
  stamp smoke_done
  if [ "${FIG_DEMOS:-inline}" = first ]; then
    members=$(python3 -c "import sys; from scripts.bench.fused_coverage import member_paths; print(' '.join(member_paths(sys.argv[1])))" "$FIGURES")
    i=0; n=$(echo $members | wc -w); per=$(( $(nproc) / n > 0 ? $(nproc) / n : 1 ))
    for cfg in $members; do  # one process per config, so that the collections overlap on the card
      c=$(( (i * per) % $(nproc) ))  # each on its own share of the host's cores (compiles)
      job "demos_$(basename "$cfg" .yaml)" "$c-$(( c + per - 1 ))" "$GPU" python3 scripts/collect_demos.py "$cfg"
      i=$(( i + 1 ))
    done
    wait
    stamp demos_done
  fi
  if [ "${FIG_MODE:-parallel}" = parallel ]; then  # 10 s kept for the summary (post_idrrl_figures.py)
    OUT=$OUT/figures LIMIT=$(( $(left) - 10 )) CFG_DIR=$(dirname "$FIGURES") bash scripts/gpu/idrrl_figures.sh > "$OUT/logs/figures.log" 2>&1
  else
    timeout "$(left)" python3 -m jaxrl_hrc.engine.cli run "$FIGURES" --out "$OUT/figures" \
      --set run.plots=false --set run.checkpoint=false > "$OUT/logs/figures.log" 2>&1
  fi
  echo "figures rc=$? mode=${FIG_MODE:-parallel} demos=${FIG_DEMOS:-inline} wall_s=$(( $(date +%s) - s ))" >> "$OUT/jobs.txt"
  mkdir -p "$OUT/demos_meta" && cp "$JAXRL_HRC_CACHE"/demos/*.json "$OUT/demos_meta/" 2>/dev/null  # each says its backend
  stamp figures_done
  wait  # the profile, if it ran beside
fi
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
cat "$OUT/wall.txt"
