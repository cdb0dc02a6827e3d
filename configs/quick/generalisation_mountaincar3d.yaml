experiment: generalisation_mountaincar3d
description: Quick twin of generalisation_mountaincar3d (90k env steps per TD learner, 8 generations of 50 policies x 3 episodes, 4 seeds).
env: {name: MountainCar3D, params: {max_steps: 2000, goal_reward: 100.0, start_mode: 1}}
variants:
  - name: q
    algo: qlearning
    static: {total_steps: 90000, steps_per_update: 10000, n_tilings: 16, tiles_per_dim: 10,
             n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: vqql
    algo: vqql
    static: {total_steps: 90000, explore_steps: 10000, steps_per_update: 10000, n_centroids: 64,
             n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024, diag_states: 2000}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: cmac_1d
    algo: qlearning
    static: {total_steps: 90000, steps_per_update: 10000, one_dimensional: true, n_tilings: 32, tiles_per_dim: 10,
             n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: evolution
    algo: evolution
    static: {generations: 8, population: 50, n_elite: 5, hidden: 8, episodes: 3, max_episode_steps: 2000,
             n_eval_episodes: 4}
    hparams: {init_std: 1.0, sigma_soft: 0.05, sigma_strong: 0.5, p_strong: 0.1}
  - name: drrl
    algo: drrl
    static: {total_steps: 90000, steps_per_update: 10000, n_tilings: 16, tiles_per_dim: 10, dim: 2,
             demos: {kind: random, n_states: 2000, seed: 0},
             n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
  - name: idrrl
    algo: idrrl
    static: {total_steps: 90000, steps_per_update: 10000, n_tilings: 16, tiles_per_dim: 10,
             demos: {kind: random, n_states: 2000, seed: 0}, min_stage_episodes: 3, max_stage_episodes: 10,
             n_eval_episodes: 4, eval_max_steps: 1000, max_episodes: 1024}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep: {seeds: 4}
run: {chunks: 2}
