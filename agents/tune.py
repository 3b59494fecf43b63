"""Hyperparameter search for the SB3 baselines (Optuna, as rl-zoo3 does).

A study samples one algorithm's hyperparameters (:data:`SEARCH_SPACES`), trains each trial for
the same budget the standard benchmark gives that algorithm, and scores it by the mean return
of the deterministic policy over a fixed set of evaluation episodes (the same episodes for
every trial, so trials are compared on paired episodes). Every seed a study draws lies in
:data:`agents.seeds.TUNING_SEEDS`, disjoint from the training, evaluation-callback and
benchmark-episode ranges: tuning never sees a benchmark episode.

The result is a JSON record of every trial (parameters, score, wall time, seeds) and, from the
best trial, the rl-zoo3 YAML block that ``configs/agents/<algo>.yaml`` ships
(:func:`render_agent_yaml`). ``scripts/tune_agents.py`` runs a study from the command line.

The sampler is Optuna's TPE with a fixed seed; training itself is seeded, so a study is
reproducible on one machine up to the nondeterminism of multi-threaded BLAS (training runs with
one thread).
"""

from __future__ import annotations

import json
import logging
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import ALGOS, ENV_ID
from agents.seeds import TUNING_SEEDS
from wing_env.config_core import ConfigError

__all__ = [
    "SEARCH_SPACES",
    "objective_seeds",
    "render_agent_yaml",
    "run_study",
    "sample",
    "train_and_score",
    "trial_seed",
]

log = logging.getLogger(__name__)

#: Seeds of trial n's training envs start at ``TUNING_SEEDS.start + 1000 n``; the objective's
#: episodes use the upper half of the tuning range.
_TRIAL_STRIDE = 1000
_OBJECTIVE_OFFSET = (TUNING_SEEDS.stop - TUNING_SEEDS.start) // 2


def trial_seed(number: int) -> int:
    """Training seed of trial ``number`` (in :data:`TUNING_SEEDS`)."""
    seed = TUNING_SEEDS.start + _TRIAL_STRIDE * int(number)
    if seed + _TRIAL_STRIDE > TUNING_SEEDS.start + _OBJECTIVE_OFFSET:
        raise ConfigError(f"trial number = {number}: too many trials for the tuning seed range")
    return seed


def objective_seeds(episodes: int) -> list[int]:
    """Episode seeds of the objective (the same for every trial)."""
    start = TUNING_SEEDS.start + _OBJECTIVE_OFFSET
    return [start + i for i in range(int(episodes))]


def _arch(choice: str) -> str:
    return f"dict(net_arch=[{choice}, {choice}])"


def _ppo(trial) -> dict[str, Any]:
    n_steps = trial.suggest_categorical("n_steps", [128, 256, 512])
    return {
        "n_envs": 8,
        "n_steps": n_steps,
        "batch_size": trial.suggest_categorical("batch_size", [128, 256, 512]),
        "n_epochs": trial.suggest_categorical("n_epochs", [5, 10]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": 0.0,
        "policy_kwargs": (
            f"dict(net_arch=[{(w := trial.suggest_categorical('width', [32, 64]))}, {w}], "
            f"log_std_init={trial.suggest_float('log_std_init', -2.5, -0.5):.3f})"
        ),
    }


def _off_policy(trial, action_noise: bool) -> dict[str, Any]:
    hp: dict[str, Any] = {
        "n_envs": 8,
        "buffer_size": 100_000,
        "learning_starts": trial.suggest_categorical("learning_starts", [500, 2000]),
        "batch_size": trial.suggest_categorical("batch_size", [128, 256]),
        "gamma": trial.suggest_categorical("gamma", [0.95, 0.98, 0.99]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02]),
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "train_freq": 1,
        "gradient_steps": 1,  # one update per 8 env steps: what a CPU budget affords
        "policy_kwargs": _arch(trial.suggest_categorical("width", [32, 64])),
    }
    if action_noise:  # TD3 explores by action noise only (SAC by its entropy)
        hp["noise_type"] = "normal"
        hp["noise_std"] = trial.suggest_categorical("noise_std", [0.05, 0.1, 0.2, 0.3])
    return hp


def _ppo_batched(trial) -> dict[str, Any]:
    """PPO in the massively parallel regime (Isaac Gym / Brax): many wings, short rollouts."""
    width = trial.suggest_categorical("width", [64, 128])
    return {
        "n_envs": trial.suggest_categorical("n_envs", [128, 256, 512]),
        "n_steps": trial.suggest_categorical("n_steps", [32, 64, 128]),
        "batch_size": trial.suggest_categorical("batch_size", [2048, 4096, 8192]),
        "n_epochs": trial.suggest_categorical("n_epochs", [3, 5, 10]),
        "gamma": trial.suggest_categorical("gamma", [0.98, 0.99, 0.995]),
        "gae_lambda": trial.suggest_categorical("gae_lambda", [0.9, 0.95, 0.98]),
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 2e-3, log=True),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "ent_coef": 0.0,
        "policy_kwargs": (
            f"dict(net_arch=[{width}, {width}], "
            f"log_std_init={trial.suggest_float('log_std_init', -2.0, -0.5):.3f})"
        ),
    }


