experiment: idrrl_mountain_car3d_quick
description: CPU twin of configs/idrrl_mountain_car3d.yaml (every variant, 4 seeds, 20k steps, small demonstrations).
env: {name: MountainCar3D}
variants:
  - {name: q, algo: qlearning, static: &q {total_steps: 20000, steps_per_update: 10000, n_tilings: 16,
      tiles_per_dim: 10, n_eval_episodes: 2, eval_max_steps: 500, max_episodes: 256}, hparams: &hp {alpha: 0.1, gamma: 0.99, epsilon: 0.1}}
  - {name: drrl_d1, algo: drrl, static: {<<: *q, dim: 1, demos: &good {kind: good, n_states: 150, seed: 0, train_steps: 60000,
      n_learners: 2, rollout_steps: 4000, max_rollouts: 20}}, hparams: *hp}
  - {name: drrl_d2, algo: drrl, static: {<<: *q, dim: 2, demos: *good}, hparams: *hp}
  - {name: drrl_d3, algo: drrl, static: {<<: *q, dim: 3, demos: *good}, hparams: *hp}
  - {name: idrrl_good, algo: idrrl, static: &idrrl {<<: *q, demos: *good, max_stage_episodes: 2, min_stage_episodes: 1}, hparams: *hp}
  - {name: idrrl_bad, algo: idrrl, static: {<<: *idrrl, demos: {kind: bad, n_states: 100, seed: 0, train_steps: 60000,
      n_learners: 2, rollout_steps: 20000, max_rollouts: 20}}, hparams: *hp}
  - {name: idrrl_random, algo: idrrl, static: {<<: *idrrl, demos: &random {kind: random, n_states: 2000, seed: 0}}, hparams: *hp}
  - {name: idrrl_1k, algo: idrrl, static: {<<: *idrrl, demos: {kind: random, n_states: 1000, seed: 0}}, hparams: *hp}
  - {name: idrrl_10k, algo: idrrl, static: {<<: *idrrl, demos: *random}, hparams: *hp}
  - {name: idrrl_25k, algo: idrrl, static: {<<: *idrrl, demos: {kind: random, n_states: 5000, seed: 0}}, hparams: *hp}
sweep: {seeds: 4}
run: {chunks: 2, final_window: 5}
