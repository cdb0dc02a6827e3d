# Curran et al. 2016 as the paper's text states it; where the text is silent, the authors' C++
# (GitHub curranw/Core @5fbd292). Every setting, its source and the authors' value: docs/results/idrrl_fidelity.md.
experiment: curran_paper_swimmer6_fig7_quick
description: 'CPU twin of configs/paper/curran_swimmer6_fig7.yaml: same variants, tiny budgets and demonstrations; the swimmer solver with the substeps in a loop (auto_scalar: the same arithmetic, a fraction of the compile).'
env:
  name: Swimmer6
  static: {actions: discrete, solver: auto_scalar}
  params: {max_steps: 200, init_angle: 3.14159265}
variants:
- name: q
  algo: qlearning
  static:
    table_size: 8192
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    low: &id001 [-3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0, -3.2, -8.0]
    high: &id002 [3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0, 3.2, 8.0]
    total_steps: 800
    steps_per_update: 400
    n_tilings: 8
    tiles_per_dim: 4
    n_eval_episodes: 0
    eval_max_steps: 50
    max_episodes: 64
    episode_budget: 6
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
- name: idrrl
  algo: idrrl
  static:
    table_size: 8192
    table_layout: shared
    initial_weight_noise: 0.01
    terminal_bootstrap: true
    low: *id001
    high: *id002
    total_steps: 800
    steps_per_update: 400
    n_tilings: 8
    tiles_per_dim: 4
    n_eval_episodes: 0
    eval_max_steps: 50
    max_episodes: 64
    episode_budget: 6
    demos:
      kind: best
      n_states: 300
      seed: 0
      train_steps: 600
      n_learners: 2
      env_params: {max_steps: 200, init_angle: 3.14159265}
      rollout_steps: 200
    pca_scale: false
    stage_range: box
    diag_samples: 0
    unchanged_threshold: 0.95
    patience: 1
    min_stage_episodes: 1
    max_stage_episodes: 3
    dims: [2]
  hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1, reuse_shift: 0.0}
sweep: {seeds: 2}
run: {chunks: 1, final_window: 5}
