#!/usr/bin/env bash
# Short device call: the card's copy bandwidth and our PPO vs brax's PPO on BallTable
# (scripts/bench/run_all.py workloads bandwidth.json, ppo_vs_brax.json). Carry .whl_a.
set -u
source scripts/gpu/common.sh
timeout ${BENCH_LIMIT:-270} python3 scripts/bench/run_all.py --raw $R/raw --out $R/benchmarks.json \
  --only bandwidth.json ppo_vs_brax.json 2>&1 | tee $R/logs/run_all.log
pack
