experiment: random_mountaincar3d
description: Uniform-random policy on MountainCar3D (engine smoke test).
env: {name: MountainCar3D, params: {max_steps: 500}}
variants:
  - {name: random, algo: random, static: {total_steps: 6000, steps_per_update: 500, max_episodes: 64}}
sweep: {seeds: 4}
run: {chunks: 3}
