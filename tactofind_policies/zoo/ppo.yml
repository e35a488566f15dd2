# RL Zoo (rl_zoo3) hyperparameters: PPO on every TactoFind task in primitive control
# (Discrete macro actions; invalid ones are cheap no-ops). Those of tactofind bench rl
# (tactofind_policies.rl.harness). Train with, e.g.:
#   python -m rl_zoo3.train --algo ppo --env TactoFind/Localize-v1 \
#     --gym-packages tactofind_envs --conf-file tactofind_policies/zoo/ppo.yml

TactoFind/Localize-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 2e5
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
  env_kwargs:
    control: primitive

TactoFind/Identify-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 2e5
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
  env_kwargs:
    control: primitive

TactoFind/Grasp-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 2e5
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
  env_kwargs:
    control: primitive

TactoFind/Retrieve-v1:
  policy: MultiInputPolicy
  n_timesteps: !!float 2e5
  n_envs: 4
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: !!float 3e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.01
  env_kwargs:
    control: primitive
