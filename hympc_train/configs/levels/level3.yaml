# Level 3, SwingingGateCourse-v1:
# a 5-gate course of four gate models in a fixed order (planar, axial, spring, sliding,
# planar; the fast ones slower) 6.5-8 m apart with random offsets, level 2's sensing noise,
# no wind, full thrust: each gate's predictor watched that gate's model through the noise.
# (v0, still registered: every gate model drawn per gate, the spherical one included,
# untrained predictors every episode, wind 2 + 1.5 m/s^2, noise 0.1 m / 0.4 m/s.)
# `level` starts the env from the registered preset (hympc_env/levels.py, where its numbers
# live); an `env` section here would hold only what a run changes on top of it.
# Budgets and networks are the paper's (configs/paper.yaml); runs are named after the level.
seed: 0
level: SwingingGateCourse-v1
run:
  name: level3
