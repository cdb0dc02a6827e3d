#!/usr/bin/env bash
# The fused backend on one GPU: (1) which backend each figure-set variant resolves to here
# and of the paper's and the authors' long-run configs (configs/paper, configs/authors; COVERAGE=
# other paths) (scripts/bench/fused_coverage.py; backend auto must give fused), (2) µs per learner step at
# 20 seeds, fused beside XLA in one process, for MC3D/MC4D/Swimmer3/Swimmer6 x Q/IDRRL (+ MC3D
# DRRL), compile times and MC3D Q agent-steps/s at 1 ... 16,384 seeds
# (scripts/bench/learner_step.py), (3) the demonstrations of the figure set collected into the
# cache (timed apart: scripts/collect_demos.py, the four configs at once), then (4) the seed-000
# figure set (configs/idrrl_figures.yaml) with every variant's backend left at auto, its wall
# time recorded in $OUT/wall.txt (target <= 2 min on an H100). FIG_MODE=parallel (default): the
# 16 runs at once under MPS (scripts/gpu/idrrl_figures.sh, into $OUT/figures: its jobs.txt and
# idrrl_figures.json); FIG_MODE=sequential: `jaxrl-hrc run configs/idrrl_figures.yaml`, one run
# after another in one process.
#
#   OUT=runs/fused LIMIT=900 bash scripts/gpu/fused_bench.sh
#
# OUT, LIMIT (seconds), BUNDLE, GPU: see scripts/gpu/common.sh. Sizes (defaults are the full run):
#   SEEDS=20 STEPS=10000 REPEATS=3 SCALING=1,4,16,64,256,1024,4096,16384 SCALING_STEPS=2000
#   CASES=mc3d,mc4d,swimmer3,swimmer6 ALGOS=q,idrrl,drrl FIGURES=configs/idrrl_figures.yaml
#   CHECK=1 ABLATE=1 (set them empty to skip learner_step.py's --check, --ablate; --check runs on CASES)
#   SKIP_COVERAGE=1 skips (1), SKIP_BENCH=1 skips (2), SKIP_FIGURES=1 skips (3) and (4); ALGOS=none
#   with SCALING set runs the scaling rows alone.
# A CPU dry run with tiny sizes (the kernel in Pallas' interpreter, quick configs):
#   GPU=cpu SEEDS=2 STEPS=40 REPEATS=1 SCALING=1,4 SCALING_STEPS=20 CASES=mc3d ALGOS=q,idrrl \
#     FIGURES=configs/quick/idrrl_figures.yaml FIG_MODE=sequential LIMIT=900 OUT=runs/fused_dry \
#     bash scripts/gpu/fused_bench.sh
# Writes under $OUT: coverage.json, learner_step.json, demos.txt, figures/ (the collection's run
# folders and summaries), wall.txt (seconds per part), jobs.txt, logs/.
set -u
source scripts/gpu/common.sh
SEEDS=${SEEDS:-20} STEPS=${STEPS:-10000} REPEATS=${REPEATS:-3}
SCALING=${SCALING:-1,4,16,64,256,1024,4096,16384} SCALING_STEPS=${SCALING_STEPS:-2000}
CASES=${CASES:-mc3d,mc4d,swimmer3,swimmer6} ALGOS=${ALGOS:-q,idrrl,drrl} CHECK=${CHECK-1} ABLATE=${ABLATE-1}
FIGURES=${FIGURES:-configs/idrrl_figures.yaml}
stamp() { echo "$1 $(( $(date +%s) - T0 ))" >> "$OUT/wall.txt"; }
: > "$OUT/wall.txt"
export JAX_PLATFORMS=$GPU
stamp start
# shellcheck disable=SC2086  # COVERAGE is a list of paths
[ -z "${SKIP_COVERAGE:-}" ] && timeout "$(left)" python3 scripts/bench/fused_coverage.py "$FIGURES" \
  ${COVERAGE:-configs/paper/*.yaml configs/authors/*.yaml} --out "$OUT/coverage.json" > "$OUT/logs/coverage.log" 2>&1
stamp coverage_done
[ -z "${SKIP_BENCH:-}" ] && timeout "$(left)" python3 scripts/bench/learner_step.py --out "$OUT/learner_step.json" --cases "$CASES" \
  --algos "$ALGOS" --seeds "$SEEDS" --steps "$STEPS" --repeats "$REPEATS" --scaling "$SCALING" \
  --scaling-steps "$SCALING_STEPS" ${CHECK:+--check} ${ABLATE:+--ablate} > "$OUT/logs/learner_step.log" 2>&1
echo "learner_step rc=$?" >> "$OUT/jobs.txt"
stamp bench_done
if [ -z "${SKIP_FIGURES:-}" ]; then
  members=$(python3 -c "import sys; from scripts.bench.fused_coverage import member_paths; print(' '.join(member_paths(sys.argv[1])))" "$FIGURES")
  i=0
  for cfg in $members; do  # one process per config, so the collections overlap on the card
    job "demos_$(basename "$cfg" .yaml)" $(( i % $(nproc) )) "$GPU" python3 scripts/collect_demos.py "$cfg"
    i=$(( i + 1 ))
  done
  wait
  stamp demos_done
  s=$(date +%s)
  if [ "${FIG_MODE:-parallel}" = parallel ]; then
    OUT=$OUT/figures LIMIT=$(left) CFG_DIR=$(dirname "$FIGURES") bash scripts/gpu/idrrl_figures.sh > "$OUT/logs/figures.log" 2>&1
  else
    timeout "$(left)" python3 -m jaxrl_hrc.engine.cli run "$FIGURES" --out "$OUT/figures" \
      --set run.plots=false --set run.checkpoint=false > "$OUT/logs/figures.log" 2>&1
  fi
  echo "figures rc=$? mode=${FIG_MODE:-parallel} wall_s=$(( $(date +%s) - s ))" >> "$OUT/jobs.txt"
  stamp figures_done
fi
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
cat "$OUT/wall.txt"
