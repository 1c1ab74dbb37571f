# Level 2, SwingingGateAgile-v0:
# gates too fast to follow (spring pendulum, driven slide) and a weaker motor.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateAgile-v0
env:
  gate_models: [spring, sliding]
  gate_sliding_frequency_hz: [0.8, 1.4]
  thrust_factor_range: [0.75, 1.0]
run:
  name: level2
