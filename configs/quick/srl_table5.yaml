kind: srl
experiment: srl_table5_quick
description: >-
  A smoke run of the pipeline, not a result (at 16x16 the 1D task renders only a few distinct
  images). CPU-sized twin of configs/srl_table5.yaml (Table 5, sample quality): the 1D task, 16x16
  images, datasets of 1,500 images from a random policy and from PPO after one 512-step
  update (ppo_1e3), 3 SRL epochs (one compiled model for both), PPO for 4,096 steps, 2 seeds.
table: sample_quality
values: [random, ppo_1e3]
tasks: [MobileRobot1D]
image_size: 16
srl: {objectives: [autoencoder], conv_config: 1, state_dim: 20, epochs: 3, batch_size: 64}
dataset:
  n_envs: 6
  n_samples: 1500
  ppo:
    static: {num_envs: 4, num_steps: 128, num_epochs: 2, num_minibatches: 4, hidden: [64, 64]}
    hparams: {lr: 0.00025, ent_coef: 0.01}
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
