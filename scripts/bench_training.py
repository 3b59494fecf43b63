"""Training throughput: each shipped config end to end vs its learner alone, and the split.

    python scripts/bench_training.py [--algos ppo,sac,td3] [--steps 1000000]
        [--steps-off 100000] [--scenario gust] [--repeats 3] [--no-split] [--write]

For each algorithm, in one run (one BLAS thread, one torch thread, as ``wing-env train``):

- **end to end**: a ``wing-env train`` subprocess with the shipped ``configs/agents/<algo>.yaml``
  (its v2 block: n_envs, network, batch, update ratio), start-up, evaluation callbacks and
  checkpoints included: env steps / wall time of the whole process;
- **learner only**: the same SB3 class and hyperparameters on :class:`ZeroCostVecEnv`, an
  SB3 ``VecEnv`` of the same shapes whose step costs nothing (no VecNormalize, no callbacks):
  the most a learner of this config can do here;
- their **ratio** (1.0: training runs at the learner's own speed), each rate the median of
  ``--repeats`` interleaved measurements;
- the **start-up**: the wall time of a 1-step ``wing-env train`` process (one rollout);
- the **split** of one in-process ``agents.learned.train.train`` run of the same config into
  env steps (all wrappers), policy forward (rollout actions), buffer (adds, returns, samples),
  gradient steps, evaluation callbacks, checkpoints, and the rest of ``learn`` (its shares are
  the point: one run, not a median); and the cost of one gradient update [ms].

The target of issue 21 is PPO's ratio >= 0.8 over 1M steps on an idle machine. Timings are
printed, never asserted: run this script, do not test it. ``--write`` puts the printed lines
(with the command, the machine's load and CPU count) into docs/performance.md's marked section.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
BEGIN = "<!-- scripts/bench_training.py --write: begin (generated; do not edit) -->"
END = "<!-- scripts/bench_training.py --write: end -->"


class ZeroCostVecEnv(VecEnv):
    """A ``VecEnv`` of the wing env's shapes whose step costs nothing.

    Observations are zeros, rewards zeros; every env ends (truncated) every ``episode_steps``
    steps with its terminal observation, as the batched env's same-step autoreset does.
    """

    def __init__(self, num_envs: int, obs_space, act_space, episode_steps: int) -> None:
        super().__init__(num_envs, obs_space, act_space)
        self._obs = np.zeros((num_envs, *obs_space.shape), np.float32)
        self._zeros = np.zeros(num_envs, np.float32)
        self._t = 0
        self.episode_steps = int(episode_steps)

    def reset(self):
        """Zeros."""
        return self._obs.copy()

    def step_async(self, actions) -> None:
        """Nothing to do."""

    def step_wait(self):
        """Zeros; all envs end together every ``episode_steps`` steps."""
        self._t += 1
        done = self._t % self.episode_steps == 0
        dones = np.full(self.num_envs, done)
        if done:
            term = {"terminal_observation": self._obs[0], "TimeLimit.truncated": True}
            infos = [dict(term) for _ in range(self.num_envs)]
        else:
            infos = [{} for _ in range(self.num_envs)]
        return self._obs.copy(), self._zeros.copy(), dones, infos

    def close(self) -> None:
        """Nothing to close."""

    def get_attr(self, attr_name, indices=None):
        """No attributes."""
        return [None] * self.num_envs

    def set_attr(self, attr_name, value, indices=None) -> None:
        """No attributes."""

    def env_method(self, method_name, *args, indices=None, **kwargs):
        """No methods."""
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        """Not wrapped."""
        return [False] * self.num_envs


def _train_kwargs(algo: str, scenario: str, steps: int, out: Path) -> dict:
    return dict(
        algo=algo,
        scenario=scenario,
        seed=0,
        timesteps=steps,
        out=out,
        progress_bar=False,
    )


def end_to_end(algo: str, scenario: str, steps: int, folder: Path) -> float:
    """Wall time [s] of a ``wing-env train`` process (start-up and evaluations included)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "wing_env.cli", "train", "--algo", algo, "--scenario", scenario]
    cmd += ["--timesteps", str(steps), "--out", str(folder), "--no-progress"]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def _sb3_model(algo: str, venv, steps: int):
    """The shipped config's SB3 model on ``venv`` (the settings ``wing-env train`` resolves)."""
    from agents.learned.train import _settings
    from agents.registry import algo_class
    from wing_env import ENV_ID

    run = _settings(algo, "gust", 0, steps, None, n_envs=None, eval_episodes=5,
                    eval_freq=None, checkpoint_freq=None, env_id=ENV_ID)  # fmt: skip
    return algo_class(algo)(run.policy, venv, seed=0, verbose=0, **run.hp), run


