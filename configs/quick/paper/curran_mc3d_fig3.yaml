# Curran et al. 2016 as the paper's text states it; where the text is silent, the authors' C++
# (GitHub curranw/Core @5fbd292). Every setting, its source and the authors' value: docs/results/idrrl_fidelity.md.
experiment: curran_paper_mc3d_fig3_quick
description: 'CPU twin of configs/paper/curran_mc3d_fig3.yaml: same variants, tiny budgets and demonstrations.'
env:
  name: MountainCar3D
  static: {walls: clip}
  params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
variants:
- name: idrrl_good
  algo: idrrl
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
    demos:
      kind: good
      source: training
      n_states: 300
      seed: 0
      train_steps: 40000
      n_learners: 2
      min_length: 1
      env_params: {max_steps: 400, start_mode: 1, goal_reward: 100.0}
      q_static: {n_tilings: 4}
      good_max_length: 400
      bad_length: [1, 400]
    pca_scale: true
    stage_range: box
    diag_samples: 0
    unchanged_threshold: 0.95
    patience: 1
    min_stage_episodes: 1
    max_stage_episodes: 3
    dims: [2]
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 100.0}
- name: idrrl_bad
  algo: idrrl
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
    demos:
      kind: bad
      source: training
      n_states: 300
      seed: 0
      train_steps: 40000
      n_learners: 2
      min_length: 1
      env_params: {max_steps: 400, start_mode: 1, goal_reward: 100.0}
      q_static: {n_tilings: 4}
      good_max_length: 400
      bad_length: [1, 400]
    pca_scale: true
    stage_range: box
    diag_samples: 0
    unchanged_threshold: 0.95
    patience: 1
    min_stage_episodes: 1
    max_stage_episodes: 3
    dims: [2]
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 100.0}
- name: idrrl_random
  algo: idrrl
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
    demos:
      kind: random
      n_states: 300
      seed: 0
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
    pca_scale: true
    stage_range: box
    diag_samples: 0
    unchanged_threshold: 0.95
    patience: 1
    min_stage_episodes: 1
    max_stage_episodes: 3
    dims: [2]
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 100.0}
sweep: {seeds: 2}
run: {chunks: 1, final_window: 5}
