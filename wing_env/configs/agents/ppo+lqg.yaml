# ppo+lqg: PPO learning a correction added to the LQG command (agents/learned/residual.py),
# in rl-zoo3's format (one block per env id) plus the residual's key:
#   action = clip(u_lqg + residual_scale * a_ppo, -1, 1)
# Not tuned: the batched recipe of issue 21 (256 envs, short rollouts, large minibatches),
# with a small initial log std (-2) so that the first policy stays close to LQG.
# Units: steps. Seeds: the tuning range of agents/registry.py only.
wing_env/GustAlleviation-v1:
  n_envs: 256
  n_timesteps: 2000000.0
  policy: "MlpPolicy"
  normalize: true
  n_steps: 64
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"
  residual_scale: 1.0
wing_env/GustAlleviation-v2:
  n_envs: 256
  n_timesteps: 2000000.0
  policy: "MlpPolicy"
  normalize: true
  n_steps: 64
  batch_size: 4096
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.0)"
  residual_scale: 1.0
