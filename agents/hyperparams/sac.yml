# SAC hyperparameters, in rl-zoo3's form (keyed by env id; see ppo.yml for the keys).
#
# Off-policy, so fewer env steps than PPO for the same learning, but each step costs a
# gradient update: on two CPU cores SAC runs at a few hundred steps per second, so its
# budget (n_timesteps) is a fifth of PPO's. gamma = 0.995 as for PPO (a ~200-step
# horizon sees the failure penalty from the steps that cause it); norm_obs for
# the envelope features spanning many decades; norm_reward so that the failure step (-1000 kWh on v0,
# -20,000 on v1) does not dominate the critic's scale. ent_coef "auto" with the default target entropy
# (-2 for the 2-D action).
#
# v0 (1 h steps, rewards 8-35 kWh a step, -1000 kWh at failure):
bigend/BearingWear-v0:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.995
    clip_obs: 10.0
  env_kwargs:
    obs_mode: features
    fidelity: surrogate
    action_type: continuous
    surrogate_grid: default
  policy_kwargs: "dict(net_arch=[64, 64])"
  learning_rate: !!float 3e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto


# v1 (25 h steps, rewards 196-864 kWh a step, -20,000 kWh at failure, episodes up to
# 1000 steps): the settings of the v0 block, whose gamma and reward normalisation already
# fit that scale (see ppo.yml); a block of its own so that v1 can be tuned apart.
bigend/BearingWear-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 4
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.995
    clip_obs: 10.0
  env_kwargs:
    obs_mode: features
    fidelity: surrogate
    action_type: continuous
    surrogate_grid: default
  policy_kwargs: "dict(net_arch=[64, 64])"
  learning_rate: !!float 3e-4
  buffer_size: 200000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto

