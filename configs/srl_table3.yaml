kind: srl
experiment: srl_table3
description: >-
  Ren et al. 2021 Table 3 / Fig. 5 (network configuration): the autoencoder with the three
  conv configurations of §5.1 (embedded dimension 200), trained on 20,000 images of a random
  policy (80 / 20 split, 30 epochs, best validation loss kept), then PPO on the frozen states,
  on the ground truth and on the raw pixels, 5 seeds x 1e6 steps; GTC, GTC_mean, KNN-MSE and
  the mean reward of the last 100 episodes; PPO (Table 3, Fig. 5b) and DQN (Fig. 5a). PPO:
  Appendix A.3 (lr 2.5e-4, 4 epochs, clip 0.2, c1 0.5, c2 0.01, minibatches of 128) with
  32 envs x 16 steps per update. DQN: Appendix A.1 (lr 1e-4, batch 32, buffer 5e4, train
  frequency 4, learning starts 500, target update 500, exploration 10% to 0.02) with 8 envs and,
  as the toolbox, running observation normalisation of the states (not of the raw pixels).
table: network
values: [1, 2, 3]
tasks: [MobileRobot1D, MobileRobot2D]
image_size: 64
srl: {objectives: [autoencoder], state_dim: 200, epochs: 30, batch_size: 256, lr: 0.001}
dataset: {n_envs: 16, n_samples: 20000}
rl:
  algos: [ppo, dqn]
  inputs: [srl, ground_truth, pixels]
  seeds: 5
  total_steps: 1000000
  final_episodes: 100
  ppo:
    static: {num_envs: 32, num_steps: 16, num_epochs: 4, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, gamma: 0.99, vf_coef: 0.5, ent_coef: 0.01, clip_eps: 0.2}
  dqn:
    static: {num_envs: 8, buffer_size: 50000, batch_size: 32, train_freq: 4, learning_starts: 500,
             target_update_interval: 500, normalize_obs: auto}
    hparams: {lr: 0.0001, gamma: 0.99, exploration_fraction: 0.1, eps_end: 0.02}
metrics: {knn_k: 5, max_samples: 20000}
