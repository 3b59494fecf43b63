"""A trained SB3 policy (its run folder) as a deterministic controller.

Loading runs no code from the files (:mod:`agents.learned.sb3_files`); the observation the
network sees (VecNormalize's normalisation and the frame history) is
:class:`agents.learned.frames.ObservationFilter`, shared with the exported policy.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned.frames import ObservationFilter, stacked_space
from agents.learned.run_folder import read_run_settings, run_frame_stack
from agents.learned.sb3_files import (
    check_declared_network,
    find_stats,
    load_model,
    model_algo,
    model_obs_shape,
    read_model_file,
    stats_path,
)
from agents.learned.signature import (
    check_observation,
    check_scenario,
    observation_signature,
    scenario_of,
)
from agents.registry import algo_class
from wing_env.report.io import ArtefactError

__all__ = ["SB3Policy"]


class SB3Policy:
    """A trained SB3 policy with its VecNormalize statistics, as a controller.

    Loading runs no code from the files (``agents.learned.sb3_files``). A run trained with
    ``frame_stack: K`` (K > 1; ``run.json``'s hyperparameters) keeps the history SB3's
    ``VecFrameStack`` gave it in training: each new observation is normalised with the stored
    statistics and appended to the last K - 1 normalised ones (oldest first); :meth:`reset`
    fills the history with zeros, so an episode's first input is ``K - 1`` zero frames and its
    first observation, as ``VecFrameStack`` at an episode start.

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
    scenario : str, optional
        The evaluated scenario as the user named it (default: the env's scenario name). A run
        whose ``run.json`` names another scenario is refused unless ``allow_other_scenario``.
    allow_other_scenario : bool
        Run on another scenario when its observation space (shape, bounds, names, mode and
        observation settings) equals the training scenario's exactly.
    observation_space : gymnasium.spaces.Box, optional
        What the network's input is made of, when it is not the env's observation (a residual
        controller's augmented observation: :func:`agents.learned.residual.residual_space`);
        the scenario checks still compare the env's own observations.

    Raises
    ------
    wing_env.report.io.ArtefactError
        Files missing or corrupt; a model of another algorithm (``run.json``'s ``algo``, or the
        model's policy class); observations of another shape (``frame_stack`` times the
        scenario's); another scenario (see above); no statistics beside a model whose
        ``run.json`` records ``normalize: true``.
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
        scenario: str | None = None,
        allow_other_scenario: bool = False,
        observation_space: Any = None,
    ) -> None:
        algo_class(algo)
        run = Path(run)
        model_path = run if run.suffix == ".zip" else run / "model.zip"
        if not os.path.lexists(model_path):
            raise ArtefactError(f"model {model_path}: not found (train one with wing-env train)")
        # read once: the model first, corrupt is corrupt; a run folder's model.zip is never
        # followed out of the folder (a symlink there is refused, as its run.json would be)
        checked = read_model_file(model_path, follow=run.suffix == ".zip")
        data = checked.data
        settings = read_run_settings(model_path.parent) or {}
        trained_algo = settings.get("algo", model_algo(data))
        if trained_algo not in (None, algo):
            raise ArtefactError(
                f"model {model_path}: trained with algo = {trained_algo!r}, not {algo!r}"
            )
        # the declared networks, from the sizes the model records, before any env or net is built
        check_declared_network(algo, data, f"model file {model_path}")
        if env is None:
            from agents.envs import make_env, recorded_env_id

            if "scenario" not in settings:
                raise ArtefactError(f"model {model_path}: no run.json names its scenario")
            env = make_env(settings["scenario"], recorded_env_id(settings))
            scenario = settings["scenario"]
        shown = scenario_of(env, scenario)
        where = f"model {model_path}"
        self.frame_stack = run_frame_stack(settings, where)
        obs_space = env.observation_space if observation_space is None else observation_space
        space = stacked_space(obs_space, self.frame_stack)
        trained_shape = model_obs_shape(data)
        if trained_shape is not None and trained_shape != tuple(space.shape):
            stacked = f" ({self.frame_stack} stacked frames)" if self.frame_stack > 1 else ""
            raise ArtefactError(
                f"{where}: trained on observations of shape {trained_shape}, scenario "
                f"{shown!r} gives {tuple(space.shape)}{stacked}"
            )
        if check_scenario(settings.get("scenario"), None, shown, where, allow_other_scenario):
            from agents.envs import make_env, recorded_env_id

            trained_env = make_env(settings["scenario"], recorded_env_id(settings))
            try:
                check_observation(observation_signature(trained_env), env, where, shown)
            finally:
                trained_env.close()
        self.name = algo
        self.model = load_model(
            model_path,
            algo,
            observation_space=space,
            action_space=env.action_space,
            policy=settings.get("policy", "MlpPolicy"),
            trust_pickle=trust_pickle,
            model_file=checked,  # SB3 loads these checked bytes
        )
        stats = find_stats(model_path, trust_pickle, obs_space.shape)
        if stats is None and settings.get("normalize") is True:
            raise ArtefactError(
                f"{where}: run.json records normalize: true, but the VecNormalize statistics "
                f"{stats_path(model_path).name} beside it are missing (the policy would see "
                "unnormalised observations); restore the file or train again"
            )
        norm = ()
        if stats is not None and stats["norm_obs"]:
            rms = stats["obs_rms"]
            norm = (rms["mean"], rms["var"], stats["clip_obs"], stats["epsilon"])
        self.deterministic = deterministic
        n_obs = int(np.prod(obs_space.shape))
        self.filter = ObservationFilter(n_obs, self.frame_stack, *norm)
        # evaluation only: the policy stays in eval mode (SB3's predict() switches it at every
        # call, a recursive module walk that costs more than the forward pass of a small MLP)
        self.model.policy.set_training_mode(False)

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Start an episode: the frame history (``frame_stack`` > 1) is zero-filled."""
        self.filter.reset()

    def observe_state(self, x: np.ndarray) -> None:
        """Not used."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Observation -> normalised (then stacked with the history) -> deterministic action.

        With ``frame_stack`` > 1, call it once per env step, after :meth:`reset`.
        """
        z = self.filter(np.asarray(obs, dtype=np.float64))
        return np.clip(self._predict(z).reshape(1), -1.0, 1.0)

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
