# Probe, then commit: PPO on one decision per unit (agents.policies.ProbeThenCommit).
# Each unit runs 4 steps (100 h) at the best constant, 1875 rpm / 80 N m (tuned on the
# training units, reset seeds 10000-10099: experiments/results/rl/tuning_best_constant.csv);
# the agent sees the mean of the observations after them (the 28 envelope features and,
# with obs_mode features+ae, the acoustic-emission reading) and picks the set-point the
# unit holds for the rest of its life; the reward is the episode's whole return. The
# structure of the tuned AE rule (agents.evaluation.baselines.AEBinnedSetpoint) with its
# map learned: a contextual bandit. The action is a residual of scale 1.0 around the
# best constant (the whole box in reach; a fresh policy's mean is the best constant).
# One timestep is one unit's life. log_std_init -0.5: exploration std 0.6 of the half
# range, for a bandit whose only exploration is this noise. gamma is moot (one-step
# episodes, terminated). Train with `bigend train --algo ppo_commit`.
bigend/BearingWear-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 256
  env_wrapper:
    - agents.policies.ProbeThenCommit:
        speed_rpm: 1875.0
        load_nm: 80.0
        probe_steps: 4
    - agents.policies.ResidualSetpointActions:
        speed_rpm: 1875.0
        load_nm: 80.0
        scale: 1.0
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
    clip_obs: 10.0
  env_kwargs:
    obs_mode: features+ae
    fidelity: surrogate
    action_type: continuous
    surrogate_grid: default
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh, log_std_init=-0.5)"
  n_steps: 4
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