def learner_only(algo: str, steps: int) -> tuple[float, int]:
    """(env steps/s, n_envs) of the shipped config's learner on :class:`ZeroCostVecEnv`."""
    from agents.learned.train import _settings
    from agents.learned.vec_adapter import make_sb3_vec_env
    from wing_env import ENV_ID

    run = _settings(algo, "gust", 0, steps, None, n_envs=None, eval_episodes=5,
                    eval_freq=None, checkpoint_freq=None, env_id=ENV_ID)  # fmt: skip
    shapes = make_sb3_vec_env(1, 0, "gust")
    episode_steps = int(shapes.venv.horizon)
    zero = ZeroCostVecEnv(run.n_envs, shapes.observation_space, shapes.action_space, episode_steps)
    shapes.close()
    model, _ = _sb3_model(algo, zero, steps)
    t0 = time.perf_counter()
    model.learn(steps)
    return model.num_timesteps / (time.perf_counter() - t0), run.n_envs


class Split:
    """Exclusive wall time per bucket of methods patched for the duration of a run.

    A call inside another timed call pauses the outer bucket, except inside an absorbing
    bucket (evaluation, checkpoints), which keeps all the time spent within it.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[list] = []  # [bucket, start, absorbing]

    def timed(self, func, bucket: str, absorbing: bool = False):
        """``func`` timed into ``bucket``."""

        def wrapper(*args, **kwargs):
            if self._stack and self._stack[-1][2]:
                return func(*args, **kwargs)
            now = time.perf_counter()
            if self._stack:
                outer = self._stack[-1]
                self.seconds[outer[0]] += now - outer[1]
            self._stack.append([bucket, now, absorbing])
            try:
                return func(*args, **kwargs)
            finally:
                b, start, _ = self._stack.pop()
                end = time.perf_counter()
                self.seconds[b] += end - start
                self.calls[b] += 1
                if self._stack:
                    self._stack[-1][1] = end

        return wrapper


def _targets(algo: str):
    """(owner, method, bucket, absorbing) of the split's patched methods."""
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.buffers import ReplayBuffer, RolloutBuffer
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv as Base

    from agents.learned.callbacks import AtomicCheckpoint, SeededEval
    from agents.registry import algo_class

    return [
        (SeededEval, "_on_step", "evaluation", True),
        (AtomicCheckpoint, "_save", "checkpoints", True),
        (Base, "step", "env", False),
        (ActorCriticPolicy, "forward", "policy forward", False),
        (BaseAlgorithm, "predict", "policy forward", False),
        (RolloutBuffer, "add", "buffer", False),
        (RolloutBuffer, "compute_returns_and_advantage", "buffer", False),
        (RolloutBuffer, "_get_samples", "buffer", False),
        (ReplayBuffer, "add", "buffer", False),
        (ReplayBuffer, "sample", "buffer", False),
        (algo_class(algo), "train", "gradient steps", False),
        (algo_class(algo), "learn", "learn", False),
    ]


@contextmanager
def patched(split: Split, algo: str):
    """Patch the split's methods for the duration (restored after)."""
    saved = []
    for owner, name, bucket, absorbing in _targets(algo):
        original = owner.__dict__.get(name, getattr(owner, name))
        saved.append((owner, name, owner.__dict__.get(name)))
        setattr(owner, name, split.timed(original, bucket, absorbing))
    try:
        yield split
    finally:
        for owner, name, before in reversed(saved):
            if before is None:
                delattr(owner, name)
            else:
                setattr(owner, name, before)


def split_run(algo: str, scenario: str, steps: int, folder: Path) -> tuple[Split, float, int]:
    """The split of an in-process training run, its wall time [s] and its gradient updates."""
    from agents.learned.train import train
    from agents.registry import algo_class

    split = Split()
    models = []
    train_step = algo_class(algo).train

    def keep(model, *args, **kwargs):
        models[:] = [model]
        return train_step(model, *args, **kwargs)

    t0 = time.perf_counter()
    algo_class(algo).train = keep
    try:
        with patched(split, algo):
            train(**_train_kwargs(algo, scenario, steps, folder))
    finally:
        algo_class(algo).train = train_step
    updates = int(getattr(models[0], "_n_updates", 0)) if models else 0
    return split, time.perf_counter() - t0, updates


