#!/usr/bin/env bash
# Keepaway 3 vs 2 on one GPU, three processes at once (each pinned to its own host cores):
#   comparison  García et al.'s §7 value-based methods and benchmarks (configs/keepaway.yaml:
#               random, always_hold, hand_coded, cmac, vqql, srl2_m5, srl2_j48; 10 runs,
#               50 h of play per run), each run's learners fed by GAMES_PER_RUN games (default 8;
#               §7 used one), into $OUT/comparison;
#   evolution   evolutionary RL, 10 runs, 200 h of play per run (§7.5), into $OUT/evolution;
#   sweep       games simulated per second at SWEEP_BATCHES parallel games (hand-coded keepers,
#               scripts/bench/keepaway.py) into $OUT/keepaway_sweep.json (SWEEP=0: none).
# Both studies are resumable: each writes summary.json / curves.json after every curve point or
# generation ("partial": true until it ends) and keeps its state in <folder>/checkpoint/, so the
# same command with the same OUT continues a cut run. They stop themselves at TD_WALL /
# EVO_WALL seconds of their learning phases (default: what LIMIT leaves) and keep what they
# reached. A finished study's checkpoint/ is deleted (KEEP_CHECKPOINT=1 keeps it).
#
#   OUT=runs/keepaway LIMIT=540 bash scripts/gpu/keepaway.sh
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. CORES_TD,
# CORES_EVO, CORES_SWEEP: host cores of each process (default: the first 8 cores split 4/2/2).
# 2SRL needs scikit-learn (and joblib, threadpoolctl, narwhals): wheels in .whl/. SET, EVO_SET:
# more --set overrides. A CPU dry run at tiny sizes:
#   GPU=cpu CONFIG=configs/quick/keepaway.yaml GAMES_PER_RUN=2 SWEEP_BATCHES=1,4 SWEEP_CYCLES=50 LIMIT=600 OUT=/tmp/k bash scripts/gpu/keepaway.sh
set -u
source scripts/gpu/common.sh
if [ -d .whl ] && ! python3 -c "import sklearn" 2>/dev/null; then
  python3 -m pip install --quiet --no-index --no-deps --find-links .whl --target "$OUT/site" \
    scikit-learn joblib threadpoolctl narwhals > "$OUT/logs/pip.log" 2>&1
  export PYTHONPATH=$OUT/site:$PYTHONPATH
fi
TD_VARIANTS="[random,always_hold,hand_coded,cmac,vqql,srl2_m5,srl2_j48]"
if ! python3 -c "import sklearn" 2>> "$OUT/logs/pip.log"; then  # 2SRL cannot run: the others still do
  echo "scikit-learn missing: srl2_m5 and srl2_j48 left out" | tee -a "$OUT/jobs.txt"
  TD_VARIANTS="[random,always_hold,hand_coded,cmac,vqql]"
fi
CONFIG=${CONFIG:-configs/keepaway.yaml}
GAMES_PER_RUN=${GAMES_PER_RUN:-8}
TD_WALL=${TD_WALL:-$(( LIMIT - 230 ))}  # random play, k-means and trees come first (~150 s on a shared H100)
EVO_WALL=${EVO_WALL:-$(( LIMIT - 70 ))}
CORES_TD=${CORES_TD:-0-3}
CORES_EVO=${CORES_EVO:-4-5}
CORES_SWEEP=${CORES_SWEEP:-6-7}
RUN="python3 -m jaxrl_hrc.engine.cli run $CONFIG"
# shellcheck disable=SC2086  # SET / EVO_SET are lists of --set options
job comparison "$CORES_TD" "$GPU" $RUN --out "$OUT/comparison" --set "variants=$TD_VARIANTS" \
  --set games_per_run="$GAMES_PER_RUN" --set max_wall_s="$TD_WALL" ${SET:-}
# shellcheck disable=SC2086
job evolution "$CORES_EVO" "$GPU" $RUN --out "$OUT/evolution" --set "variants=[evolution]" \
  --set evolution.max_wall_s="$EVO_WALL" ${EVO_SET:-}
if [ "${SWEEP:-1}" != 0 ]; then
  job sweep "$CORES_SWEEP" "$GPU" python3 scripts/bench/keepaway.py --policies hand_coded \
    --batches "${SWEEP_BATCHES:-1,16,256,1024,4096,16384}" --cycles "${SWEEP_CYCLES:-2000}" --out "$OUT/keepaway_sweep.json"
fi
wait
for d in comparison evolution; do  # a finished study needs no checkpoint; a cut one keeps it
  if [ -f "$OUT/$d/summary.json" ] && ! grep -q '"partial": true' "$OUT/$d/summary.json" && [ "${KEEP_CHECKPOINT:-0}" = 0 ]; then
    rm -rf "$OUT/$d/checkpoint"
  fi
done
cat "$OUT/jobs.txt"
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
true
