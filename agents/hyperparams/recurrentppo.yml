# RecurrentPPO (sb3-contrib, MlpLstmPolicy) hyperparameters, in rl-zoo3's form.
#
# The partially observed variant: the clearance is seen only through noisy envelope
# features, one record per step, so an LSTM (64 units, actor and critic) can integrate
# the knock indicator over the episode instead of reacting to one noisy record. The
# PPO settings are those of ppo.yml; batch_size counts transitions of whole rollouts of
# n_steps = 256 per env (sequences are kept in order by sb3-contrib).
#
# v0 (1 h steps, rewards 8-35 kWh a step, -1000 kWh at failure):
bigend/BearingWear-v0:
  n_timesteps: !!float 3e5
  policy: MlpLstmPolicy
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
  policy_kwargs: "dict(lstm_hidden_size=64, n_lstm_layers=1, enable_critic_lstm=True, net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.Tanh)"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5


# v1 (25 h steps, rewards 196-864 kWh a step, -20,000 kWh at failure, episodes up to
# 1000 steps): the settings of the v0 block, whose gamma and reward normalisation already
# fit that scale (see ppo.yml); a block of its own so that v1 can be tuned apart.
bigend/BearingWear-v1:
  n_timesteps: !!float 3e5
  policy: MlpLstmPolicy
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
  policy_kwargs: "dict(lstm_hidden_size=64, n_lstm_layers=1, enable_critic_lstm=True, net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.Tanh)"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5

