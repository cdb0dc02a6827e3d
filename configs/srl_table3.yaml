kind: srl
experiment: srl_table3
description: >-
  Ren et al. 2021 Table 3 / Fig. 5 (network configuration): the autoencoder with the three
  conv configurations of §5.1 (embedded dimension 200), trained on 20,000 images of a random
  policy (80 / 20 split, 30 epochs, best validation loss kept), then PPO on the frozen states,
  on the ground truth and on the raw pixels, 5 seeds x 1e6 steps; GTC, GTC_mean, KNN-MSE and
  the mean reward of the last 100 episodes. PPO: Appendix A.3 (lr 2.5e-4, 4 epochs, clip 0.2,
  c1 0.5, c2 0.01, minibatches of 128) with 32 envs x 16 steps per update.
table: network
values: [1, 2, 3]
tasks: [MobileRobot1D, MobileRobot2D]
image_size: 64
srl: {objectives: [autoencoder], state_dim: 200, epochs: 30, batch_size: 256, lr: 0.001}
dataset: {n_envs: 16, n_samples: 20000}
rl:
  algos: [ppo]
  inputs: [srl, ground_truth, pixels]
  seeds: 5
  total_steps: 1000000
  final_episodes: 100
  ppo:
    static: {num_envs: 32, num_steps: 16, num_epochs: 4, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, gamma: 0.99, vf_coef: 0.5, ent_coef: 0.01, clip_eps: 0.2}
metrics: {knn_k: 5, max_samples: 20000}
