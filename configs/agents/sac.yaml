# SAC hyperparameters in rl-zoo3's format (one block per env id). Units: steps.
wing_env/GustAlleviation-v1:
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: MlpPolicy
  normalize: true
  learning_rate: !!float 3e-4
  buffer_size: 100000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"
