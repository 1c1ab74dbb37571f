# Level 1, SwingingGateAgile-v1:
# gates too fast to follow (a spring pendulum at 1.4 Hz, a driven slide) and short starts.
# `level` starts the env from the registered preset (hympc_env/levels.py, where its numbers
# live); an `env` section here would hold only what a run changes on top of it.
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateAgile-v1
run:
  name: level1
