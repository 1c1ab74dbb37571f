# Level 2, SwingingGateUnknown-v1:
# level 1 seen through noisy sensors (gate position 0.05 m, velocity 0.2 m/s): the predictor
# watched this level's gates through the same noise, and every gate state the predictor, the
# MPC and the agent get is noisy. (v0, still registered: the predictor started every episode
# untrained.)
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateUnknown-v1
env:
  gate_models: [spring, sliding]
  gate_theta_min_rad: 0.6
  gate_sliding_amplitude_m: [1.0, 1.5]
  gate_sliding_frequency_hz: [0.8, 1.5]
  start_distance_m: [2.0, 6.0]
  gate_noise_position_m: 0.05
  gate_noise_velocity_mps: 0.2
run:
  name: level2
