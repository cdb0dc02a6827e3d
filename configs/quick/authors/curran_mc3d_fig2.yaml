# Curran et al. 2016 as the authors' C++ ran it (GitHub curranw/Core @5fbd292), where it differs
# from the paper's text. Every setting and its file:line: docs/results/idrrl_fidelity.md.
experiment: curran_authors_mc3d_fig2_quick
description: 'CPU twin of configs/authors/curran_mc3d_fig2.yaml: same variants, tiny budgets and demonstrations.'
env:
  name: MountainCar3D
  static: {walls: clip}
  params: {max_steps: 2000, start_mode: 1, goal_reward: 0.0}
variants:
- name: q
  algo: qlearning
  static: {table_size: 8192, table_layout: shared, initial_weight_noise: 0.01, terminal_bootstrap: true, total_steps: 3000,
    steps_per_update: 1500, n_tilings: 8, tiles_per_dim: 5, n_eval_episodes: 0, eval_max_steps: 100, max_episodes: 64,
    episode_budget: 40}
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d1
  algo: drrl
  static:
    table_size: 8192
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 3000
    steps_per_update: 1500
    n_tilings: 8
    tiles_per_dim: 5
    n_eval_episodes: 0
    eval_max_steps: 100
    max_episodes: 64
    episode_budget: 40
    demos: &id001
      kind: good
      source: training
      n_states: 300
      seed: 0
      train_steps: 10000
      n_learners: 1
      min_length: 1
      criterion: return
      good_min_return: -1000000000.0
      bad_return: [-1000000000.0, 1000000000.0]
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 0.0}
      q_static: {n_tilings: 4}
    pca_scale: false
    stage_range: box
    diag_samples: 0
    dim: 1
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d2
  algo: drrl
  static:
    table_size: 8192
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 3000
    steps_per_update: 1500
    n_tilings: 8
    tiles_per_dim: 5
    n_eval_episodes: 0
    eval_max_steps: 100
    max_episodes: 64
    episode_budget: 40
    demos: *id001
    pca_scale: false
    stage_range: box
    diag_samples: 0
    dim: 2
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: drrl_d3
  algo: drrl
  static:
    table_size: 8192
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 3000
    steps_per_update: 1500
    n_tilings: 8
    tiles_per_dim: 5
    n_eval_episodes: 0
    eval_max_steps: 100
    max_episodes: 64
    episode_budget: 40
    demos: *id001
    pca_scale: false
    stage_range: box
    diag_samples: 0
    dim: 3
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep: {seeds: 2}
run: {chunks: 1, final_window: 5}
