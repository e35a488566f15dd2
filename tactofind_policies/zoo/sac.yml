# RL Zoo (rl_zoo3) hyperparameters: SAC on every TactoFind task in joint control
# (Box(-1, 1) setpoint deltas). Those of tactofind bench rl (tactofind_policies.rl.harness).
#   python -m rl_zoo3.train --algo sac --env TactoFind/Grasp-v1 \
#     --gym-packages tactofind_envs --conf-file tactofind_policies/zoo/sac.yml

TactoFind/Localize-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 1e6
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.98
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control: joint

TactoFind/Identify-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 1e6
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.98
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control: joint

TactoFind/Grasp-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 1e6
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.98
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control: joint

TactoFind/Retrieve-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 1e6
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.98
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control: joint
