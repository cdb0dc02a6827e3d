#!/usr/bin/env bash
# Device call C (session 3): the benchmark workloads on an otherwise idle GPU, most wanted first
# (brax PPO side by side, then memory bandwidth, gymnax, Q-learning, BallTable), within LIMIT.
# Carry .site (siteX + benchX bundles). Results come back as $OUT/r.tar.xz.NN.
set -u
source scripts/gpu/common.sh
python3 scripts/bench/run_all.py --raw $R/raw --out $R/benchmarks.json --budget $(( $(left) - 15 )) \
  --ppo-steps ${PPO_STEPS:-1000000} \
  --only ppo_vs_brax.json bandwidth.json mountain_car.json qlearning.json ball_table.json 2>&1 | tee $R/logs/run_all.log
pack
