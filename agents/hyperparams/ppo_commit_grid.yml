# Probe, then commit, on the 5 x 5 set-point grid: ppo_commit (agents/hyperparams/
# ppo_commit.yml) with the committed set-point one of 25 grid points
# (agents.policies.SetpointGridActions: speed 1500-3000 rpm x load 50-110 N m, 5 each,
# the grid the best constant and the AE rule are chosen from) instead of a continuous
# residual. Each unit runs 4 steps (100 h) at the best constant, 1875 rpm / 80 N m; the
# agent sees the mean of the observations after them and picks the grid point the unit
# holds for the rest of its life; the reward is the life's whole return (a contextual
# bandit with 25 arms). The speed nodes of the grid are nodes of the surrogate's table
# (envs.surrogate.SurrogateGrid), where its interpolation error is smallest. A fresh
# policy is uniform over the 25 points; ent_coef 0.01 keeps it from settling on an arm
# before the value of the others is known. Train with `bigend train --algo ppo_commit_grid`.
bigend/BearingWear-v1:
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  n_envs: 256
  env_wrapper:
    - agents.policies.ProbeThenCommit:
        speed_rpm: 1875.0
        load_nm: 80.0
        probe_steps: 4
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
