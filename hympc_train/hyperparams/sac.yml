# SAC on the hympc ids, in rl-zoo3's format (read by `hympc-train bench --agent sac` and
# `python -m rl_zoo3.train --algo sac --env <id> --gym-packages hympc_env --conf-file <this file>`).
# How they were chosen: SB3's defaults with bench's shared settings (Adam 3e-4, gamma 0.99,
# two hidden layers of 64), 1,000 random steps before learning and a 100,000-step replay
# buffer; not tuned.
# The four levels' ids (SwingingGate{Agile,Unknown,Course,Windy}-v1) are trained on one native
# vector env of 64 (examples/levels_leaderboard.sh) with 16 gradient steps per step of the
# vector env (one update of 256 samples per 4 transitions) and a budget of 500k steps (125k
# updates): SAC's updates cost about 4.5 times PPO's per env step here
# (benchmarks/sb3_update_cost.py), so 500k steps take about the wall time of a 1M-step PPO run
# (SPEC section 11: the off-policy agent's budget is what its updates allow in that time;
# docs/BENCHMARK.md gives the measured wall times). Not tuned.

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
  n_envs: 64
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_starts: 1000
  gradient_steps: 16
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

# SwingingGateUnknown-v1: SwingingGateUnknown-v0's settings (the same gates and action space; issue 23 changed the world),
# on 64 envs with 16 gradient steps per vector step and 500k steps (see the top)
SwingingGateUnknown-v1:
  n_envs: 64
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_starts: 1000
  gradient_steps: 16
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateWindy-v1: SwingingGateWindy-v0's settings (the same gates and action space; issue 23 changed the world),
# on 64 envs with 16 gradient steps per vector step and 500k steps (see the top)
SwingingGateWindy-v1:
  n_envs: 64
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_starts: 1000
  gradient_steps: 16
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"

# SwingingGateCourse-v1: SwingingGateCourse-v0's settings (the same action space; issue 23 changed the world),
# on 64 envs with 16 gradient steps per vector step and 500k steps (see the top)
SwingingGateCourse-v1:
  n_envs: 64
  n_timesteps: !!float 5e5
  policy: 'MlpPolicy'
  learning_starts: 1000
  gradient_steps: 16
  buffer_size: 100000
  learning_rate: !!float 3e-4
  gamma: 0.99
  normalize: false
  policy_kwargs: "dict(net_arch=[64, 64])"
