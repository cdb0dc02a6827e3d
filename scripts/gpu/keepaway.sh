#!/usr/bin/env bash
# Keepaway 3 vs 2 on one GPU: García et al.'s §7 comparison as several processes at once (the
# lockstep programs are latency-bound, so small ones side by side finish sooner than one big
# one), each pinned to its own host cores:
#   TD_GROUPS      value-based studies, "name:[variants]" each (default: td_cmac = the benchmarks and
#               CMAC-QL, td_vqql, td_m5, td_j48 = VQQL and the two 2SRL trees): configs/keepaway.yaml,
#               10 runs, 50 h of play per run, each run's learners fed by GAMES_PER_RUN games
#               (default 8; §7 used one), random play shared by EXPLORE_GAMES games per run;
#   evolution   evolutionary RL, 10 runs, 200 h of play per run (§7.5) (EVOLUTION=0: none);
#   sweep       games simulated per second at SWEEP_BATCHES parallel games (hand-coded keepers,
#               scripts/bench/keepaway.py) into $OUT/keepaway_sweep.json (SWEEP=0: none).
# The studies are resumable: each writes summary.json / curves.json into $OUT/<name>/ after
# every curve point or generation ("partial": true until it ends) and keeps its state in
# $OUT/<name>/checkpoint/, so the same command with the same OUT continues a cut run. They stop
# themselves at TD_WALL / EVO_WALL seconds of their learning phases (default: what LIMIT
# leaves) and keep what they reached. A finished study's checkpoint/ is deleted
# (KEEP_CHECKPOINT=1 keeps it). Gather the docs with
#   python -m jaxrl_hrc.studies.keepaway.report $OUT/td_* $OUT/evolution --command "..."
#
#   OUT=runs/keepaway LIMIT=540 bash scripts/gpu/keepaway.sh
#   OUT=runs/keepaway LIMIT=220 TD_GROUPS="td_m5:[srl2_m5] td_j48:[srl2_j48]" CORES="0-1 2-3 4-5 6-7" bash scripts/gpu/keepaway.sh
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. CORES: the host
# cores of each process, space-separated, one per group, then evolution, then the sweep
# (default 0-1, 2-3, ... in that order). 2SRL needs scikit-learn (and joblib, threadpoolctl,
# narwhals): wheels in .whl/. SET (the TD studies), EVO_SET: more --set overrides. CPU dry run:
#   GPU=cpu CONFIG=configs/quick/keepaway.yaml SWEEP_BATCHES=1,4 SWEEP_CYCLES=50 LIMIT=600 CORES="0-1 0-1 0-1 0-1 0-1 0-1" OUT=/tmp/k bash scripts/gpu/keepaway.sh
set -u
source scripts/gpu/common.sh
if [ -d .whl ] && ! python3 -c "import sklearn" 2>/dev/null; then
  python3 -m pip install --quiet --no-index --no-deps --find-links .whl --target "$OUT/site" \
    scikit-learn joblib threadpoolctl narwhals > "$OUT/logs/pip.log" 2>&1
  export PYTHONPATH=$OUT/site:$PYTHONPATH
fi
TD_GROUPS=${TD_GROUPS:-"td_cmac:[random,always_hold,hand_coded,cmac] td_vqql:[vqql] td_m5:[srl2_m5] td_j48:[srl2_j48]"}
if ! python3 -c "import sklearn" 2>> "$OUT/logs/pip.log"; then  # 2SRL cannot run: the others still do
  echo "scikit-learn missing: the 2SRL groups left out" | tee -a "$OUT/jobs.txt"
  TD_GROUPS=$(echo "$TD_GROUPS" | tr ' ' '\n' | grep -v srl2 | tr '\n' ' ')
fi
CONFIG=${CONFIG:-configs/keepaway.yaml}
GAMES_PER_RUN=${GAMES_PER_RUN:-8}
TD_WALL=${TD_WALL:-$(( LIMIT - 80 ))}  # random play and the trees come first (~1 min)
EVO_WALL=${EVO_WALL:-$(( LIMIT - 30 ))}
read -r -a CORE_LIST <<< "${CORES:-0-1 2-3 4-5 6-7 8-9 10-11}"
RUN="python3 -m jaxrl_hrc.engine.cli run $CONFIG"
TD="--set games_per_run=$GAMES_PER_RUN --set max_wall_s=$TD_WALL --set explore.games=${EXPLORE_GAMES:-8}"
i=0
for g in $TD_GROUPS; do
  # shellcheck disable=SC2086  # TD and SET are lists of --set options
  job "${g%%:*}" "${CORE_LIST[$i]}" "$GPU" $RUN --out "$OUT/${g%%:*}" --set "variants=${g#*:}" $TD ${SET:-}
  i=$(( i + 1 ))
done
if [ "${EVOLUTION:-1}" != 0 ]; then
  # shellcheck disable=SC2086
  job evolution "${CORE_LIST[$i]}" "$GPU" $RUN --out "$OUT/evolution" --set "variants=[evolution]" \
    --set evolution.max_wall_s="$EVO_WALL" ${EVO_SET:-}
  i=$(( i + 1 ))
fi
if [ "${SWEEP:-1}" != 0 ]; then
  job sweep "${CORE_LIST[$i]}" "$GPU" python3 scripts/bench/keepaway.py --policies hand_coded \
    --batches "${SWEEP_BATCHES:-1,4,16,64,256,1024,4096,16384}" --cycles "${SWEEP_CYCLES:-2000}" --out "$OUT/keepaway_sweep.json"
fi
wait
for d in $(for g in $TD_GROUPS; do echo "${g%%:*}"; done) evolution; do  # a finished study needs no checkpoint; a cut one keeps it
  if [ -f "$OUT/$d/summary.json" ] && ! grep -q '"partial": true' "$OUT/$d/summary.json" && [ "${KEEP_CHECKPOINT:-0}" = 0 ]; then
    rm -rf "$OUT/$d/checkpoint"
  fi
done
cat "$OUT/jobs.txt"
[ "$GPU" = cuda ] && nvidia-smi --query-gpu=name,memory.used --format=csv >> "$OUT/machine.txt" 2>&1
true
