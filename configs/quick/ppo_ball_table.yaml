experiment: ppo_ball_table
description: >-
  PPO on BallTable (Fetch arms) at 2 DOF with the fixed good PD collaborator (P=1.0, D=0.2,
  v=1.0); CPU-sized, with the ball-table PPO settings of configs/hrc_suite.yaml (observations and
  rewards normalised as Baselines' VecNormalize does; docs/guide/ppo.md).
env:
  name: BallTable
  static: {dof: 2, collaborator: pd, obs: own, robot: fetch}
  params: {P_lo: 1.0, P_hi: 1.0, D_lo: 0.2, D_hi: 0.2, v_lo: 1.0, v_hi: 1.0}
variants:
  - name: ppo
    algo: ppo
    static: {total_steps: 32768, num_envs: 16, num_steps: 128, num_epochs: 4, num_minibatches: 8,
             max_episodes: 2048, n_eval_episodes: 8, normalize_reward: true}
    hparams: {lr: 0.0003}
sweep: {seeds: 2}
run: {chunks: 2, final_window: 20}
