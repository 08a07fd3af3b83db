# SAC hyperparameters, in rl-zoo3's form (keyed by env id; see ppo.yml for the keys).
#
# Off-policy, so fewer env steps than PPO for the same learning, but each step costs a
# gradient update: on two CPU cores SAC runs at a few hundred steps per second, so its
# budget (n_timesteps) is a fifth of PPO's. gamma = 0.995 as for PPO (a ~200-step
# horizon sees the 1000 kWh failure penalty from the steps that cause it); norm_obs for
# the envelope features spanning many decades; norm_reward so that the -1000 kWh step
# does not dominate the critic's scale. ent_coef "auto" with the default target entropy
# (-2 for the 2-D action). The v1 block is the v0 block (a YAML alias) until v1 is tuned.
bigend/BearingWear-v0: &sac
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

bigend/BearingWear-v1: *sac
