# Probe, then commit, on the 5 x 5 set-point grid, seeing only the AE rule's bin of the
# probe reading: ppo_commit_grid (agents/hyperparams/ppo_commit_grid.yml) with the
# decision's observation the one-hot of the bin that the unit's mean AE reading falls in
# (agents.policies.ProbeThenCommit, ae_bins_db) instead of the whole mean observation.
# The edges are the AE rule's (experiments/results/rl-commit-grid/baselines.json,
# ae_binned.edges_db: quantiles of the 100 baseline-tuning units' readings, their number
# chosen by cross-validation on those units; not the held-out units); tests/agents/
# test_commit.py checks they match that file. The agent learns each bin's grid point from
# its training lives where the rule tabulates it from 100 units. The grid agents'
# full-fidelity checks put most of their loss in unit-runs whose reading moved them to
# another grid point, while the rule, whose decision changes only where a reading crosses
# an edge, kept nearly all of its gain (docs/evaluation.md): this agent asks whether the learned map keeps the rule's robustness
# once it reads what the rule reads. The observation is a one-hot, so it is not
# normalised. Train with `bigend train --algo ppo_commit_binned`.
bigend/BearingWear-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 256
  env_wrapper:
    - agents.policies.ProbeThenCommit:
        speed_rpm: 1875.0
        load_nm: 80.0
        probe_steps: 4
        ae_bins_db: [1.5851938724517822, 11.834237051010133, 19.9949010848999, 29.290357303619388]
    - agents.policies.SetpointGridActions:
        n_speed: 5
        n_load: 5
  normalize:
    norm_obs: false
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
