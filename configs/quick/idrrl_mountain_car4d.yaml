experiment: idrrl_mountain_car4d_quick
description: CPU twin of configs/idrrl_mountain_car4d.yaml (4 seeds, 20k steps, hashed full-state table of 2^14 slots).
env: {name: MountainCar4D}
variants:
  - {name: q, algo: qlearning, static: &q {total_steps: 20000, steps_per_update: 10000, n_tilings: 16,
      tiles_per_dim: 10, table_size: 16384, n_eval_episodes: 2, eval_max_steps: 500, max_episodes: 256},
     hparams: &hp {alpha: 0.1, gamma: 0.99, epsilon: 0.1}}
  - {name: idrrl_random, algo: idrrl, static: {<<: *q, demos: {kind: random, n_states: 2000, seed: 0},
      max_stage_episodes: 2, min_stage_episodes: 1}, hparams: *hp}
sweep: {seeds: 4}
run: {chunks: 2, final_window: 5}
