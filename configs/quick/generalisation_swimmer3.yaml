experiment: generalisation_swimmer3
description: Quick twin of generalisation_swimmer3 (40k env steps per TD learner, 200-step episodes, 5 generations of 20 policies x 2 episodes, 4 seeds).
env: {name: Swimmer3, static: {actions: discrete}, params: {max_steps: 200}}
variants:
  - name: q
    algo: qlearning
    static: {total_steps: 40000, steps_per_update: 10000, n_tilings: 32, tiles_per_dim: 10, table_size: 65536,
             low: [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0],
             n_eval_episodes: 2, eval_max_steps: 200, max_episodes: 256}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: vqql
    algo: vqql
    static: {total_steps: 40000, explore_steps: 10000, steps_per_update: 10000, n_centroids: 64,
             n_eval_episodes: 2, eval_max_steps: 200, max_episodes: 256, diag_states: 2000}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: cmac_1d
    algo: qlearning
    static: {total_steps: 40000, steps_per_update: 10000, one_dimensional: true, n_tilings: 32, tiles_per_dim: 10,
             low: [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0],
             n_eval_episodes: 2, eval_max_steps: 200, max_episodes: 256}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: evolution
    algo: evolution
    static: {generations: 5, population: 20, n_elite: 4, hidden: 8, episodes: 2, max_episode_steps: 200,
             low: [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0],
             n_eval_episodes: 2}
    hparams: {init_std: 1.0, sigma_soft: 0.05, sigma_strong: 0.5, p_strong: 0.1}
  - name: drrl
    algo: drrl
    static: {total_steps: 40000, steps_per_update: 10000, n_tilings: 32, tiles_per_dim: 10, table_size: 65536, dim: 3,
             demos: {kind: random, n_states: 2000, seed: 0},
             low: [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0],
             n_eval_episodes: 2, eval_max_steps: 200, max_episodes: 256}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: idrrl
    algo: idrrl
    static: {total_steps: 40000, steps_per_update: 10000, n_tilings: 32, tiles_per_dim: 10, table_size: 65536,
             demos: {kind: random, n_states: 2000, seed: 0}, min_stage_episodes: 2, max_stage_episodes: 5,
             low: [-3.1416, -4.0, -3.1416, -4.0, -3.1416, -4.0], high: [3.1416, 4.0, 3.1416, 4.0, 3.1416, 4.0],
             n_eval_episodes: 2, eval_max_steps: 200, max_episodes: 256}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep: {seeds: 4}
run: {chunks: 2}
