# Level 4, SwingingGateWindy-v1:
# level 2 with wind (a mean of up to 1.5 m/s^2 and 1.0 m/s^2 gusts), a weaker motor (thrust
# factor 0.9-1.0) and twice the sensing noise (the predictor watched through it). (v0, still
# registered: an untrained predictor every episode, wind 2 + 1.5 m/s^2, thrust 0.75-0.95.)
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateWindy-v1
env:
  gate_models: [spring, sliding]
  gate_theta_min_rad: 0.6
  gate_sliding_amplitude_m: [1.0, 1.5]
  gate_sliding_frequency_hz: [0.8, 1.5]
  start_distance_m: [2.0, 6.0]
  wind_mean_mps2: 1.5
  wind_gust_mps2: 1.0
  thrust_factor_range: [0.9, 1.0]
  gate_noise_position_m: 0.1
  gate_noise_velocity_mps: 0.4
run:
  name: level4
