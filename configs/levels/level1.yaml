# Level 1, SwingingGateUnknown-v0:
# unknown gate: the predictor starts every episode untrained and the gate is seen with noise.
# `level` starts the env from the registered preset (hympc_env/levels.py); the env section
# repeats it for reading (tests/test_levels_experiment.py checks that both agree).
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateUnknown-v0
env: {cold_predictor: true, gate_noise_position_m: 0.05, gate_noise_velocity_mps: 0.2}
run:
  name: level1
