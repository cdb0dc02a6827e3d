experiment: idrrl_swimmer6_quick
description: CPU twin of configs/idrrl_swimmer6.yaml (4 seeds, 10k steps, 8 tilings, small best-of-2 demonstrations).
env: {name: Swimmer6, static: {actions: discrete}, params: {max_steps: 500}}
variants:
  - {name: q, algo: qlearning, static: &q {total_steps: 10000, steps_per_update: 5000, n_tilings: 8,
      tiles_per_dim: 10, table_size: 4096, low: &lo [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: &hi [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0], n_eval_episodes: 1, eval_max_steps: 200, max_episodes: 64},
     hparams: &hp {alpha: 0.1, gamma: 0.99, epsilon: 0.1}}
  - {name: idrrl, algo: idrrl, static: {<<: *q, demos: {kind: best, n_states: 1000, seed: 0, train_steps: 5000,
      n_learners: 2, rollout_steps: 500}, max_stage_episodes: 3, min_stage_episodes: 1}, hparams: *hp}
sweep: {seeds: 4}
run: {chunks: 2, final_window: 5}
