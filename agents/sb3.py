"""Stable-Baselines3 training and trained-policy controllers (PPO, SAC, TD3).

Hyperparameters come from ``wing_env/configs/agents/<algo>.yaml`` in rl-zoo3's format: one block per
env id with ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` and the algorithm's keyword
arguments (``policy_kwargs`` as rl-zoo3's ``"dict(...)"`` string, parsed without eval).

A run folder holds ``model.zip`` and ``vecnormalize.json`` (the final policy), ``checkpoints/``
(``model_<steps>_steps.zip`` + ``vecnormalize_<steps>_steps.json``, written atomically), ``eval/``
(EvalCallback logs on a fixed seeded evaluation set), ``tb/`` (tensorboard, when installed),
``run.json`` (the resolved settings) and the manifest ``.wing-env-output.json``. Training resumes
from the newest checkpoint. Nothing is unpickled when loading (``agents.sb3_artefacts``); older
runs with ``vecnormalize*.pkl`` need ``trust_pickle=True``.
"""

from __future__ import annotations

import ast
import json
import logging
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from agents.registry import ALGOS, EVAL_SEED
from agents.sb3_artefacts import (
    apply_vecnormalize_stats,
    find_stats,
    load_model,
    prepare_run_folder,
    read_model_data,
    read_run_settings,
    save_model,
    save_vecnormalize,
    start_run_folder,
)
from wing_env.config_core import ConfigError
from wing_env.report.io import ArtefactError

__all__ = ["ALGOS", "SB3Policy", "load_hyperparameters", "train"]

log = logging.getLogger(__name__)

_CKPT = re.compile(r"model_(\d+)_steps\.zip$")


def _algo_class(algo: str):
    from agents.registry import algo_class

    return algo_class(algo)


def _parse_policy_kwargs(text: str) -> dict[str, Any]:
    """Parse rl-zoo3's ``"dict(a=1, b=[64, 64])"`` safely (literal arguments only)."""
    try:
        node = ast.parse(text, mode="eval").body
    except SyntaxError as exc:
        raise ValueError(f"policy_kwargs = {text!r}: not valid ({exc.msg})") from None
    if isinstance(node, ast.Dict):
        return ast.literal_eval(node)
    if not (
        isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict" and not node.args
    ):
        raise ValueError(f"policy_kwargs = {text!r}: expected dict(key=literal, ...)")
    try:
        return {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords}
    except ValueError:
        raise ValueError(f"policy_kwargs = {text!r}: only literal values are allowed") from None


