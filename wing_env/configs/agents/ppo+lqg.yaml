# ppo+lqg: PPO learning a correction added to the LQG command (agents/learned/residual.py),
# in rl-zoo3's format (one block per env id) plus the residual's key:
#   action = clip(u_lqg + residual_scale * a_ppo, -1, 1)
# The v1 block is not tuned: the batched recipe of issue 21 (256 envs, short rollouts, large
# minibatches), with a small initial log std (-2) so that the first policy stays close to LQG.
# The v2 block below is that recipe as trial 0 of its batched-space study.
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
# PPO+LQG hyperparameters in rl-zoo3's format (one block per env id).
# Best of 6 Optuna TPE trials on scenario saturated (trial 0, mean return -130.2157 over 10 tuning episodes).
# Every trial: docs/tuning/v2/ppo+lqg-saturated.json. Regenerate: python scripts/tune_agents.py --algo ppo+lqg --scenario saturated --trials 6 --timesteps 1000000 --episodes 10 --sampler-seed 0 --first '{"n_envs": 256, "n_steps": 64, "batch_size": 4096, "n_epochs": 5, "gamma": 0.99, "gae_lambda": 0.95, "learning_rate": 0.0003, "clip_range": 0.2, "width": 64, "log_std_init": -2.0, "residual_scale": 1.0}' --out docs/tuning/v2 --write-config
# Units: steps. Seeds: the tuning range of agents/registry.py only.
wing_env/GustAlleviation-v2:
  n_envs: 256
  n_timesteps: 1000000.0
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
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-2.000)"
  residual_scale: 1.0
