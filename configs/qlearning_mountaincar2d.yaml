experiment: qlearning_mountaincar2d
description: Tile-coded Q-learning on Gymnasium's MountainCar-v0 (sanity check), 20 runs x (alpha, epsilon) grid.
env: {name: MountainCar2D, params: {max_steps: 200}}
variants:
  - name: q
    algo: qlearning
    static: {total_steps: 500000, steps_per_update: 10000, n_tilings: 16, tiles_per_dim: 10,
             n_eval_episodes: 10, eval_max_steps: 200, max_episodes: 8192}
    hparams: {alpha: 0.1, gamma: 0.99, epsilon: 0.1}
sweep:
  seeds: 20
  axes: {hparams.alpha: [0.05, 0.1, 0.2, 0.5], hparams.epsilon: [0.0, 0.05, 0.1]}
run: {chunks: 5}
