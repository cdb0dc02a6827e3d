#!/usr/bin/env bash
# The SRL study of Ren et al. 2021 (Tables 3-5) on one GPU, split into parts that run side by
# side under MPS (each part is a chain of small compiled programs; side by side they overlap
# on the card and compile on separate cores), then merged into $OUT/srl.json and $OUT/srl.md
# (jaxrl_hrc.studies.srl.report recomputes every table's claims over all its parts). Parts:
#   Table 3, per task: conv configuration 1, 2, 3 (PPO and DQN on the learned states) and the
#     baselines (PPO and DQN on the ground truth; PPO and DQN on the raw pixels);
#   Table 4, per task: the embedded dimensions in five chunks of two;
#   Table 5, per task: the five datasets in one part (they share the behaviour PPO).
# Each part's srl.json carries the SRL training throughput (extra.srl_timing.images_per_s,
# compile apart), the RL programs' env steps/s (extra.rl_timing) and every stage's time.
#
#   OUT=runs/srl_gpu LIMIT=600 bash scripts/gpu/srl_study.sh
#
# OUT, LIMIT, BUNDLE, GPU: see scripts/gpu/common.sh. SRL_TASKS (default "MobileRobot1D
# MobileRobot2D"), SRL_TABLES (default "3 4 5"), SRL_SET (extra --set overrides for every
# part, e.g. "rl.total_steps=200000 srl.epochs=10"), SRL_QUICK=1 uses configs/quick/ (a CPU
# dry run: GPU=cpu SRL_QUICK=1 SRL_TASKS=MobileRobot1D SRL_TABLES=5 bash scripts/gpu/srl_study.sh).
set -u
source scripts/gpu/common.sh
SRL_TASKS=${SRL_TASKS:-"MobileRobot1D MobileRobot2D"}
SRL_TABLES=${SRL_TABLES:-"3 4 5"}
SRL_SET=${SRL_SET:-}
DIR=configs; [ "${SRL_QUICK:-0}" = 1 ] && DIR=configs/quick
RUN="python3 -m jaxrl_hrc.engine.cli run"
CORES=0-$(( $(nproc) - 1 ))
SETS=(--set plots=false)
for s in $SRL_SET; do SETS+=(--set "$s"); done
part() {  # part NAME TABLE TASK OVERRIDES...
  local name=$1 table=$2 task=$3; shift 3
  local extra=(); for o in "$@"; do extra+=(--set "$o"); done
  job "$name" $CORES $GPU $RUN "$DIR/srl_table$table.yaml" --set "tasks=[$task]" "${SETS[@]}" "${extra[@]}" \
    --out "$OUT/parts/$name" --quiet
}
mps_start
for task in $SRL_TASKS; do
  for t in $SRL_TABLES; do
    case $t in
      3) if [ "$DIR" = configs ]; then
           for c in 1 2 3; do part "t3_${task}_c$c" 3 "$task" "values=[$c]" "rl.inputs=[srl]"; done
           part "t3_${task}_ground_truth" 3 "$task" "values=[2]" "rl.inputs=[ground_truth]"
           part "t3_${task}_pixels" 3 "$task" "values=[2]" "rl.inputs=[pixels]"
         else part "t3_$task" 3 "$task"; fi ;;
      4) if [ "$DIR" = configs ]; then
           for chunk in "1,2" "3,4" "10,20" "50,100" "200,1000"; do part "t4_${task}_${chunk//,/_}" 4 "$task" "values=[$chunk]"; done
         else part "t4_$task" 4 "$task"; fi ;;
      5) part "t5_$task" 5 "$task" ;;
    esac
  done
done
wait
mps_stop
python3 -m jaxrl_hrc.studies.srl.report "$OUT"/parts/*/srl.json --out "$OUT/srl" \
  --command "OUT=... LIMIT=$LIMIT SRL_TASKS='$SRL_TASKS' SRL_TABLES='$SRL_TABLES' SRL_SET='$SRL_SET' bash scripts/gpu/srl_study.sh" \
  > "$OUT/logs/report.log" 2>&1
cat "$OUT/jobs.txt" "$OUT/logs/report.log"
