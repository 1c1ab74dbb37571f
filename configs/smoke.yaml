# Tiny settings for tests and CI: the SPEC's physics and MPC with a small predictor.
seed: 0
env:
  predictor: mlp
  predictor_hidden: 32
  predictor_replay: 8