def load_hyperparameters(algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """The env id's block of ``configs/agents/<algo>.yaml`` (rl-zoo3 format), validated.

    See :func:`agents.hyperparams.load_hyperparameters` (errors are ``ConfigError``).
    """
    from agents.hyperparams import load_hyperparameters as load

    return load(algo, path)


def latest_checkpoint(out: Path) -> tuple[int, Path] | None:
    """Newest complete checkpoint (steps, model path) of a run folder, if any."""
    ckpts = []
    for p in (out / "checkpoints").glob("model_*_steps.zip"):
        m = _CKPT.search(p.name)
        if m:
            ckpts.append((int(m.group(1)), p))
    return max(ckpts) if ckpts else None


def _make_train_env(scenario: str, n_envs: int, seed: int):
    try:
        from agents.vec_adapter import make_sb3_vec_env

        venv = make_sb3_vec_env(n_envs, seed, scenario)
    except ImportError:
        from stable_baselines3.common.vec_env import DummyVecEnv

        from agents.envs import make_env

        venv = DummyVecEnv([lambda: make_env(scenario)] * n_envs)
        venv.seed(seed)  # sub-env i: seed + i
    from stable_baselines3.common.vec_env import VecMonitor

    return VecMonitor(venv)


def train(
    algo: str = "ppo",
    scenario: str = "gust",
    seed: int = 0,
    timesteps: int | None = None,
    out: str | Path = "runs/ppo-gust",
    *,
    config: str | Path | None = None,
    n_envs: int | None = None,
    eval_episodes: int = 5,
    eval_freq: int | None = None,
    checkpoint_freq: int | None = None,
    progress_bar: bool = True,
    trust_pickle: bool = False,
) -> Path:
    """Train (or resume) an SB3 policy on a scenario; returns the run folder.

    Parameters
    ----------
    algo : {"ppo", "sac", "td3"}
        Algorithm.
    scenario : str
        Env scenario.
    seed : int
        Seed of the algorithm and of the training envs (sub-env i: seed + i).
    timesteps : int, optional
        Total env steps (default: the config's ``n_timesteps``).
    out : str or Path
        Run folder; an existing one with checkpoints is resumed to the same total.
    config : str or Path, optional
        rl-zoo3 style YAML (default: the shipped ``wing_env/configs/agents/<algo>.yaml``).
    n_envs : int, optional
        Override the config's ``n_envs``.
    eval_episodes, eval_freq, checkpoint_freq : int
        Evaluation set size, and the frequencies in total env steps.
    progress_bar : bool
        Show SB3's progress bar (tqdm / rich).
    trust_pickle : bool
        Allow resuming an older run whose statistics are pickles (logs what it trusts).
    """
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor, VecNormalize

    from agents.callbacks import AtomicCheckpoint, SeededEval
    from agents.envs import make_env

    cls = _algo_class(algo)
    hp = load_hyperparameters(algo, config)
    out = Path(out)
    total = int(timesteps if timesteps is not None else hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    if total < 1:
        raise ConfigError(f"timesteps = {total}: must be >= 1")
    n_envs = int(hp.pop("n_envs") if n_envs is None else n_envs)
    hp.pop("n_envs", None)
    if n_envs < 1:
        raise ConfigError(f"n_envs = {n_envs}: must be >= 1")
    policy = hp.pop("policy", "MlpPolicy")
    normalize = bool(hp.pop("normalize", True))
    noise_type = hp.pop("noise_type", None)
    noise_std = float(hp.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        hp["action_noise"] = NormalActionNoise(np.zeros(1), noise_std * np.ones(1))
    out, existing = prepare_run_folder(out, trust_pickle=trust_pickle)
    resume = latest_checkpoint(out) if existing else None
    if existing:
        previous = read_run_settings(out)
        if previous is not None and previous.get("algo", algo) != algo:
            raise ArtefactError(
                f"run folder {out}: trained with algo = {previous['algo']!r}, not {algo!r}"
            )
    start_run_folder(out, adopt=trust_pickle)
    venv = _make_train_env(scenario, n_envs, seed)
    eval_env = VecMonitor(DummyVecEnv([lambda: make_env(scenario)]))  # same wrappers as venv
    if normalize:
        stats = None
        if resume is not None:
            stats = find_stats(resume[1], trust_pickle, venv.observation_space.shape)
            if stats is None:
                raise ArtefactError(f"checkpoint {resume[1]}: its VecNormalize statistics are gone")
        if stats is not None:
            venv = apply_vecnormalize_stats(stats, venv)
        else:
            venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=hp.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    try:
        import tensorboard  # noqa: F401

        tb = str(out / "tb")
    except ImportError:
        tb = None
    if resume is not None:
        model = load_model(
            resume[1],
            algo,
            observation_space=venv.observation_space,
            action_space=venv.action_space,
            env=venv,
            hp=hp,
            policy=policy,
            trust_pickle=trust_pickle,
            tensorboard_log=tb,
        )
        log.info("resuming %s from %d steps", out, model.num_timesteps)
    else:
        model = cls(policy, venv, seed=seed, verbose=0, tensorboard_log=tb, **hp)
    eval_every = max(1, (eval_freq or max(total // 5, 1)) // n_envs)

    ckpt_steps = max(1, checkpoint_freq or max(total // 5, 1))
    on_policy = algo == "ppo"

    callbacks = CallbackList(
        [
            AtomicCheckpoint(
                out / "checkpoints", ckpt_steps, on_policy, _save_run, model.num_timesteps
            ),
            SeededEval(
                eval_env,
                eval_seed=EVAL_SEED,
                n_eval_episodes=eval_episodes,
                eval_freq=eval_every,
                log_path=str(out / "eval"),
                best_model_save_path=None,
                deterministic=True,
                warn=False,
                verbose=0,
            ),
        ]
    )
    remaining = total - model.num_timesteps
    settings = {
        "algo": algo,
        "scenario": scenario,
        "seed": seed,
        "timesteps": total,
        "n_envs": n_envs,
        "policy": policy,
        "normalize": normalize,
        "hyperparameters": {k: repr(v) for k, v in hp.items()},
    }
    from wing_env.report.io import atomic_write_text

    atomic_write_text(out / "run.json", json.dumps(settings, indent=2))
    if remaining > 0:
        model.learn(
            remaining,
            callback=callbacks,
            reset_num_timesteps=resume is None,
            progress_bar=progress_bar and _has_progress_bar(),
        )
    _save_run(model, out, "")
    venv.close()
    eval_env.close()
    return out


def _has_progress_bar() -> bool:
    try:
        import rich  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return True


def _save_run(model, folder: Path, suffix: str) -> None:
    """model<suffix>.zip and vecnormalize<suffix>.json, atomically (statistics first)."""
    vn = model.get_vec_normalize_env()
    if vn is not None:
        save_vecnormalize(vn, folder / f"vecnormalize{suffix}.json")
    save_model(model, folder / f"model{suffix}.zip")


class SB3Policy:
    """A trained SB3 policy with its VecNormalize statistics, as a controller.

    Loading runs no code from the files (``agents.sb3_artefacts``).

    Parameters
    ----------
    run : str or Path
        Run folder (``model.zip``, ``vecnormalize.json``, ``run.json``) or a ``model.zip`` path.
    algo : {"ppo", "sac", "td3"}
        Algorithm of the model.
    deterministic : bool
        Use the policy's mean action.
    env : gymnasium.Env, optional
        The env it will run on (its spaces are used; default: a fresh env of the run's
        scenario from ``run.json``).
    trust_pickle : bool
        Allow an older run's pickled statistics / model entries (logs what it trusts).
    """

    needs_state = False

    def __init__(
        self,
        run: str | Path,
        algo: str = "ppo",
        deterministic: bool = True,
        *,
        env: Any = None,
        trust_pickle: bool = False,
    ) -> None:
        _algo_class(algo)
        run = Path(run)
        model_path = run if run.suffix == ".zip" else run / "model.zip"
        if not os.path.lexists(model_path):
            raise ArtefactError(f"model {model_path}: not found (train one with wing-env train)")
        data = read_model_data(model_path)  # the model file first: corrupt is corrupt
        settings = read_run_settings(model_path.parent) or {}
        if settings.get("algo", algo) != algo:
            raise ArtefactError(
                f"model {model_path}: trained with algo = {settings['algo']!r}, not {algo!r}"
            )
        if env is None:
            from agents.evaluate import make_env

            if "scenario" not in settings:
                raise ArtefactError(f"model {model_path}: no run.json names its scenario")
            env = make_env(settings["scenario"])
        self.name = algo
        self.model = load_model(
            model_path,
            algo,
            observation_space=env.observation_space,
            action_space=env.action_space,
            policy=settings.get("policy", "MlpPolicy"),
            trust_pickle=trust_pickle,
            data=data,
        )
        stats = find_stats(model_path, trust_pickle, env.observation_space.shape)
        self._mean = self._var = None
        if stats is not None and stats["norm_obs"]:
            self._mean = stats["obs_rms"]["mean"]
            self._var = stats["obs_rms"]["var"]
            self._clip = stats["clip_obs"]
            self._eps = stats["epsilon"]
        self.deterministic = deterministic
        # evaluation only: the policy stays in eval mode (SB3's predict() switches it at every
        # call, a recursive module walk that costs more than the forward pass of a small MLP)
        self.model.policy.set_training_mode(False)

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Stateless policy: nothing to reset."""

    def observe_state(self, x: np.ndarray) -> None:
        """Not used."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Normalised observation -> deterministic policy action."""
        o = np.asarray(obs, dtype=np.float64)
        if self._mean is not None:
            o = np.clip((o - self._mean) / np.sqrt(self._var + self._eps), -self._clip, self._clip)
        return np.clip(self._predict(o.astype(np.float32)).reshape(1), -1.0, 1.0)

    def _predict(self, obs: np.ndarray) -> np.ndarray:
        """``model.predict(obs, deterministic)`` without its per-call overhead (same numbers).

        The same steps as ``stable_baselines3.common.policies.BasePolicy.predict`` for a Box
        observation and action space: the policy's ``_predict`` under ``no_grad``, then
        unscaling (squashed policies) or clipping to the action space.
        """
        import torch

        policy = self.model.policy
        with torch.no_grad():
            t = torch.as_tensor(obs.reshape(1, -1)).to(policy.device)
            a = policy._predict(t, deterministic=self.deterministic).cpu().numpy()
        space = policy.action_space
        a = a.reshape((-1, *space.shape))
        if policy.squash_output:
            a = policy.unscale_action(a)
        else:
            a = np.clip(a, space.low, space.high)
        return np.asarray(a[0], dtype=np.float32)
