# SAC hyperparameters in rl-zoo3's format (one block per env id).
# Best of 5 Optuna TPE trials on scenario gust (trial 1, mean return -242.7247 over 10 tuning episodes).
# Every trial: docs/tuning/sac-gust.json. Regenerate: python scripts/tune_agents.py --algo sac --scenario gust --trials 5 --timesteps 25000 --episodes 10 --sampler-seed 0 --timeout-s 1500 --first '{"learning_starts": 500, "batch_size": 256, "gamma": 0.99, "tau": 0.005, "learning_rate": 0.0003, "width": 64}' --write-config
# Units: steps. Seeds: the tuning range of agents/registry.py only.
wing_env/GustAlleviation-v1:
  n_envs: 8
  n_timesteps: 25000.0
  policy: "MlpPolicy"
  normalize: true
  buffer_size: 100000
  learning_starts: 2000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  learning_rate: 0.0014773176334293555
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"
# v2 (the default env id): a FastTD3-style recipe (Seo et al. 2025; issue 21), not Optuna-tuned:
# 256 wings per step, 4 gradient steps per step of the 256 (1 update per 64 env steps), batch
# 512, [128, 128], lr 3e-4, 1M env steps (a few minutes on one core). Sized by the cost of one
# update: python scripts/bench_offpolicy.py --algos sac --choices 256:512:128x2:4 (other sizes:
# its default --choices). Checked: wing-env train --algo sac --scenario gust, then wing-env
# evaluate --controller sac,lqg --model runs/sac-gust --episodes 30 --seed 2000000.
# retune: python scripts/tune_agents.py --algo sac ... --write-config (keeps the v1 block).
wing_env/GustAlleviation-v2:
  n_envs: 256
  n_timesteps: 1000000.0
  policy: "MlpPolicy"
  normalize: true
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 512
  gamma: 0.99
  tau: 0.005
  learning_rate: 0.0003
  train_freq: 1
  gradient_steps: 4
  policy_kwargs: "dict(net_arch=[128, 128])"
