kind: srl
experiment: srl_table4
description: >-
  Ren et al. 2021 Table 4 / Figs. 7-8 (embedded dimension): the autoencoder (conv
  configuration 2) at embedded dimensions 1 ... 1000, trained on 20,000 random-policy images,
  then PPO on the frozen states, 5 seeds x 1e6 steps (settings as in srl_table3.yaml).
table: dimension
values: [1, 2, 3, 4, 10, 20, 50, 100, 200, 1000]
tasks: [MobileRobot1D, MobileRobot2D]
image_size: 64
srl: {objectives: [autoencoder], conv_config: 2, epochs: 30, batch_size: 256, lr: 0.001}
dataset: {n_envs: 16, n_samples: 20000}
rl:
  algos: [ppo]
  inputs: [srl]
  seeds: 5
  total_steps: 1000000
  final_episodes: 100
  ppo:
    static: {num_envs: 32, num_steps: 16, num_epochs: 4, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, gamma: 0.99, vf_coef: 0.5, ent_coef: 0.01, clip_eps: 0.2}
metrics: {knn_k: 5, max_samples: 20000}
