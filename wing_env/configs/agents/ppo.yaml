# PPO hyperparameters in rl-zoo3's format (one block per env id).
# Best of 7 Optuna TPE trials on scenario gust (trial 3, mean return -294.4690 over 10 tuning episodes).
# Every trial: docs/tuning/ppo-gust.json. Regenerate: python scripts/tune_agents.py --algo ppo --scenario gust --trials 7 --timesteps 60000 --episodes 10 --sampler-seed 0 --timeout-s 1500 --first '{"n_steps": 512, "batch_size": 256, "n_epochs": 10, "gamma": 0.99, "gae_lambda": 0.95, "learning_rate": 0.0003, "clip_range": 0.2, "width": 64, "log_std_init": -1.0}' --write-config
# Units: steps. Seeds: the tuning range of agents/registry.py only.
wing_env/GustAlleviation-v1:
  n_envs: 8
  n_timesteps: 60000.0
  policy: "MlpPolicy"
  normalize: true
  n_steps: 128
  batch_size: 128
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0009219772166898655
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[32, 32], log_std_init=-1.187)"
# v2 (the default env id): batched training in the massively parallel style (Isaac Gym /
# Brax PPO: many wings per step, short rollouts, large minibatches); issue 21. Trial 0 of the
# batched-space study docs/tuning/v2/ppo-gust.json (python scripts/tune_agents.py --algo ppo
# --scenario gust --trials 8 --timesteps 2000000 --episodes 10 --sampler-seed 0 --out
# docs/tuning/v2 --first <this block>). The study's best trial scored on one training seed;
# retrained from a second seed it fell far below LQG, while this block held, so this block is
# shipped (docs/tuning/v2/ppo-gust-second-seed.json). Its check over five seeds is
# docs/img/headline_ppo_gust.json (README).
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
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
