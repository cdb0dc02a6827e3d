kind: hrc_suite
experiment: hrc_suite
description: >-
  Haslum 2019 §4.3 and §5.1 in one command, on the Fetch-arm ball table: PPO for 1M env steps
  per learner, 5 seeds, regimes none/one/good/all/bad at 2-6 DOF plus robot_robot and both
  readings of §4.3.4 (more_info: the Fig. 5.17 caption's good ranges; more_info_text: the text's
  P = 1, D = 0.2) at 5 DOF (7 static groups, each training all its regimes x seeds in one
  vmapped program, 16 checkpointed chunks); every learner's policy kept every 61 updates
  (9 points) and evaluated with its training partner from 10 standard starts (Figs. 5.2, 5.4);
  then every final policy with the PD collaborator over the 10 x 10 P x D grid at v = 1.0 rad/s,
  10 trials per cell from the same 10 starts, and, for the regimes trained over v in
  [-1.5, 1.5], the grid at v = -1.5 and 1.5 too (each evaluation one batched program over the
  group's learners, saved as it ends). On one GPU: scripts/gpu/hrc_suite.sh (the groups as
  processes side by side).
seeds: 5
dofs: [2, 3, 4, 5, 6]
regimes: [none, one, good, all, bad, robot_robot, more_info_text, more_info]
env: {robot: fetch}
ppo:
  # baselines ppo2 MuJoCo settings (§4.2.4; docs/guide/ppo.md lists every difference): a
  # 2,048-step batch in 32 minibatches of 64, 10 epochs, lr 3e-4 annealed linearly, observations
  # and rewards normalised as VecNormalize does. The batch is 64 envs x 32 steps rather than
  # 1 x 2,048 so one GPU steps 25 learners x 64 envs per group in parallel; 488 updates per learner.
  static: {total_steps: 1000000, num_envs: 64, num_steps: 32, num_epochs: 10, num_minibatches: 32,
           hidden: [64, 64, 64], max_episodes: 20000, n_eval_episodes: 0, normalize_obs: true,
           normalize_reward: true, snapshot_every: 61}
  hparams: {lr: 0.0003, gamma: 0.99, gae_lambda: 0.95, clip_eps: 0.2, ent_coef: 0.0, vf_coef: 0.5,
            max_grad_norm: 0.5}
eval: {n_p: 10, n_d: 10, trials: 10, v: 1.0, seed: 0, v_extra: [-1.5, 1.5], v_extra_trials: 10,
       curve_starts: 10, curve_seed: 0}
run: {chunks: 16, plots: true}
