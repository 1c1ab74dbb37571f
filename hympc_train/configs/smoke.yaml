# Tiny settings for tests and CI: every command finishes in well under a minute.
# The physics and the MPC are the SPEC's; the budgets, grids and networks are small.
seed: 0
env:
  predictor: mlp
  predictor_hidden: 32
  predictor_replay: 8
search:
  n_samples: 2
  tp_grid_step_s: 0.2
  max_iters: 2
  budget_samples: 40
  predictor_pretrain_s: 5.0
distill:
  hidden: 32
  max_epochs: 30
  patience: 5
  batch_size: 32
eval:
  episodes: 2
  tp_grid_step_s: 0.2
run:
  name: smoke
experiments:
  distances_m: [2.0, 4.0]
  thrust_factors: [0.7, 1.0]
  predictor_watch_s: [0.0, 2.0]
  predictor_eval_swings: 2
  predictor_swing_s: 2.0
bench:
  timesteps: 256
  n_envs: 2
  ppo_n_steps: 64
  ppo_batch_size: 64
  net_arch: [32, 32]
  off_policy_learning_starts: 64
  checkpoint_every: 128
