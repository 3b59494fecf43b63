# PPO hyperparameters in rl-zoo3's format (one block per env id). Units: steps.
wing_env/GustAlleviation-v1:
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: true          # VecNormalize (observations and rewards), saved with checkpoints
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
