# Level 3, SwingingGateWindy-v0:
# gates that come, go and tilt (axial, spherical), short starts, wind.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateWindy-v0
env:
  gate_models: [axial, spherical]
  start_distance_m: [2.0, 4.0]
  wind_mean_mps2: 3.0
  wind_gust_mps2: 2.0
run:
  name: level3
