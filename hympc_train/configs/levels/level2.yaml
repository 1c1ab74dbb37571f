# Level 2, SwingingGateUnknown-v1:
# level 1 seen through noisy sensors (gate position 0.05 m, velocity 0.2 m/s): the predictor
# watched this level's gates through the same noise, and every gate state the predictor, the
# MPC and the agent get is noisy. (v0, still registered: the predictor started every episode
# untrained.)
# `level` starts the env from the registered preset (hympc_env/levels.py, where its numbers
# live); an `env` section here would hold only what a run changes on top of it.
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateUnknown-v1
run:
  name: level2
