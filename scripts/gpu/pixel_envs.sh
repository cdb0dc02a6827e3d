#!/usr/bin/env bash
# Rendered pixel-env steps per second on one GPU (scripts/bench/pixel_envs.py): MobileRobot2D at
# 1, 4, 16, ..., 16,384 parallel envs, then the other three mobile-robot tasks at 16,384; 64 x 64 RGB;
# best of 2 calls of at most about 1 s each after the compile (compiles dominate the wall time).
# Writes $OUT/pixel_envs.json (copy it to docs/results/raw/pixel_envs_<card>.json).
#
#   OUT=runs/pixel_envs LIMIT=60 bash scripts/gpu/pixel_envs.sh
#   GPU=cpu BATCHES=1,4 STEPS=10 ENVS=MobileRobot2D OUT=/tmp/pix bash scripts/gpu/pixel_envs.sh   # CPU dry run
#
# OUT, LIMIT (seconds, default 3600), BUNDLE, GPU: see scripts/gpu/common.sh. BATCHES, STEPS,
# ENVS, IMAGE_SIZE: scripts/bench/pixel_envs.py's --batches, --steps, --envs, --image-size.
set -u
source scripts/gpu/common.sh
ARGS=(--out "$OUT/pixel_envs.json" --steps "${STEPS:-100}" --image-size "${IMAGE_SIZE:-64}" --repeats 2 --max-call-s 1)
[ -n "${BATCHES:-}" ] && ARGS+=(--batches "$BATCHES")
[ -n "${ENVS:-}" ] && ARGS+=(--envs "$ENVS")
job pixel_envs 0-$(( $(nproc) - 1 )) "$GPU" python3 scripts/bench/pixel_envs.py "${ARGS[@]}"
wait
cat "$OUT/jobs.txt"
tail -n 20 "$OUT/logs/pixel_envs.log"
