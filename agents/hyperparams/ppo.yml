# PPO hyperparameters, in rl-zoo3's form (one file per algorithm, keyed by env id).
#
# Keys other than n_timesteps, policy, n_envs, normalize and env_kwargs are keyword
# arguments of stable_baselines3.PPO. policy_kwargs is a mapping or rl-zoo3's string
# "dict(...)" (nn.Tanh / nn.ReLU allowed); learning_rate may be "lin_<value>".
# env_kwargs go to gymnasium.make, so max_episode_steps is accepted there too.
#
# Episodes last up to 1000 one-hour steps (TimeLimit); a harsh unit fails in tens to a
# few hundred steps, so gamma = 0.995 (a horizon of about 200 steps) sees the 1000 kWh
# failure penalty from the steps that cause it. Rewards are 8-35 kWh a step and -1000
# at failure: norm_reward rescales them; the 28 envelope features span many decades
# (squared-envelope peaks to 1e12): norm_obs with clip_obs 10.
#
# The v1 block is the v0 block (a YAML alias) until v1 is tuned.
bigend/BearingWear-v0: &ppo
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
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5

bigend/BearingWear-v1: *ppo
