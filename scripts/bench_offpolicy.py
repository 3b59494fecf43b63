"""Off-policy training cost: ms per gradient update and env steps/s of SAC/TD3 recipes.

    python scripts/bench_offpolicy.py [--algos sac,td3] [--steps 20000]
        [--choices 256:256:256x2:8 128:512:128x2:4 ...] [--updates 200]

A choice is ``n_envs:batch_size:net:gradient_steps[:train_freq]``, ``net`` as ``WxD`` (D hidden
layers of width W, actor and critics alike). Every other hyperparameter is the v2 block of
``configs/agents/<algo>.yaml`` (learning rate, gamma, tau, action noise; ``tqc``: sb3-contrib's
TQC, a trial, on SAC's block with TQC's defaults: 2 critics of 25 quantiles, 2 dropped). Each
choice trains on the batched wing env (the ``gust`` scenario through
:func:`agents.learned.vec_adapter.make_sb3_vec_env`, ``VecMonitor`` and ``VecNormalize``, as
``wing-env train`` does) on one torch thread and one BLAS thread, and prints:

- ``update [ms]``: one gradient step (``model.train``: critic and actor update, target update)
  on a filled replay buffer, timed over ``--updates`` steps;
- ``steps/s``: env steps per second of ``model.learn`` over ``--steps`` env steps after the
  warm-up (collection, replay and gradient steps; no evaluation or checkpoints);
- ``upd/step``: gradient steps per env step, ``gradient_steps / (n_envs * train_freq)``;
- ``upd share``: the fraction of the ``learn`` time spent in gradient steps (from the two);
- ``1M [min]``: the minutes 1M env steps take at that rate (plus evaluations in a real run).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np
import torch
from threadpoolctl import threadpool_limits

DEFAULT_CHOICES = (
    "256:4096:256x2:2",  # issue 21's trial: ~100 ms per update
    "256:1024:256x2:8",
    "256:256:256x2:8",
    "128:256:256x2:4",
    "128:256:128x2:4",
    "128:512:128x2:4",
    "64:256:128x2:2",
    "64:256:64x2:2",
)


@dataclass(frozen=True)
class Choice:
    """One recipe: envs, minibatch, hidden layers, gradient steps per train, train frequency."""

    n_envs: int
    batch_size: int
    net_arch: tuple[int, ...]
    gradient_steps: int
    train_freq: int = 1

    @classmethod
    def parse(cls, text: str) -> Choice:
        """``n_envs:batch:WxD:gradient_steps[:train_freq]``."""
        parts = text.split(":")
        width, depth = (int(v) for v in parts[2].lower().split("x"))
        freq = int(parts[4]) if len(parts) > 4 else 1
        return cls(int(parts[0]), int(parts[1]), (width,) * depth, int(parts[3]), freq)

    @property
    def ratio(self) -> float:
        """Gradient steps per env step [-]."""
        return self.gradient_steps / (self.n_envs * self.train_freq)


def _model(algo: str, choice: Choice, warmup: int):
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.learned.hyperparams import load_hyperparameters
    from agents.learned.vec_adapter import make_sb3_vec_env
    from agents.registry import algo_class

    if algo == "tqc":  # sb3-contrib's TQC on SAC's block: a trial, not a registered algorithm
        from sb3_contrib import TQC as cls

        hp = load_hyperparameters("sac")
    else:
        cls = algo_class(algo)
        hp = load_hyperparameters(algo)
    for key in ("n_envs", "n_timesteps", "normalize", "policy", "frame_stack"):
        hp.pop(key, None)
    noise = hp.pop("noise_type", None)
    std = float(hp.pop("noise_std", 0.1))
    if noise is not None:
        hp["action_noise"] = NormalActionNoise(np.zeros(1), std * np.ones(1))
    kwargs = dict(hp.get("policy_kwargs") or {})
    kwargs["net_arch"] = list(choice.net_arch)
    hp.update(
        policy_kwargs=kwargs,
        batch_size=choice.batch_size,
        gradient_steps=choice.gradient_steps,
        train_freq=choice.train_freq,
        learning_starts=warmup,
    )
    venv = VecMonitor(make_sb3_vec_env(choice.n_envs, 0, "gust"))
    venv = VecNormalize(venv, gamma=hp.get("gamma", 0.99))
    return cls("MlpPolicy", venv, seed=0, verbose=0, **hp)


def measure(algo: str, choice: Choice, steps: int, updates: int) -> dict[str, float]:
    """Time one choice: ms per gradient step and env steps/s of ``learn``."""
    warmup = max(2000, 4 * choice.n_envs)
    model = _model(algo, choice, warmup)
    model.learn(warmup)  # fills the buffer; no gradient steps yet
    model.train(gradient_steps=10, batch_size=choice.batch_size)  # first calls are slower
    t0 = time.perf_counter()
    model.train(gradient_steps=updates, batch_size=choice.batch_size)
    update_ms = 1e3 * (time.perf_counter() - t0) / updates
    start = model.num_timesteps
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    wall = time.perf_counter() - t0
    rate = (model.num_timesteps - start) / wall
    share = rate * choice.ratio * update_ms * 1e-3
    return {"update_ms": update_ms, "rate": rate, "share": share}


def main() -> None:
    """Print the table, one row per algorithm and choice."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", default="sac,td3")
    p.add_argument("--choices", nargs="+", default=list(DEFAULT_CHOICES))
    p.add_argument("--steps", type=int, default=20000, help="env steps timed per choice")
    p.add_argument("--updates", type=int, default=200, help="gradient steps timed per choice")
    a = p.parse_args()
    torch.set_num_threads(1)
    print(
        f"{'algo':4s} {'n_envs':>6s} {'batch':>5s} {'net':>9s} {'grad':>4s} {'freq':>4s} "
        f"{'upd/step':>8s} {'update [ms]':>11s} {'steps/s':>8s} {'upd share':>9s} "
        f"{'1M [min]':>8s}"
    )
    with threadpool_limits(1):
        for algo in a.algos.split(","):
            for text in a.choices:
                c = Choice.parse(text)
                m = measure(algo, c, a.steps, a.updates)
                net = "x".join(str(w) for w in c.net_arch)
                print(
                    f"{algo:4s} {c.n_envs:6d} {c.batch_size:5d} {net:>9s} {c.gradient_steps:4d} "
                    f"{c.train_freq:4d} {'1/' + format(1 / c.ratio, '.0f'):>8s} "
                    f"{m['update_ms']:11.2f} {m['rate']:8.0f} {m['share']:9.2f} "
                    f"{1e6 / m['rate'] / 60:8.1f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
