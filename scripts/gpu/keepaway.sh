#!/usr/bin/env bash
# Keepaway 3 vs 2 on one GPU, four processes at once (each pinned to its own host cores; the
# lockstep programs are latency-bound, so two smaller ones side by side finish sooner than one):
#   td_cmac     García et al.'s §7 CMAC-QL and the benchmarks (random, always_hold, hand_coded),
#   td_tables   VQQL and 2SRL (M5-like, J48-like) after 2 h of random play per run, k-means and
#               the scikit-learn trees (configs/keepaway.yaml: 10 runs, 50 h of play per run),
#               each run's learners fed by GAMES_PER_RUN games (default 8; §7 used one);
#   evolution   evolutionary RL, 10 runs, 200 h of play per run (§7.5);
#   sweep       games simulated per second at SWEEP_BATCHES parallel games (hand-coded keepers,
#               scripts/bench/keepaway.py) into $OUT/keepaway_sweep.json (SWEEP=0: none).
# The studies are resumable: each writes summary.json / curves.json into $OUT/<name>/ after
# every curve point or generation ("partial": true until it ends) and keeps its state in
# $OUT/<name>/checkpoint/, so the same command with the same OUT continues a cut run. They stop
# themselves at TD_WALL / EVO_WALL seconds of their learning phases (default: what LIMIT
# leaves) and keep what they reached. A finished study's checkpoint/ is deleted
# (KEEP_CHECKPOINT=1 keeps it). Gather the docs with
#   python -m jaxrl_hrc.studies.keepaway.report $OUT/td_cmac $OUT/td_tables $OUT/evolution --command "..."
#
#   OUT=runs/keepaway LIMIT=540 bash scripts/gpu/keepaway.sh
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. CORES_CMAC,
# CORES_TABLES, CORES_EVO, CORES_SWEEP: host cores of each process (default 0-1, 2-4, 5-6, 7).
# 2SRL needs scikit-learn (and joblib, threadpoolctl, narwhals): wheels in .whl/. SET (both TD
# studies), EVO_SET: more --set overrides. A CPU dry run at tiny sizes:
#   GPU=cpu CONFIG=configs/quick/keepaway.yaml SWEEP_BATCHES=1,4 SWEEP_CYCLES=50 LIMIT=600 OUT=/tmp/k bash scripts/gpu/keepaway.sh
set -u
source scripts/gpu/common.sh
if [ -d .whl ] && ! python3 -c "import sklearn" 2>/dev/null; then
  python3 -m pip install --quiet --no-index --no-deps --find-links .whl --target "$OUT/site" \
    scikit-learn joblib threadpoolctl narwhals > "$OUT/logs/pip.log" 2>&1
  export PYTHONPATH=$OUT/site:$PYTHONPATH
fi
TABLES="[vqql,srl2_m5,srl2_j48]"
if ! python3 -c "import sklearn" 2>> "$OUT/logs/pip.log"; then  # 2SRL cannot run: the others still do
  echo "scikit-learn missing: srl2_m5 and srl2_j48 left out" | tee -a "$OUT/jobs.txt"
  TABLES="[vqql]"
fi
CONFIG=${CONFIG:-configs/keepaway.yaml}
GAMES_PER_RUN=${GAMES_PER_RUN:-8}
TD_WALL=${TD_WALL:-$(( LIMIT - 200 ))}  # td_tables plays, clusters and fits trees first (~2 min)
EVO_WALL=${EVO_WALL:-$(( LIMIT - 60 ))}
RUN="python3 -m jaxrl_hrc.engine.cli run $CONFIG"
TD="--set games_per_run=$GAMES_PER_RUN --set max_wall_s=$TD_WALL"
# shellcheck disable=SC2086  # TD, SET and EVO_SET are lists of --set options
job td_cmac "${CORES_CMAC:-0-1}" "$GPU" $RUN --out "$OUT/td_cmac" --set "variants=[random,always_hold,hand_coded,cmac]" $TD ${SET:-}
# shellcheck disable=SC2086
job td_tables "${CORES_TABLES:-2-4}" "$GPU" $RUN --out "$OUT/td_tables" --set "variants=$TABLES" $TD ${SET:-}
# shellcheck disable=SC2086
job evolution "${CORES_EVO:-5-6}" "$GPU" $RUN --out "$OUT/evolution" --set "variants=[evolution]" \
  --set evolution.max_wall_s="$EVO_WALL" ${EVO_SET:-}
if [ "${SWEEP:-1}" != 0 ]; then
  job sweep "${CORES_SWEEP:-7}" "$GPU" python3 scripts/bench/keepaway.py --policies hand_coded \
    --batches "${SWEEP_BATCHES:-1,4,16,64,256,1024,4096,16384}" --cycles "${SWEEP_CYCLES:-2000}" --out "$OUT/keepaway_sweep.json"
fi
wait
for d in td_cmac td_tables evolution; do  # a finished study needs no checkpoint; a cut one keeps it
  if [ -f "$OUT/$d/summary.json" ] && ! grep -q '"partial": true' "$OUT/$d/summary.json" && [ "${KEEP_CHECKPOINT:-0}" = 0 ]; then
    rm -rf "$OUT/$d/checkpoint"
  fi
done
cat "$OUT/jobs.txt"
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
true
