# Probe, then commit, on the 5 x 5 set-point grid, trained against the probe reading's
# fidelity error: ppo_commit_grid (agents/hyperparams/ppo_commit_grid.yml) with each
# training unit's mean AE reading offset by a draw of Normal(ae_bias_db, ae_noise_db) dB
# (agents.policies.ProbeThenCommit; a generator keyed on the unit's reset seed, so the
# batched training env gives the same reading). The two numbers are the mean and the
# standard deviation of the full simulator's reading minus the surrogate's on the 100
# baseline-tuning units (experiments/rl_probe_fidelity.py,
# experiments/results/rl-commit-grid/probe_fidelity_tuning.json), not on the held-out
# units; tests/agents/test_commit.py checks they match that file. Evaluation reads the
# clean reading. Train with `bigend train --algo ppo_commit_grid_noise`.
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
