# Curran et al. 2016 as the paper's text states it; where the text is silent, the authors' C++
# (GitHub curranw/Core @5fbd292). Every setting, its source and the authors' value: docs/results/idrrl_fidelity.md.
experiment: curran_paper_mc3d_fig2
description: 'Fig. 2: MountainCar3D, Q-learning vs DRRL on the d = 1, 2, 3 PCA hyperplanes of good demonstrations.
  20 runs at the authors'' length (episode_budget = their num_epochs; total_steps = episodes x the 2,000-step cap, so every run can reach its budget).'
env:
  name: MountainCar3D
  static: {walls: clip}
  params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
variants:
- name: q
  algo: qlearning
  static: {table_size: 128000, table_layout: shared, initial_weight_noise: 0.01, terminal_bootstrap: true, total_steps: 100000000,
    steps_per_update: 200000, n_tilings: 16, tiles_per_dim: 10, n_eval_episodes: 5, eval_max_steps: 2000, max_episodes: 50000,
    episode_budget: 50000}
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d1
  algo: drrl
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 100000000
    steps_per_update: 200000
    n_tilings: 16
    tiles_per_dim: 10
    n_eval_episodes: 5
    eval_max_steps: 2000
    max_episodes: 50000
    episode_budget: 50000
    demos: &id001
      kind: good
      source: training
      n_states: 50000
      seed: 0
      train_steps: 3000000
      n_learners: 1
      min_length: 100
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
    pca_scale: true
    stage_range: box
    diag_samples: 2000
    dim: 1
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d2
  algo: drrl
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 100000000
    steps_per_update: 200000
    n_tilings: 16
    tiles_per_dim: 10
    n_eval_episodes: 5
    eval_max_steps: 2000
    max_episodes: 50000
    episode_budget: 50000
    demos: *id001
    pca_scale: true
    stage_range: box
    diag_samples: 2000
    dim: 2
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d3
  algo: drrl
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 100000000
    steps_per_update: 200000
    n_tilings: 16
    tiles_per_dim: 10
    n_eval_episodes: 5
    eval_max_steps: 2000
    max_episodes: 50000
    episode_budget: 50000
    demos: *id001
    pca_scale: true
    stage_range: box
    diag_samples: 2000
    dim: 3
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep: {seeds: 20}
run: {chunks: 100, final_window: 20}