#: Per algorithm: trial -> the hyperparameter block (without n_timesteps). The search of the
#: v1 configs (8 envs); the v2 search of PPO is :data:`BATCHED_SEARCH_SPACES`.
SEARCH_SPACES: dict[str, Callable[[Any], dict[str, Any]]] = {
    "ppo": _ppo,
    "sac": lambda t: _off_policy(t, action_noise=False),
    "td3": lambda t: _off_policy(t, action_noise=True),
}


def _residual_batched(trial) -> dict[str, Any]:
    """The residual ``ppo+lqg``: PPO's batched space and the correction's scale."""
    return {
        **_ppo_batched(trial),
        "residual_scale": trial.suggest_categorical("residual_scale", [0.25, 0.5, 1.0]),
    }


#: The batched regime's spaces (issue 21), used for the default env id (v2): one per
#: registered algorithm.
BATCHED_SEARCH_SPACES: dict[str, Callable[[Any], dict[str, Any]]] = {
    **SEARCH_SPACES,
    "ppo": _ppo_batched,
    "ppo+lqg": _residual_batched,
}


def sample(algo: str, trial, space: str = "batched") -> dict[str, Any]:
    """One trial's hyperparameter block for ``algo`` (normalize on, MlpPolicy).

    ``space``: ``"batched"`` (:data:`BATCHED_SEARCH_SPACES`, the v2 configs) or ``"v1"``
    (:data:`SEARCH_SPACES`, the search that made the v1 configs).
    """
    spaces = BATCHED_SEARCH_SPACES if space == "batched" else SEARCH_SPACES
    if algo not in spaces:
        raise ConfigError(f"algo = {algo!r}: allowed {', '.join(spaces)}")
    return {"policy": "MlpPolicy", "normalize": True, **spaces[algo](trial)}


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise TypeError(f"{value!r}: not a finite number")
        return repr(value)  # a plain decimal (the strict reader refuses YAML tags)
    if isinstance(value, str):
        return json.dumps(value)  # a double-quoted YAML string
    raise TypeError(f"{value!r}: not a YAML scalar this writer knows")


def render_agent_yaml(
    algo: str,
    hp: dict[str, Any],
    timesteps: int,
    provenance: list[str],
    env_id: str = ENV_ID,
    existing: str | None = None,
) -> str:
    """The rl-zoo3 YAML of ``configs/agents/<algo>.yaml`` with one env id's block (re)written.

    Parameters
    ----------
    algo : str
        Algorithm (for the header).
    hp : dict
        The block (as :func:`sample` returns it).
    timesteps : int
        ``n_timesteps`` of the block [env steps].
    provenance : list of str
        Comment lines (where the values come from).
    env_id : str
        Whose block (default :data:`ENV_ID`).
    existing : str, optional
        The file's text now: every other env id's block (with the comment lines above it) is
        kept as it is, in its place; this env id's block is replaced (or appended).
    """
    lines = [f"# {algo.upper()} hyperparameters in rl-zoo3's format (one block per env id)."]
    lines += [f"# {p}" for p in provenance]
    lines.append(f"{env_id}:")
    block = {"n_envs": hp["n_envs"], "n_timesteps": float(timesteps)}
    block.update({k: v for k, v in hp.items() if k not in block})
    lines += [f"  {k}: {_yaml_value(v)}" for k, v in block.items()]
    if existing is None:
        return "\n".join(lines) + "\n"
    chunks = _yaml_blocks(existing)
    keys = [key for key, _ in chunks]
    if env_id in keys:
        chunks[keys.index(env_id)] = (env_id, lines)
    else:
        chunks.append((env_id, lines))
    return "\n".join(ln for _, chunk in chunks for ln in chunk) + "\n"


def _yaml_blocks(text: str) -> list[tuple[str | None, list[str]]]:
    """Top-level blocks of an agent config, each with the comment lines just above it.

    A block is its key line (``<env id>:``), its indented lines and the comment and blank
    lines before it (the first block also takes the file's leading comments).
    """
    chunks: list[tuple[str | None, list[str]]] = []
    pending: list[str] = []
    for line in text.splitlines():
        if line.strip() == "" or line.startswith("#"):
            pending.append(line)
        elif line[0].isspace():  # inside the open block (comments between its lines too)
            if chunks:
                chunks[-1][1].extend([*pending, line])
                pending = []
            else:
                pending.append(line)
        else:
            key = line.split(":", 1)[0].strip().strip("'\"")
            chunks.append((key, [*pending, line]))
            pending = []
    if pending:
        chunks.append((None, pending))
    return chunks


def train_and_score(
    algo: str,
    scenario: str,
    seed: int,
    timesteps: int | None,
    folder: Path,
    config: Path,
    episode_seeds: list[int],
) -> tuple[Path, list[float]]:
    """Train one run (or reuse it, finished) and score it: (run folder, return per episode).

    The run trains with one torch thread and one callback evaluation at its end; the
    deterministic policy is then scored on ``episode_seeds`` by the evaluator's episode loop
    (:func:`agents.evaluate.episode_returns`). Tuning trials and ablation runs both use it.
    """
    import torch

    from agents.evaluate import episode_returns
    from agents.learned.train import train

    torch.set_num_threads(1)
    run = train(
        algo,
        scenario,
        seed,
        timesteps,
        folder,
        config=config,
        eval_episodes=1,
        eval_freq=timesteps,
        progress_bar=False,
    )
    return run, episode_returns(algo, scenario, episode_seeds, model=str(run))


