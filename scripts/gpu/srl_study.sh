#!/usr/bin/env bash
# The SRL study of Ren et al. 2021 (Tables 3-5) on one GPU as a queue of parts (one table, one
# task, a few values each, each with its own sizes), run by SRL_WORKERS processes at a time
# (default 6), each worker taking the next part not yet taken, in queue order; then one merge
# into $OUT/srl.json and $OUT/srl.md (jaxrl_hrc.studies.srl.report recomputes every table's
# claims over all finished parts).
#
# Resumable: a part whose $OUT/parts/NAME/srl.json says "partial": false is not run again, so the
# same command on the same OUT finishes what a stopped run left. Everything stops by itself at
# LIMIT: every part rewrites its srl.json after each finished run (marked "partial" until the part
# ends), a part still running 20 s before LIMIT is stopped (SIGTERM, then SIGKILL 5 s later) and
# the merge uses whatever is on disk. No MPS of its own (the card may be shared with other jobs).
# Compiled programs go to a persistent JAX cache outside OUT (SRL_CACHE, default
# /tmp/srl_jax_cache; SRL_CACHE=0: none), so a program that two parts share compiles once.
# Each srl.json carries the SRL training throughput (extra.srl_timing.images_per_s, compile
# apart), the RL programs' env steps/s (extra.rl_timing) and every stage's time; jobs.txt each
# part's wall time.
#
#   OUT=runs/srl_gpu LIMIT=520 bash scripts/gpu/srl_study.sh
#
# OUT, LIMIT, BUNDLE, GPU: see scripts/gpu/common.sh. SRL_SET: --set overrides for every part
# (applied after the part's own, so they win). SRL_PARTS: the queue, one part a line "NAME TABLE TASK [OVERRIDE ...]"
# (default below: Table 3 at the paper's sizes, SRL 30 epochs and RL 1e6 steps, PPO and DQN on
# the learned states, the ground truth and the raw pixels; then Table 4 with SRL 10 epochs and
# RL 1e6 steps; then Table 5 with SRL 10 epochs and RL 2e5 steps).
# SRL_QUICK=1 uses configs/quick/ (a CPU dry run: GPU=cpu SRL_QUICK=1 SRL_WORKERS=1
# SRL_PARTS="t3 3 MobileRobot1D values=[1]" bash scripts/gpu/srl_study.sh).
set -u
source scripts/gpu/common.sh
SRL_WORKERS=${SRL_WORKERS:-6}
SRL_SET=${SRL_SET:-}
SRL_CACHE=${SRL_CACHE:-/tmp/srl_jax_cache}
if [ "$SRL_CACHE" != 0 ]; then mkdir -p "$SRL_CACHE"; export JAX_COMPILATION_CACHE_DIR=$SRL_CACHE; fi
DIR=configs; [ "${SRL_QUICK:-0}" = 1 ] && DIR=configs/quick
D1=MobileRobot1D; D2=MobileRobot2D
T3="srl.epochs=30 rl.total_steps=1000000"   # the paper's sizes
T4="srl.epochs=10 rl.total_steps=1000000"   # SRL reduced
T5="srl.epochs=10 rl.total_steps=200000"    # SRL and RL reduced (25 learners per program)
# Longest parts first (Table 3's configuration 3 and the DQN-on-pixels parts), so that the
# queue ends with short ones; Table 3 complete before Table 4, Table 5 last.
DEFAULT_PARTS="t3_2d_c3 3 $D2 values=[3] rl.inputs=[srl] $T3
t3_1d_c3 3 $D1 values=[3] rl.inputs=[srl] $T3
t3_2d_c2 3 $D2 values=[2] rl.inputs=[srl] $T3
t3_1d_c2 3 $D1 values=[2] rl.inputs=[srl] $T3
t3_2d_pixels 3 $D2 values=[2] rl.inputs=[pixels] $T3
t3_1d_pixels 3 $D1 values=[2] rl.inputs=[pixels] $T3
t3_2d_c1 3 $D2 values=[1] rl.inputs=[srl] $T3
t3_1d_c1 3 $D1 values=[1] rl.inputs=[srl] $T3
t3_2d_gt 3 $D2 values=[2] rl.inputs=[ground_truth] $T3
t3_1d_gt 3 $D1 values=[2] rl.inputs=[ground_truth] $T3
t4_2d_1_4 4 $D2 values=[1,4] $T4
t4_1d_1_2 4 $D1 values=[1,2] $T4
t4_2d_10_100 4 $D2 values=[10,100] $T4
t4_1d_10_100 4 $D1 values=[10,100] $T4
t4_2d_2_1000 4 $D2 values=[2,1000] $T4
t4_1d_4_1000 4 $D1 values=[4,1000] $T4
t4_2d_3_200 4 $D2 values=[3,200] $T4
t4_1d_3_200 4 $D1 values=[3,200] $T4
t4_2d_20_50 4 $D2 values=[20,50] $T4
t4_1d_20_50 4 $D1 values=[20,50] $T4
t5_2d 5 $D2 $T5
t5_1d 5 $D1 $T5"
SRL_PARTS=${SRL_PARTS:-$DEFAULT_PARTS}
CLAIMS=$OUT/claims.$T0; mkdir -p "$CLAIMS"
worker() {  # worker W: the next unclaimed part of the queue (mkdir claims it atomically), one after another
  local w=$1
  while read -r name table task overrides; do
    mkdir "$CLAIMS/$name" 2>/dev/null || continue
    if grep -qs '"partial": false' "$OUT/parts/$name/srl.json"; then echo "$name done before" >> "$OUT/jobs.txt"; continue; fi
    local t=$(( $(left) - 20 ))
    if [ "$t" -le 0 ]; then echo "$name rc=124 skipped (LIMIT)" >> "$OUT/jobs.txt"; continue; fi
    local sets=(--set plots=false --set "tasks=[$task]")
    for o in $overrides $SRL_SET; do sets+=(--set "$o"); done
    local s=$(date +%s)
    JAX_PLATFORMS=$GPU timeout -k 5 "$t" python3 -m jaxrl_hrc.engine.cli run "$DIR/srl_table$table.yaml" "${sets[@]}" \
      --out "$OUT/parts/$name" --quiet > "$OUT/logs/$name.log" 2>&1
    echo "$name rc=$? worker=$w start_s=$((s - T0)) wall_s=$(( $(date +%s) - s ))" >> "$OUT/jobs.txt"
  done <<< "$SRL_PARTS"
}
for w in $(seq 0 $(( SRL_WORKERS - 1 ))); do worker "$w" & done
wait
rm -rf "$CLAIMS"
python3 -m jaxrl_hrc.studies.srl.report "$OUT"/parts/*/srl.json --out "$OUT/srl" \
  --command "OUT=... LIMIT=$LIMIT SRL_SET='$SRL_SET' bash scripts/gpu/srl_study.sh" > "$OUT/logs/report.log" 2>&1
cat "$OUT/jobs.txt" "$OUT/logs/report.log"
