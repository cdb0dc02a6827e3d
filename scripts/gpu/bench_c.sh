#!/usr/bin/env bash
# Device call C (session 3): the benchmark workloads on an otherwise idle GPU, most wanted first
# (the fused Q-learning kernel vs lax.scan, memory bandwidth, brax PPO side by side, then gymnax,
# Q-learning scaling, BallTable), within LIMIT; ONLY="a.json b.json" picks others.
# Carry .site (siteX + benchX bundles). Results come back as $OUT/r.tar.xz.NN.
set -u
source scripts/gpu/common.sh
python3 scripts/bench/run_all.py --raw $R/raw --out $R/benchmarks.json --budget $(( $(left) - 15 )) \
  --ppo-steps ${PPO_STEPS:-1000000} \
  --only ${ONLY:-bandwidth.json qlearning_fused.json qlearning_cmdbuf.json ppo_vs_brax.json mountain_car.json qlearning.json ball_table.json} 2>&1 | tee $R/logs/run_all.log
pack
