#!/usr/bin/env bash
# Keepaway 3 vs 2 on one GPU: (1) games simulated per second at 1 ... 16,384 parallel games
# (hand-coded keepers, scripts/bench/keepaway.py) and (2) García et al.'s §7 comparison
# (configs/keepaway.yaml: every variant x 10 runs) through `jaxrl-hrc run`, each run's three
# learners fed by GAMES_PER_RUN games at once (default 8: the full 50 h of play per run in
# about a minute and a half; §7 used one game), with wall-clock caps on the two learning phases:
# the value-based methods and the benchmarks stop after the curve point that passes TD_WALL
# seconds, evolution after the generation that passes EVO_WALL, and the summary states the
# hours of play each reached (a prefix of §7's length when a cap binds). SINGLE (default cmac;
# empty for none) names TD variants that the same program also trains with §7's one game per
# run (`<name>_1game`, 1 / GAMES_PER_RUN of the hours). SWEEP=0 skips (1). (3) With G1_WALL > 0,
# the value-based methods again with §7's single game per run, for G1_WALL seconds (a prefix),
# into $OUT/comparison_g1.
#
#   OUT=runs/keepaway LIMIT=480 TD_WALL=150 EVO_WALL=60 G1_WALL=60 bash scripts/gpu/keepaway.sh
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. 2SRL needs
# scikit-learn (and joblib, threadpoolctl, narwhals) on the host: wheels in .whl/.
# CONFIG (default configs/keepaway.yaml), SET (more --set overrides), SWEEP_BATCHES,
# SWEEP_CYCLES. Writes $OUT/keepaway_sweep.json, $OUT/comparison/ (summary.json,
# curves.json, plots/fig13..fig17), $OUT/comparison_g1/, $OUT/jobs.txt and $OUT/logs/.
# A CPU dry run at tiny sizes:
#   GPU=cpu CONFIG=configs/quick/keepaway.yaml GAMES_PER_RUN=2 G1_WALL=5 SWEEP_BATCHES=1,4 SWEEP_CYCLES=50 LIMIT=600 OUT=/tmp/k bash scripts/gpu/keepaway.sh
set -u
source scripts/gpu/common.sh
if [ -d .whl ] && ! python3 -c "import sklearn" 2>/dev/null; then
  python3 -m pip install --quiet --no-index --no-deps --find-links .whl --target "$OUT/site" \
    scikit-learn joblib threadpoolctl narwhals > "$OUT/logs/pip.log" 2>&1
  export PYTHONPATH=$OUT/site:$PYTHONPATH
fi
SKIP=""
if ! python3 -c "import sklearn" 2>> "$OUT/logs/pip.log"; then  # 2SRL cannot run: the others still do
  echo "scikit-learn missing: srl2_m5 and srl2_j48 left out" | tee -a "$OUT/jobs.txt"
  SKIP="--set variants=[random,always_hold,hand_coded,cmac,vqql,evolution]"
fi
CONFIG=${CONFIG:-configs/keepaway.yaml}
TD_WALL=${TD_WALL:-150}
EVO_WALL=${EVO_WALL:-60}
GAMES_PER_RUN=${GAMES_PER_RUN:-8}
SINGLE=${SINGLE-cmac}  # TD variants also run with §7's one game per run, in the same program
G1_WALL=${G1_WALL:-0}
ALL=${CORES:-0-$(( $(nproc) - 1 ))}  # CORES: the host cores to pin the one process to
if [ "${SWEEP:-1}" != 0 ]; then  # SWEEP=0: no speed sweep (e.g. on a card shared with other jobs)
  job sweep "$ALL" "$GPU" python3 scripts/bench/keepaway.py --policies hand_coded \
    --batches "${SWEEP_BATCHES:-1,16,256,1024,4096,16384}" --cycles "${SWEEP_CYCLES:-2000}" --out "$OUT/keepaway_sweep.json"
  wait
fi
# shellcheck disable=SC2086  # SET is a list of --set options
job comparison "$ALL" "$GPU" python3 -m jaxrl_hrc.engine.cli run "$CONFIG" --out "$OUT/comparison" \
  --set games_per_run="$GAMES_PER_RUN" --set "single_game=[$SINGLE]" --set max_wall_s="$TD_WALL" \
  --set evolution.max_wall_s="$EVO_WALL" $SKIP ${SET:-}
wait
if [ "$G1_WALL" != 0 ]; then  # §7's single game per run, the value-based methods, as far as G1_WALL goes
  G1_VARIANTS="[cmac,vqql,srl2_m5,srl2_j48]"; [ -n "$SKIP" ] && G1_VARIANTS="[cmac,vqql]"
  # shellcheck disable=SC2086
  job comparison_g1 "$ALL" "$GPU" python3 -m jaxrl_hrc.engine.cli run "$CONFIG" --out "$OUT/comparison_g1" \
    --set games_per_run=1 --set "variants=$G1_VARIANTS" --set max_wall_s="$G1_WALL" ${SET:-}
  wait
fi
cat "$OUT/jobs.txt"
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
true
