seed: 2
level: SwingingGateAgile-v1
env: {}
env_id: null
search:
  mu0: 0.5
  sigma0: 0.3
  n_samples: 5
  tp_grid_step_s: 0.02
  zeta: 3.0
  sigma_min: 0.01
  sigma_tol: 0.02
  max_iters: 5
  output: mean
  budget_samples: 3000
  predictor_pretrain_s: 60.0
  workers: 1
distill:
  hidden: 512
  layers: 3
  lr: 0.001
  batch_size: 256
  max_epochs: 300
  val_fraction: 0.2
  patience: 50
  weight_decay: 0.0
  inputs: full
  min_delta: 0.0
  tp_head: regression
  tp_bins: 51
  ensemble: 5
  recipe: paper
dagger:
  rounds: 3
  labels_per_round: 1000
  beta: 0.5
  expert: search
  expert_n_samples: 8
  expert_max_iters: 5
  label_searches: 1
  workers: 1
eval:
  episodes: 20
  seed: 100000
  tp_grid_step_s: 0.02
  constant_decision:
  - 0.0
  - 0.6
  workers: 1
  vector_envs: 0
experiments:
  policies_methods:
  - hympc-gaussian
  - hympc-nn
  - high-mpc
  - manual-mpc
  - standard-mpc
  distance_methods:
  - hympc-nn
  - high-mpc
  distances_m:
  - 1.0
  - 2.0
  - 3.0
  - 4.0
  - 5.0
  - 6.0
  thrust_methods:
  - hympc-nn
  thrust_factors:
  - 0.6
  - 0.7
  - 0.8
  - 0.9
  - 1.0
  multigate_methods:
  - hympc-nn
  multigate_gates: 3
  predictor_names:
  - mlp
  - oracle
  - constant_velocity
  predictor_watch_s:
  - 0.0
  - 2.0
  - 5.0
  - 10.0
  - 20.0
  - 40.0
  - 60.0
  - 120.0
  predictor_horizons_s:
  - 0.5
  - 1.0
  predictor_eval_swings: 10
  predictor_swing_s: 3.0
  video_fps: 25
  levels:
  - SwingingGateAgile-v1
  - SwingingGateUnknown-v1
  - SwingingGateCourse-v1
  - SwingingGateWindy-v1
  levels_methods:
  - random
  - best-constant
  - standard-mpc
  - planner
  - decider
  - privileged
  - hympc-gaussian
  - hympc-nn
  - ppo
  levels_train_episodes: 20
  levels_train_seed: 200000
  levels_gaussian_episodes: 20
  levels_gaussian_levels: null
  levels_artifacts: null
bench:
  timesteps: 50000
  n_envs: 16
  vec_env: native
  learning_rate: null
  net_arch: null
  gamma: null
  ppo_n_steps: null
  ppo_batch_size: null
  off_policy_learning_starts: null
  off_policy_buffer_size: null
  off_policy_gradient_steps: null
  checkpoint_every: 10000
  torch_threads: 1
  eval_freq: 0
  eval_episodes: 5
  eval_seed: 300000
run:
  root: runs
  name: ts0big-L1_s2
  progress: false
  backend: local
  ray_address: null
