# A2C hyperparameters, in rl-zoo3's form (keyed by env id; see ppo.yml for the keys).
#
# Synchronous advantage actor-critic on 8 envs with 16-step rollouts (128 transitions
# per update), RMSprop at a linearly decaying 7e-4 (SB3's and rl-zoo3's defaults for
# continuous control), gamma = 0.995 and GAE 0.95 as for PPO, normalised observations
# and rewards for the same reasons.
#
# v0 (1 h steps, rewards 8-35 kWh a step, -1000 kWh at failure):
bigend/BearingWear-v0:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
  n_steps: 16
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_7e-4
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5


# v1 (25 h steps, rewards 196-864 kWh a step, -20,000 kWh at failure, episodes up to
# 1000 steps): the settings of the v0 block, whose gamma and reward normalisation already
# fit that scale (see ppo.yml); a block of its own so that v1 can be tuned apart.
bigend/BearingWear-v1:
  n_timesteps: !!float 5e5
  policy: MlpPolicy
  n_envs: 8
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
  n_steps: 16
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_7e-4
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5

