kind: hrc_suite
experiment: hrc_suite_250k
description: >-
  CPU-sized stand-in for configs/hrc_suite.yaml while no GPU is lent (about 75 min on two
  cores; the full suite would take about 6 h there): Haslum 2019 §4.3 and §5.1 with 250k PPO
  env steps per learner instead of 1M (122 updates) and 5 trials per grid cell instead of 10
  (the same 5 starts in every cell); 5 seeds, regimes none/one/good/all/bad at 2-6 DOF plus
  robot_robot and more_info at 5 DOF, the 10 x 10 P x D grid at v = 1.0 rad/s.
  Run: scripts/cpu/hrc_suite_split.sh configs/hrc_suite_250k.yaml DIR
seeds: 5
dofs: [2, 3, 4, 5, 6]
regimes: [none, one, good, all, bad, robot_robot, more_info]
# the model and evaluation its CPU results were made with (docs/results/hrc_cpu_250k.md)
env: {robot: mocap}
ppo:
  # baselines ppo2 MuJoCo settings (§4.2.4): 2,048-step batch, 32 minibatches of 64,
  # 10 epochs, lr 3e-4 annealed. The batch is 64 envs x 32 steps rather than 1 x 2,048 so
  # one GPU steps 25 learners x 64 envs per DOF in parallel; 488 updates per learner.
  static: {total_steps: 250000, num_envs: 64, num_steps: 32, num_epochs: 10, num_minibatches: 32,
           hidden: [64, 64, 64], max_episodes: 20000, n_eval_episodes: 0}
  hparams: {lr: 0.0003, gamma: 0.99, gae_lambda: 0.95, clip_eps: 0.2, ent_coef: 0.0, vf_coef: 0.5,
            max_grad_norm: 0.5}
eval: {n_p: 10, n_d: 10, trials: 5, v: 1.0, seed: 0, v_extra: []}
run: {chunks: 8, plots: true}
