kind: hrc_suite
experiment: hrc_suite_quick
description: >-
  CPU-sized twin of configs/hrc_suite.yaml (Haslum 2019 §4.3, §5.1) on the bars-as-mocap model
  (the Fetch arms' MJX programs compile too slowly on a 2-core CPU for a 3-minute smoke run; the
  suite's code is the same for both, and the full config uses Fetch): regimes none, one, bad at
  2 DOF, 2 seeds, short PPO with the same normalisation as the full suite, policy snapshots every
  8 updates for the evaluation curves (2 standard starts), a 3 x 3 P x D grid with 1 trial per
  cell at v = 1.0. The grids at v = -1.5 and 1.5 are left out here (one more compiled program,
  about 45 s on this CPU); the suite's tests run them.
seeds: 2
dofs: [2]
regimes: [none, one, bad]
env: {robot: mocap}
ppo:
  static: {total_steps: 16384, num_envs: 16, num_steps: 64, num_epochs: 4, num_minibatches: 8,
           max_episodes: 1024, n_eval_episodes: 0, normalize_reward: true, snapshot_every: 8}
  hparams: {lr: 0.0003}
eval: {n_p: 3, n_d: 3, trials: 1, v: 1.0, seed: 0, v_extra: [], curve_starts: 2}
run: {chunks: 2, plots: true}
