# Probe, then commit, on the 5 x 5 set-point grid, trained against the probe reading's
# fidelity error and with failures priced: ppo_commit_grid_noise
# (agents/hyperparams/ppo_commit_grid_noise.yml) with each training decision's reward
# lowered by failure_price_kwh where the unit's life ends in a failure
# (agents.policies.ProbeThenCommit), on top of the env's own failure_penalty_kwh
# (20,000 kWh): a failure costs 100,000 kWh in training, about a quarter of the best
# constant's IQM life energy (340,730 kWh on the held-out units). A risk-averse objective
# for a map that meets a model it was not trained on: the full simulator's probe reading
# differs from the surrogate's by 1.28 dB sd (the AE reading error below), and in the
# grid agents' full-fidelity checks every extra failure came from a reading that moved
# the unit to a harder grid point. The price was set once, before this agent was
# trained or evaluated, not tuned. Evaluation scores the env's own return and energy.
# Train with `bigend train --algo ppo_commit_grid_risk`.
bigend/BearingWear-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 256
  env_wrapper:
    - agents.policies.ProbeThenCommit:
        speed_rpm: 1875.0
        load_nm: 80.0
        probe_steps: 4
        ae_bias_db: -0.22
        ae_noise_db: 1.28
        failure_price_kwh: !!float 8e4
    - agents.policies.SetpointGridActions:
        n_speed: 5
        n_load: 5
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
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"
  n_steps: 4
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
