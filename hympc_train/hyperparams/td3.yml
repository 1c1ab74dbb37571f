# TD3 on the hympc ids, in rl-zoo3's format (read by `hympc-train bench --agent td3` and
# `python -m rl_zoo3.train --algo td3 --env <id> --gym-packages hympc_env --conf-file <this file>`).
# How they were chosen: SB3's defaults with bench's shared settings (Adam 3e-4, gamma 0.99,
# two hidden layers of 64), 1,000 random steps before learning and a 100,000-step replay
# buffer; not tuned.

# Ids not listed (your own registered variants): hympc-train bench uses this entry.
default:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"


SwingingGate-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGates-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateAgile-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateUnknown-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateCourse-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

SwingingGateWindy-v0:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateUnknown-v1: SwingingGateUnknown-v0's settings (the same gates and action space; issue 23 changed the world)
SwingingGateUnknown-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateWindy-v1: SwingingGateWindy-v0's settings (the same gates and action space; issue 23 changed the world)
SwingingGateWindy-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateCourse-v1: SwingingGateCourse-v0's settings (the same action space; issue 23 changed the world)
SwingingGateCourse-v1:
  n_envs: 2
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  learning_starts: 1000
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"
