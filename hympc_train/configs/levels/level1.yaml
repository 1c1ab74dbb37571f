# Level 1, SwingingGateAgile-v1:
# gates too fast to follow (a spring pendulum at 1.4 Hz, a driven slide) and short starts.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateAgile-v1
env:
  gate_models: [spring, sliding]
  gate_theta_min_rad: 0.6
  gate_sliding_amplitude_m: [1.0, 1.5]
  gate_sliding_frequency_hz: [0.8, 1.5]
  start_distance_m: [2.0, 6.0]
run:
  name: level1
