# PPO on the hympc ids, in rl-zoo3's format (one source for `hympc-train bench` and
# `python -m rl_zoo3.train --algo ppo --env <id> --gym-packages hympc_env --conf-file <this file>`).
# How they were chosen: the settings that trained the shipped PPO agents
# (hympc_env/pretrained/*/ppo.zip: 2 envs, 512 steps per env and rollout, minibatches of 64,
# Adam 3e-4, gamma 0.99, two hidden layers of 64; SB3's defaults otherwise, rl-zoo3's
# "default" entry for the budget). Not tuned: tuning on training seeds comes with the
# leaderboard issue. n_timesteps is the budget of the protocol (SPEC section 11: 1M).
# The four levels' ids (SwingingGate{Agile,Unknown,Course,Windy}-v1) are trained on one native
# vector env of 64 (examples/levels_leaderboard.sh) with 128 steps per env and rollout
# (rollouts of 8192 steps, 122 updates in 1M steps; 512 would leave 30): the settings of the
# 1M-step PPO run on level 0's training seeds in docs/PERFORMANCE.md (20/20 passes), chosen
# before any level's evaluation seed was flown, not tuned on them.

# Ids not listed (your own registered variants): hympc-train bench uses this entry.
default:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"


SwingingGate-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGates-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateAgile-v1:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateUnknown-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateCourse-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateWindy-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 512
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateUnknown-v1: SwingingGateUnknown-v0's settings (the same gates and action space; issue 23 changed the world),
# on 64 envs of 128 steps per rollout (see the top)
SwingingGateUnknown-v1:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateWindy-v1: SwingingGateWindy-v0's settings (the same gates and action space; issue 23 changed the world),
# on 64 envs of 128 steps per rollout (see the top)
SwingingGateWindy-v1:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateCourse-v1: SwingingGateCourse-v0's settings (the same action space; issue 23 changed the world),
# on 64 envs of 128 steps per rollout (see the top)
SwingingGateCourse-v1:
  n_envs: 64
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  n_steps: 128
  batch_size: 64
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"
