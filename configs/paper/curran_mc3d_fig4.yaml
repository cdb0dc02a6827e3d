# Curran et al. 2016 as the paper's text states it; where the text is silent, the authors' C++
# (GitHub curranw/Core @5fbd292). Every setting, its source and the authors' value: docs/results/idrrl_fidelity.md.
experiment: curran_paper_mc3d_fig4
description: 'Fig. 4: MountainCar3D, IDRRL with 1,000 and 25,000 random demonstration states; 10,000 is fig3''s
  idrrl_random. 20 runs at the authors'' length (episode_budget = their num_epochs; total_steps = episodes x the 2,000-step cap, so every run can reach its budget).'
env:
  name: MountainCar3D
  static: {walls: clip}
  params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
variants:
- name: idrrl_random_1k
  algo: idrrl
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
    demos:
      kind: random
      n_states: 1000
      seed: 0
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
    pca_scale: true
    stage_range: box
    diag_samples: 2000
    unchanged_threshold: 0.95
    patience: 50
    min_stage_episodes: 1
    max_stage_episodes: 0
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 100.0}
- name: idrrl_random_25k
  algo: idrrl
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
    demos:
      kind: random
      n_states: 25000
      seed: 0
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
    pca_scale: true
    stage_range: box
    diag_samples: 2000
    unchanged_threshold: 0.95
    patience: 50
    min_stage_episodes: 1
    max_stage_episodes: 0
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 100.0}
sweep: {seeds: 20}
run: {chunks: 100, final_window: 20}
