#!/usr/bin/env bash
# The SRL study of Ren et al. 2021 (Tables 3-5) on one GPU: one `jaxrl-hrc run` per table x
# task (six processes side by side under MPS; each is a chain of small compiled programs, so
# they overlap on the card and compile on separate cores), then one merge into
# $OUT/srl.json / $OUT/srl.md (jaxrl_hrc.studies.srl.report). Each part's srl.json carries the
# SRL training throughput (extra.srl_timing.images_per_s, compile apart) and every stage's time.
#
#   OUT=runs/srl_gpu LIMIT=900 bash scripts/gpu/srl_study.sh
#
# OUT, LIMIT, BUNDLE, GPU: see scripts/gpu/common.sh. SRL_CONFIGS (default the three
# configs/srl_table*.yaml), SRL_TASKS (default "MobileRobot1D MobileRobot2D"), SRL_SET (extra
# --set overrides for every part, e.g. "rl.total_steps=200000"). A CPU dry run:
#   GPU=cpu SRL_CONFIGS="configs/quick/srl_table4.yaml" SRL_TASKS=MobileRobot1D bash scripts/gpu/srl_study.sh
set -u
source scripts/gpu/common.sh
SRL_CONFIGS=${SRL_CONFIGS:-"configs/srl_table3.yaml configs/srl_table4.yaml configs/srl_table5.yaml"}
SRL_TASKS=${SRL_TASKS:-"MobileRobot1D MobileRobot2D"}
SRL_SET=${SRL_SET:-}
RUN="python3 -m jaxrl_hrc.engine.cli run"
CORES=0-$(( $(nproc) - 1 ))
SETS=(--set plots=false)
for s in $SRL_SET; do SETS+=(--set "$s"); done
mps_start
for cfg in $SRL_CONFIGS; do
  name=$(basename "$cfg" .yaml)
  for task in $SRL_TASKS; do
    job "${name}_$task" $CORES $GPU $RUN "$cfg" --set "tasks=[$task]" "${SETS[@]}" --out "$OUT/$name/$task" --quiet
  done
done
wait
mps_stop
python3 -m jaxrl_hrc.studies.srl.report "$OUT"/*/*/srl.json --out "$OUT/srl" \
  --command "OUT=... bash scripts/gpu/srl_study.sh (SRL_CONFIGS='$SRL_CONFIGS' SRL_TASKS='$SRL_TASKS' SRL_SET='$SRL_SET')" \
  > "$OUT/logs/report.log" 2>&1
cat "$OUT/jobs.txt" "$OUT/logs/report.log"
