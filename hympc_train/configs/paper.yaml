# The paper's single-gate setting (SPEC sections 2-6). Every key of `env` is a field of
# hympc_env.EnvConfig and a keyword of gym.make("SwingingGate-v0", ...); units in the names.
# tests/test_config.py checks that this file equals the EnvConfig defaults.
seed: 0
env:
  dt_s: 0.02
  gravity_mps2: 9.81
  sim_substeps: 4
  thrust_min_mps2: 2.0
  thrust_max_mps2: 20.0
  body_rate_max_radps: 6.0
  thrust_factor: 1.0
  arm_length_m: 0.3
  n_gates: 1
  gate_pivot_m: [2.0, 0.0, 3.0]
  gate_spacing_m: 4.0
  gate_arm_length_m: 2.0
  gate_damping_per_s: 0.05
  gate_width_m: 1.0
  gate_height_m: 0.8
  gate_theta_max_rad: 0.7853981633974483     # pi / 4
  gate_theta_dot_max_radps: 0.15707963267948966  # pi / 20
  drone_start_m: [-5.0, 0.0, 1.5]
  target_behind_gate_m: 2.0
  success_radius_m: 0.4
  box_z_min_m: 0.0
  box_z_max_m: 8.0
  box_y_abs_max_m: 5.0
  box_behind_start_m: 10.0
  box_past_last_gate_m: 6.0
  terminate_on_miss: false
  horizon_steps: 50
  q_input: [0.1, 0.1, 0.1, 0.1]
  q_follow: [0, 100, 100, 0, 10, 10, 10, 10, 10, 10]
  q_pass: [0, 100, 100, 0, 10, 10, 10, 10, 10, 10]
  q_target: [100, 100, 100, 10, 10, 10, 10, 10, 10, 10]
  temporal_spread_per_s2: 10.0
  follow_time_s: null
  cost_mode: hybrid
  mpc_solver: ilqr
  mpc_tol: 1.0e-5
  mpc_plan_max_iter: 30
  mpc_threads: null
  step_threads: 1
  mpc_plan_chains: 2
  mpc_plan_tol: 1.0e-5
  mpc_warm_starts: 3
  mpc_objective_scale: 0.001
  mpc_max_iter: 100
  predictor: mlp
  prediction_horizon_s: 1.0
  predictor_hidden: 256
  predictor_lr: 0.001
  predictor_updates_per_step: 1
  predictor_replay: 32
  predictor_warmup_s: 0.0
  predictor_seed: 0
  predictor_rollout: exact
  predictor_path: null
  reward_spread_per_s2: 10.0
  reward_success_radius_m: 0.3
  reward_failure_penalty: 99999.0
  pass_bonus: 10.0
  miss_penalty: 5.0
  crash_penalty: 10.0
  time_cost_per_step: 0.01
search:                       # Algorithm 1 at every step, Algorithm 2's collection
  mu0: 0.5
  sigma0: 0.3
  n_samples: 5
  tp_grid_step_s: 0.02        # 51 t_p candidates over T_p = 1 s
  zeta: 3.0
  sigma_min: 0.01
  sigma_tol: 0.02
  max_iters: 5
  output: mean
  budget_samples: 3000        # the paper's budget
  predictor_pretrain_s: 60.0
  workers: 1
distill:                      # MLP_theta, MLP_rho: 2 x 256 ELU, MSE, Adam
  hidden: 256
  layers: 2
  lr: 0.001
  batch_size: 256
  max_epochs: 300
  val_fraction: 0.2
  patience: 25
  weight_decay: 0.0
  inputs: relative
eval:
  episodes: 20
  seed: 100000
  tp_grid_step_s: 0.02
  workers: 1
experiments:                  # hympc-train eval --experiment NAME (SPEC section 9)
  policies_methods: [hympc-gaussian, hympc-nn, high-mpc, manual-mpc, standard-mpc]
  distance_methods: [hympc-nn, high-mpc]
  distances_m: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
  thrust_methods: [hympc-nn]
  thrust_factors: [0.6, 0.7, 0.8, 0.9, 1.0]
  multigate_methods: [hympc-nn]
  multigate_gates: 3
  predictor_names: [mlp, oracle, constant_velocity]
  predictor_watch_s: [0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 60.0, 120.0]
  predictor_horizons_s: [0.5, 1.0]
  predictor_eval_swings: 10
  predictor_swing_s: 3.0
  video_fps: 25
run:
  root: runs
  name: paper
  progress: true
