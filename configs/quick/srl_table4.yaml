kind: srl
experiment: srl_table4_quick
description: >-
  A smoke run of the pipeline, not a result (at 16x16 the 1D task renders only a few distinct
  images). CPU-sized twin of configs/srl_table4.yaml (Table 4, embedded dimension): the 1D task, 16x16
  images, dims 2 and 20, a 1,500-image random dataset, 3 SRL epochs with conv configuration 1,
  PPO for 4,096 steps with 2 seeds.
table: dimension
values: [2, 20]
tasks: [MobileRobot1D]
image_size: 16
srl: {objectives: [autoencoder], conv_config: 1, epochs: 3, batch_size: 64}
dataset: {n_envs: 6, n_samples: 1500}
rl:
  algos: [ppo]
  inputs: [srl]
  seeds: 2
  total_steps: 4096
  final_episodes: 5
  ppo:
    static: {num_envs: 8, num_steps: 64, num_epochs: 2, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, ent_coef: 0.01}
metrics: {knn_k: 5, max_samples: 1500}
plots: false