def split_lines(split: Split, wall: float, updates: int) -> list[str]:
    """The split as text: seconds and share of each bucket, and the cost per update."""
    learn = split.seconds.pop("learn", 0.0)  # exclusive: learn's own loop
    total = learn + sum(split.seconds.values())
    parts = {**split.seconds, "rest of learn": learn, "set-up": wall - total}
    lines = ["    " + ", ".join(f"{k} {v:.1f} s ({v / wall:.0%})" for k, v in parts.items())]
    if updates:
        grad = split.seconds.get("gradient steps", 0.0)
        lines.append(
            f"    gradient steps: {updates} updates, {1e3 * grad / updates:.2f} ms per update"
        )
    return lines


def write_doc(lines: list[str], command: str) -> None:
    """Replace docs/performance.md's marked section with ``lines`` (in a code block)."""
    text = DOC.read_text(encoding="utf-8")
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise SystemExit(f"{DOC}: expected one marked section ({BEGIN!r} ... {END!r})")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    load = os.getloadavg()[0]
    block = [BEGIN, "", f"`{command}` ({os.cpu_count()} CPUs, load {load:.2f} at the end):", ""]
    block += ["```", *lines, "```", "", END]
    DOC.write_text(head + "\n".join(block) + tail, encoding="utf-8")


def main() -> None:
    """Print, per algorithm: end to end, learner only, ratio and the split."""
    import torch
    from threadpoolctl import threadpool_limits

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", default="ppo,sac,td3")
    p.add_argument("--steps", type=int, default=1_000_000, help="env steps of on-policy runs")
    p.add_argument("--steps-off", type=int, default=100_000, help="env steps of off-policy runs")
    p.add_argument("--scenario", default="gust")
    p.add_argument("--repeats", type=int, default=3, help="interleaved measurements (median)")
    p.add_argument("--no-split", action="store_true", help="skip the in-process split run")
    p.add_argument("--write", action="store_true", help="write docs/performance.md's section")
    a = p.parse_args()
    torch.set_num_threads(1)
    from agents.registry import algo_spec

    lines = [f"{'algo':5s} {'n_envs':>6s} {'steps':>8s} {'train [1/s]':>12s} "
             f"{'learner [1/s]':>14s} {'ratio':>6s}"]  # fmt: skip
    print(lines[0])
    with threadpool_limits(1), tempfile.TemporaryDirectory() as tmp:
        for algo in a.algos.split(","):
            new = measure(algo, a, Path(tmp), algo_spec(algo).on_policy)
            print("\n".join(new), flush=True)
            lines += new
    if a.write:
        write_doc(lines, "python scripts/bench_training.py " + " ".join(sys.argv[1:]))


def measure(algo: str, a: argparse.Namespace, tmp: Path, on_policy: bool) -> list[str]:
    """One algorithm's lines: end to end vs learner only, then the split."""
    steps = a.steps if on_policy else a.steps_off
    walls, learners = [], []
    for i in range(a.repeats):  # interleaved: a drift of the machine hits both alike
        walls.append(end_to_end(algo, a.scenario, steps, tmp / f"{algo}-e2e-{i}"))
        learner, n_envs = learner_only(algo, steps)
        learners.append(learner)
    wall, learner = float(np.median(walls)), float(np.median(learners))
    rate = steps / wall
    start = end_to_end(algo, a.scenario, 1, tmp / f"{algo}-start")  # one rollout, one evaluation
    lines = [f"{algo:5s} {n_envs:6d} {steps:8d} {rate:12.0f} {learner:14.0f} "
             f"{rate / learner:6.2f}",
             f"    start-up: a 1-step wing-env train process takes {start:.1f} s (imports, env "
             f"and model set-up, one rollout, one evaluation, saves)"]  # fmt: skip
    if not a.no_split:
        folder = tmp / f"{algo}-split"
        split, s_wall, updates = split_run(algo, a.scenario, steps, folder)
        inside = steps / s_wall / learner
        lines.append(f"    in-process train(): {s_wall:.1f} s ({inside:.2f} x the learner's rate)")
        lines += split_lines(split, s_wall, updates)
    return lines


if __name__ == "__main__":
    main()
