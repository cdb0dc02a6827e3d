#!/usr/bin/env bash
# Device call (session 6): the fused Q-learning kernel next to lax.scan (bench call C's
# qlearning_fused.json, which failed on the card in call 1), then the HRC suite groups that the
# CPU run in runs/hrc_1m_cpu has not reached yet (DOF 4, robot_robot, more_info), one process
# each: the suite's GPU wall time per group, and trained groups the CPU run can take over.
# Carry .site and .cache_demos. Results: $OUT/bench/r.tar.xz.NN and $OUT/r.tar.xz.NN.
set -u
T_ALL=${LIMIT:-540}; S=$(date +%s)
# ONLY_FUSED="qlearning_fused.json qlearning_cmdbuf.json": the bench workloads run first (in LIMIT_FUSED s);
# ONLY_FUSED='' (empty): none, the whole call for the HRC suite
ONLY_FUSED=${ONLY_FUSED-qlearning_fused.json}
if [ -n "$ONLY_FUSED" ]; then
  LIMIT=${LIMIT_FUSED:-100} ONLY=$ONLY_FUSED bash scripts/gpu/bench_c.sh
  mkdir -p "$OUT/bench" && mv "$OUT"/r.tar.xz.* "$OUT/bench/"; rm -rf /tmp/r
fi
# HRC_PARTS='' (empty): the whole suite in experiments_a.sh's seven processes (its GPU wall time)
five='["none", "one", "good", "all", "bad"]'
export HRC_PARTS=${HRC_PARTS-"{\"A\": [[4], $five], \"B\": [[5], [\"robot_robot\"]], \"C\": [[5], [\"more_info\"]]}"}
LIMIT=$(( T_ALL - ($(date +%s) - S) )) SKIP_LATENCY=1 bash scripts/gpu/experiments_a.sh
