# Curran et al. 2016 as the authors' C++ ran it (GitHub curranw/Core @5fbd292), where it differs
# from the paper's text. Every setting and its file:line: docs/results/idrrl_fidelity.md.
experiment: curran_authors_mc4d_fig5
description: 'Fig. 5: MountainCar4D, Q-learning vs IDRRL (good demonstrations, as the authors'' calls). 20 runs
  at the authors'' length (episode_budget = their num_epochs; total_steps = episodes x the 2,000-step cap, so every run can reach its budget).'
env:
  name: MountainCar4D
  static: {walls: clip}
  params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
variants:
- name: q
  algo: qlearning
  static: {table_size: 128000, table_layout: shared, initial_weight_noise: 0.01, terminal_bootstrap: true, total_steps: 400000000,
    steps_per_update: 400000, n_tilings: 10, tiles_per_dim: 10, n_eval_episodes: 5, eval_max_steps: 2000, max_episodes: 200000,
    episode_budget: 200000}
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: idrrl_good
  algo: idrrl
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    total_steps: 400000000
    steps_per_update: 400000
    n_tilings: 10
    tiles_per_dim: 10
    n_eval_episodes: 5
    eval_max_steps: 2000
    max_episodes: 200000
    episode_budget: 200000
    demos:
      kind: good
      source: training
      n_states: 50000
      seed: 0
      train_steps: 4000000
      n_learners: 4
      min_length: 100
      criterion: return
      good_min_return: -300.0
      bad_return: [-1000.0, -500.0]
      env_params: {max_steps: 2000, start_mode: 1, goal_reward: 100.0}
      q_static:
        n_tilings: 10
        tiles_per_var: []
    pca_scale: false
    stage_range: box
    diag_samples: 2000
    tiles_per_var: [11, 11, 11, 143, 143, 143]
    unchanged_threshold: 0.95
    patience: 50
    min_stage_episodes: 1
    max_stage_episodes: 0
    strict_threshold: true
    reuse_shaping: -0.1
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 0.0}
sweep: {seeds: 20}
run: {chunks: 200, final_window: 20}
