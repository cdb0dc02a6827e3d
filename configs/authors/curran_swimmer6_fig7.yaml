# Curran et al. 2016 as the authors' C++ ran it (GitHub curranw/Core @5fbd292), where it differs
# from the paper's text. Every setting and its file:line: docs/results/idrrl_fidelity.md.
experiment: curran_authors_swimmer6_fig7
description: 'Fig. 7: 6-link swimmer, Q-learning vs IDRRL (demonstrations: the Q-learners'' best training episodes).
  20 runs at the authors'' length (episode_budget = their num_epochs; total_steps caps the env steps).'
env:
  name: Swimmer6
  static: {actions: discrete, reward: velocity}
  params: {max_steps: 1500, init_angle: 3.14159265}
variants:
- name: q
  algo: qlearning
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    low: &id001 [-3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0]
    high: &id002 [3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0]
    total_steps: 150000000
    steps_per_update: 150000
    n_tilings: 32
    tiles_per_dim: 10
    n_eval_episodes: 2
    eval_max_steps: 1500
    max_episodes: 100000
    episode_budget: 100000
    tiles_per_var: &id003 [5, 1, 5, 1, 5, 1, 5, 1, 5, 1, 5, 1]
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: idrrl
  algo: idrrl
  static:
    table_size: 128000
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    low: *id001
    high: *id002
    total_steps: 150000000
    steps_per_update: 150000
    n_tilings: 32
    tiles_per_dim: 10
    n_eval_episodes: 2
    eval_max_steps: 1500
    max_episodes: 100000
    episode_budget: 100000
    tiles_per_var: *id003
    demos:
      kind: good
      source: training
      n_states: 50000
      seed: 0
      train_steps: 150000000
      n_learners: 1
      min_length: 100
      criterion: return
      good_min_return: 300.0
      bad_return: [-1000000000.0, 100.0]
      env_params: {max_steps: 1500, init_angle: 3.14159265}
      q_static:
        n_tilings: 32
        tiles_per_var: *id003
    pca_scale: false
    stage_range: box
    diag_samples: 2000
    dims: [6, 7, 8, 9, 10, 11]
    unchanged_threshold: 0.95
    patience: 50
    min_stage_episodes: 1
    max_stage_episodes: 0
    strict_threshold: true
    reuse_shaping: -0.1
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 0.0}
sweep: {seeds: 20}
run: {chunks: 1000, final_window: 20}
