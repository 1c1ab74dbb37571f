# Level 4, SwingingGateWindy-v1:
# level 2 with wind (a mean of up to 1.5 m/s^2 and 1.0 m/s^2 gusts), a weaker motor (thrust
# factor 0.9-1.0) and twice the sensing noise (the predictor watched through it). (v0, still
# registered: an untrained predictor every episode, wind 2 + 1.5 m/s^2, thrust 0.75-0.95.)
# `level` starts the env from the registered preset (hympc_env/levels.py, where its numbers
# live); an `env` section here would hold only what a run changes on top of it.
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateWindy-v1
run:
  name: level4
