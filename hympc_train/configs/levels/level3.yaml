# Level 3, SwingingGateCourse-v0:
# a 5-gate course of every gate model (planar, axial, spring, spherical, sliding; the fast
# ones somewhat slower, the spherical one tilted less) at random spacing and offsets, with
# level 2's untrained predictor, level 4's wind and noise, full thrust.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateCourse-v0
env:
  gate_models: [planar, axial, spring, spherical, sliding]
  gate_theta_min_rad: 0.3
  gate_sliding_amplitude_m: [0.8, 1.2]
  gate_sliding_frequency_hz: [0.5, 1.0]
  start_distance_m: [2.0, 6.0]
  cold_predictor: true
  gate_noise_position_m: 0.1
  gate_noise_velocity_mps: 0.4
  wind_mean_mps2: 2.0
  wind_gust_mps2: 1.5
  thrust_factor_range: null
  n_gates: 5
  gate_spring_per_s2: 35.0
  gate_spherical_tilt_max_rad: 0.4
  course_spacing_m: [5.0, 6.5]
  course_offset_y_m: 0.5
  course_offset_z_m: 0.3
run:
  name: level3