def _trial(
    algo: str, scenario: str, trial, timesteps: int, root: Path, seeds, space: str = "batched"
) -> dict[str, Any]:
    """Sample, train and score one trial in ``root/trial-<n>``: its record."""
    hp = sample(algo, trial, space)
    folder = root / f"trial-{trial.number:03d}"
    folder.mkdir(parents=True, exist_ok=False)
    config = folder / f"{algo}.yaml"
    config.write_text(render_agent_yaml(algo, hp, timesteps, ["trial"]), encoding="utf-8")
    seed = trial_seed(trial.number)
    t0 = time.perf_counter()
    _, returns = train_and_score(algo, scenario, seed, timesteps, folder / "run", config, seeds)
    mean = float(np.mean(returns))
    std = float(np.std(returns, ddof=1) if len(returns) > 1 else 0.0)
    return {
        "number": trial.number,
        "params": trial.params,
        "hyperparameters": hp,
        "train_seed": seed,
        "mean_return": mean,
        "std_return": std,
        "wall_s": time.perf_counter() - t0,
    }


def run_study(
    algo: str,
    scenario: str = "gust",
    *,
    trials: int = 10,
    timesteps: int,
    episodes: int = 10,
    sampler_seed: int = 0,
    timeout_s: float | None = None,
    first: dict[str, Any] | None = None,
    workdir: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    checkpoint: Callable[[dict[str, Any]], None] | None = None,
    space: str = "batched",
) -> dict[str, Any]:
    """Run an Optuna study; returns the JSON-able record of every trial and the best block.

    Parameters
    ----------
    algo : {"ppo", "sac", "td3"}
        Algorithm.
    scenario : str
        Scenario the trials train and are scored on.
    trials : int
        Number of trials (TPE after ``min(5, trials // 3)`` random start-up trials).
    timesteps : int
        Training budget of every trial [env steps] (the standard benchmark's).
    episodes : int
        Objective episodes (seeds :func:`objective_seeds`).
    sampler_seed : int
        Seed of the TPE sampler.
    timeout_s : float, optional
        Start no trial after this many seconds (the study then has fewer than ``trials``).
    first : dict, optional
        Parameters of the first trial (``study.enqueue_trial``), e.g. the shipped config's.
    workdir : str or Path, optional
        Where trial runs go (default: a temporary folder, removed afterwards).
    progress : callable, optional
        Called with one line per finished trial.
    checkpoint : callable, optional
        Called with the study record (as returned) after every trial.
    space : {"batched", "v1"}
        Search space (:func:`sample`): the batched regime of the v2 configs, or the v1 search.
    """
    import optuna

    if algo not in ALGOS:
        raise ConfigError(f"algo = {algo!r}: allowed {', '.join(ALGOS)}")
    if trials < 1 or episodes < 1 or timesteps < 1:
        raise ConfigError(
            f"trials = {trials}, episodes = {episodes}, timesteps = {timesteps}: must be >= 1"
        )
    trial_seed(trials - 1)  # the range holds them all
    seeds = objective_seeds(episodes)
    records: list[dict[str, Any]] = []
    tmp = tempfile.TemporaryDirectory(prefix=f"wing-env-tune-{algo}-") if workdir is None else None
    root = Path(tmp.name if tmp is not None else workdir)

    def objective(trial) -> float:
        records.append(_trial(algo, scenario, trial, timesteps, root, seeds, space))
        if progress is not None:
            r = records[-1]
            progress(
                f"{algo} trial {trial.number}: mean return {r['mean_return']:.4f} "
                f"({r['wall_s']:.0f} s)"
            )
        if checkpoint is not None:
            checkpoint(record())
        return records[-1]["mean_return"]

    def record() -> dict[str, Any]:
        return {
            "algo": algo,
            "scenario": scenario,
            "env_id": ENV_ID,
            "timesteps": int(timesteps),
            "trials": records,
            "best": max(records, key=lambda r: r["mean_return"]),
            "objective": {
                "metric": "mean return of the deterministic policy",
                "episode_seeds": seeds,
            },
            "sampler": {"name": "TPESampler", "seed": sampler_seed},
            "search_space": space,
            "first_trial": first,
            "timeout_s": timeout_s,
            "seed_range": [TUNING_SEEDS.start, TUNING_SEEDS.stop],
            "optuna_version": optuna.__version__,
        }

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(
        seed=sampler_seed, n_startup_trials=max(1, min(5, trials // 3))
    )
    study = optuna.create_study(direction="maximize", sampler=sampler)
    if first is not None:
        study.enqueue_trial(first)
    try:
        study.optimize(objective, n_trials=trials, timeout=timeout_s)
    finally:
        if tmp is not None:
            tmp.cleanup()
    return record()
