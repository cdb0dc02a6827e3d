experiment: qlearning_mountaincar4d
description: Quick twin of qlearning_mountaincar4d (hashed table, fewer steps and seeds).
env: {name: MountainCar4D, params: {max_steps: 2000, goal_reward: 100.0, start_mode: 1}}
variants:
  - name: q
    algo: qlearning
    static: {total_steps: 60000, steps_per_update: 10000, n_tilings: 16, tiles_per_dim: 10,
             table_size: 16384, n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep: {seeds: 8}
run: {chunks: 3}
