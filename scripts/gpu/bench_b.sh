#!/usr/bin/env bash
# Device call B (session 2): the benchmark workloads that were missing or stale, one at a time
# on an otherwise idle GPU (scripts/bench/run_all.py), raw files into $R/raw.
# Carry .whl_a (not .site). Results come back as $OUT/r.tar.xz.NN.
set -u
source scripts/gpu/common.sh
python3 scripts/bench/run_all.py --raw $R/raw --out $R/benchmarks.json \
  --only bandwidth.json mountain_car.json qlearning.json ppo_vs_brax.json 2>&1 | tee $R/logs/run_all.log
pack
