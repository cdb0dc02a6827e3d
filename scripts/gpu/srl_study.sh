#!/usr/bin/env bash
# The SRL study of Ren et al. 2021 (Tables 3-5) on one GPU as a queue of parts (one table, one
# task, a few values each), run by SRL_WORKERS processes at a time (default 4), each worker taking
# parts in priority order; then one merge into $OUT/srl.json and $OUT/srl.md
# (jaxrl_hrc.studies.srl.report recomputes every table's claims over all finished parts).
# Everything stops by itself at LIMIT: every part rewrites its srl.json after each finished run
# (marked "partial" until the part ends), a part still running 20 s before LIMIT is stopped
# (SIGTERM, then SIGKILL 5 s later: a part has no chunk to finish) and the merge uses
# whatever is on disk. No MPS of its own (the card may be shared with other jobs). Each srl.json carries the SRL training throughput
# (extra.srl_timing.images_per_s, compile apart), the RL programs' env steps/s (extra.rl_timing)
# and every stage's time; jobs.txt each part's wall time.
#
#   OUT=runs/srl_gpu LIMIT=520 SRL_SET="srl.epochs=10 rl.total_steps=200000" bash scripts/gpu/srl_study.sh
#
# OUT, LIMIT, BUNDLE, GPU: see scripts/gpu/common.sh. SRL_SET: --set overrides for every part.
# SRL_PARTS: the queue, one part a line "NAME TABLE TASK [OVERRIDE ...]" (default below).
# SRL_QUICK=1 uses configs/quick/ (a CPU dry run: GPU=cpu SRL_QUICK=1
# SRL_PARTS="t5 5 MobileRobot1D" bash scripts/gpu/srl_study.sh).
set -u
source scripts/gpu/common.sh
SRL_WORKERS=${SRL_WORKERS:-4}
SRL_SET=${SRL_SET:-}
DIR=configs; [ "${SRL_QUICK:-0}" = 1 ] && DIR=configs/quick
D1=MobileRobot1D; D2=MobileRobot2D
DEFAULT_PARTS="t4_2d_1_4 4 $D2 values=[1,4]
t4_1d_1_2 4 $D1 values=[1,2]
t5_2d 5 $D2
t5_1d 5 $D1
t4_2d_10_100 4 $D2 values=[10,100]
t4_1d_10_100 4 $D1 values=[10,100]
t3_2d_1_3 3 $D2 values=[1,3] rl.inputs=[srl] rl.algos=[ppo]
t3_1d_1_3 3 $D1 values=[1,3] rl.inputs=[srl] rl.algos=[ppo]
t4_2d_2_1000 4 $D2 values=[2,1000]
t4_1d_4_1000 4 $D1 values=[4,1000]
t3_2d_gt 3 $D2 values=[2] rl.inputs=[ground_truth]
t3_1d_gt 3 $D1 values=[2] rl.inputs=[ground_truth]
t4_2d_3_200 4 $D2 values=[3,200]
t4_1d_3_200 4 $D1 values=[3,200]
t3_2d_2_dqn 3 $D2 values=[2] rl.inputs=[srl] rl.algos=[dqn]
t3_2d_pixels 3 $D2 values=[2] rl.inputs=[pixels]
t4_2d_20_50 4 $D2 values=[20,50]
t4_1d_20_50 4 $D1 values=[20,50]
t3_1d_pixels 3 $D1 values=[2] rl.inputs=[pixels]"
SRL_PARTS=${SRL_PARTS:-$DEFAULT_PARTS}
worker() {  # worker W: the parts at positions W, W + SRL_WORKERS, ... of the queue, one after another
  local w=$1 i=0
  while read -r name table task overrides; do
    if [ $(( i % SRL_WORKERS )) -eq "$w" ]; then
      local t=$(( $(left) - 20 ))
      if [ "$t" -le 0 ]; then echo "$name rc=124 skipped (LIMIT)" >> "$OUT/jobs.txt"; i=$((i + 1)); continue; fi
      local sets=(--set plots=false --set "tasks=[$task]")
      for o in $SRL_SET $overrides; do sets+=(--set "$o"); done
      local s=$(date +%s)
      JAX_PLATFORMS=$GPU timeout -k 5 "$t" python3 -m jaxrl_hrc.engine.cli run "$DIR/srl_table$table.yaml" "${sets[@]}" \
        --out "$OUT/parts/$name" --quiet > "$OUT/logs/$name.log" 2>&1
      echo "$name rc=$? worker=$w start_s=$((s - T0)) wall_s=$(( $(date +%s) - s ))" >> "$OUT/jobs.txt"
    fi
    i=$((i + 1))
  done <<< "$SRL_PARTS"
}
for w in $(seq 0 $(( SRL_WORKERS - 1 ))); do worker "$w" & done
wait
python3 -m jaxrl_hrc.studies.srl.report "$OUT"/parts/*/srl.json --out "$OUT/srl" \
  --command "OUT=... LIMIT=$LIMIT SRL_SET='$SRL_SET' bash scripts/gpu/srl_study.sh" > "$OUT/logs/report.log" 2>&1
cat "$OUT/jobs.txt" "$OUT/logs/report.log"
