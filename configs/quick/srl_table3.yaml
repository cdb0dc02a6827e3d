kind: srl
experiment: srl_table3_quick
description: >-
  A smoke run of the pipeline, not a result (at 16x16 the 1D task renders only a few distinct
  images). CPU-sized twin of configs/srl_table3.yaml (Table 3, network configuration): the 1D task,
  16x16 images, conv configurations 1 and 2, a 1,500-image random dataset, 3 SRL epochs,
  PPO for 4,096 steps with 2 seeds on the learned states and the ground truth.
table: network
values: [1, 2]
tasks: [MobileRobot1D]
image_size: 16
srl: {objectives: [autoencoder], state_dim: 20, epochs: 3, batch_size: 64}
dataset: {n_envs: 6, n_samples: 1500}
rl:
  algos: [ppo]
  inputs: [srl, ground_truth]
  seeds: 2
  total_steps: 4096
  final_episodes: 5
  ppo:
    static: {num_envs: 8, num_steps: 64, num_epochs: 2, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, ent_coef: 0.01}
metrics: {knn_k: 5, max_samples: 1500}
plots: false
