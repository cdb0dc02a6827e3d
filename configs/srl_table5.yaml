kind: srl
experiment: srl_table5
description: >-
  Ren et al. 2021 Table 5 / Fig. 9 (sample quality): five datasets of 10,000 images each, from
  a random policy and from a PPO policy (trained on the ground-truth state, actions sampled)
  after 1e3, 1e4, 1e5 and 1e6 steps; the autoencoder (configuration 2, dimension 200) on each,
  then PPO on the frozen states, 5 seeds x 1e6 steps (settings as in srl_table3.yaml).
table: sample_quality
values: [random, ppo_1e3, ppo_1e4, ppo_1e5, ppo_1e6]
tasks: [MobileRobot1D, MobileRobot2D]
image_size: 64
srl: {objectives: [autoencoder], conv_config: 2, state_dim: 200, epochs: 30, batch_size: 256, lr: 0.001}
dataset:
  n_envs: 16
  n_samples: 10000
  ppo:
    static: {num_envs: 4, num_steps: 128, num_epochs: 4, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, gamma: 0.99, vf_coef: 0.5, ent_coef: 0.01, clip_eps: 0.2}
rl:
  algos: [ppo]
  inputs: [srl]
  seeds: 5
  total_steps: 1000000
  final_episodes: 100
  ppo:
    static: {num_envs: 32, num_steps: 16, num_epochs: 4, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, gamma: 0.99, vf_coef: 0.5, ent_coef: 0.01, clip_eps: 0.2}
metrics: {knn_k: 5, max_samples: 10000}
