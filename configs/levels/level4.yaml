# Level 4, SwingingGateCourse-v0:
# a 5-gate course of every model, random spacing and offsets, wind, noise, cold predictor.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateCourse-v0
env:
  n_gates: 5
  gate_models: [planar, axial, spring, spherical, sliding]
  course_spacing_m: [3.5, 5.0]
  course_offset_y_m: 0.5
  course_offset_z_m: 0.3
  wind_mean_mps2: 2.0
  wind_gust_mps2: 1.0
  gate_noise_position_m: 0.03
  gate_noise_velocity_mps: 0.1
  cold_predictor: true
run:
  name: level4
