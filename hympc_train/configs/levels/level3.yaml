# Level 3, SwingingGateCourse-v1:
# a 5-gate course of four gate models in a fixed order (planar, axial, spring, sliding,
# planar; the fast ones somewhat slower) at random spacing and offsets, level 2's sensing
# noise, level 4's wind, full thrust: each gate's predictor watched that gate's model through
# the noise. (v0, still registered: every gate model drawn per gate, the spherical one
# included, untrained predictors every episode, wind 2 + 1.5 m/s^2, noise 0.1 m / 0.4 m/s.)
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateCourse-v1
env:
  gate_models: [planar, axial, spring, sliding]
  course_models_in_order: true
  gate_theta_min_rad: 0.3
  gate_sliding_amplitude_m: [0.8, 1.2]
  gate_sliding_frequency_hz: [0.5, 1.0]
  start_distance_m: [2.0, 6.0]
  gate_noise_position_m: 0.05
  gate_noise_velocity_mps: 0.2
  wind_mean_mps2: 1.5
  wind_gust_mps2: 1.0
  thrust_factor_range: null
  n_gates: 5
  gate_spring_per_s2: 35.0
  course_spacing_m: [5.0, 6.5]
  course_offset_y_m: 0.5
  course_offset_z_m: 0.3
run:
  name: level3
