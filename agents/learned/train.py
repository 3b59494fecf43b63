"""Train (or resume) a Stable-Baselines3 policy (PPO, SAC, TD3) on a scenario.

Hyperparameters come from ``wing_env/configs/agents/<algo>.yaml`` in rl-zoo3's format
(:mod:`agents.learned.hyperparams`). ``frame_stack: K`` (rl-zoo3's key, 1 to 16; default 1)
wraps SB3's ``VecFrameStack(venv, K)`` around ``VecNormalize`` for training and callback
evaluation, as rl-zoo3 does (:mod:`agents.learned.frames`). The run folder and its ``run.json``
are :mod:`agents.learned.run_folder`; every file is written atomically and nothing is unpickled
when loading (:mod:`agents.learned.sb3_files`); older runs with ``vecnormalize*.pkl`` need
``trust_pickle=True``. The trained policy as a controller is
:class:`agents.learned.policy.SB3Policy`.

Resume semantics (docs/reliability.md, "Training runs a benchmark can trust"):

- A folder is resumed only with the settings its ``run.json`` records (hash
  ``settings_sha256``); otherwise a one-line :class:`ConfigError` names each difference, and
  ``restart=True`` (``--restart``) starts afresh, removing only the files wing-env wrote.
- ``run.json`` also records ``scenario_sha256`` (the scenario's and its wing's resolved
  configs): a scenario edited since the run was recorded is refused on resume the same way.
- One process trains into a folder at a time (its lock, ``.wing-env.lock``): a second one is a
  one-line error before it changes anything.
- Resume starts from the newest usable checkpoint (model, statistics and replay buffer all
  load); corrupt newer ones are skipped with a warning; none usable is a one-line error.
- Checkpoints fall on rollout starts (after the update, all transitions stored). Restored
  exactly: weights, optimiser state, VecNormalize statistics, step count and, for SAC/TD3, the
  replay buffer. Not restored: episodes in progress (the training envs restart from the run's
  seed) and the RNG streams (reseeded from it). So a resumed run equals an uninterrupted one in
  expectation, not bit for bit: for PPO the learner state is complete, only the episode and RNG
  streams restart; for SAC/TD3 also the exploration noise and minibatch draws.
- ``eval/evaluations.npz`` is appended on resume, on the same grid of env steps; evaluations
  happen at most once per rollout (about 5 per run by default).
"""

from __future__ import annotations

import functools
import inspect
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned.frames import stack_frames
from agents.learned.hyperparams import load_hyperparameters
from agents.learned.plateau import (
    CONVERGENCE_FILE,
    Plateau,
    StopOnPlateau,
    convergence_record,
    read_convergence,
)
from agents.learned.run_folder import (
    check_run_settings,
    checkpoints,
    clear_run_folder,
    hold_run_folder,
    prepare_run_folder,
    read_run_settings,
    run_settings_record,
    scenario_sha256,
    start_run_folder,
)
from agents.learned.sb3_files import (
    apply_vecnormalize_stats,
    find_stats,
    load_model,
    load_replay_buffer,
    prune_replay_buffers,
    read_model_file,
    replay_buffer_path,
    save_model,
    save_replay_buffer,
    save_vecnormalize,
    stats_path,
)
from agents.registry import algo_class, algo_spec
from agents.seeds import EVAL_SEED
from wing_env.config_core import ConfigError
from wing_env.report.io import ArtefactError, PickleRefused, atomic_write_text
from wing_env.threads import single_threaded_torch

__all__ = ["eval_steps", "rollout_steps", "train"]

log = logging.getLogger(__name__)


def _make_train_env(scenario: str, n_envs: int, seed: int, env_id: str):
    try:
        from agents.envs import scenario_set_of
        from agents.learned.vec_adapter import make_sb3_vec_env

        venv = make_sb3_vec_env(n_envs, seed, scenario, scenario_set=scenario_set_of(env_id))
    except ImportError:
        from stable_baselines3.common.vec_env import DummyVecEnv

        from agents.envs import make_env

        venv = DummyVecEnv([lambda: make_env(scenario, env_id)] * n_envs)
        venv.seed(seed)  # sub-env i: seed + i
    from stable_baselines3.common.vec_env import VecMonitor

    return VecMonitor(venv)


def rollout_steps(algo: str, hp: dict[str, Any], n_envs: int) -> int:
    """Env steps of one rollout: ``n_steps * n_envs`` (PPO), ``train_freq * n_envs`` (SAC/TD3)."""
    if algo_spec(algo).on_policy:
        per_env = int(hp.get("n_steps", 2048))
    else:
        per_env = int(hp.get("train_freq", 1))
    return max(per_env, 1) * n_envs


def eval_steps(total: int, rollout: int, eval_freq: int | None = None, evals: int = 5) -> int:
    """Env steps between callback evaluations: never below one rollout.

    The requested ``eval_freq`` (default: about ``evals`` evaluations over the run, counting
    the full rollout an on-policy run always collects) is rounded to the nearest whole number
    of rollouts, at least one; so a run makes at most ``ceil(max(total, rollout) / rollout)``
    evaluations.
    """
    want = eval_freq if eval_freq is not None else max(total, rollout) // evals
    return max(1, round(want / rollout)) * rollout


def _one_writer(func):
    """Run ``func`` holding its run folder ``out`` (:func:`run_folder.hold_run_folder`).

    One process trains into a folder at a time; the checks run before the folder is created.
    """
    sig = inspect.signature(func)

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        bound = sig.bind(*args, **kwargs)
        bound.apply_defaults()
        trust = bound.arguments["trust_pickle"]
        with hold_run_folder(bound.arguments["out"], trust_pickle=trust):
            return func(*args, **kwargs)

    return wrapper


@single_threaded_torch
@_one_writer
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
    restart: bool = False,
    env_id: str | None = None,
    plateau: Plateau | None = None,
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
        Run folder; an existing one is resumed from its newest usable checkpoint to the same
        total, if its recorded settings are these (else a one-line error naming each
        difference).
    config : str or Path, optional
        rl-zoo3 style YAML (default: the shipped ``wing_env/configs/agents/<algo>.yaml``).
    n_envs : int, optional
        Override the config's ``n_envs``.
    eval_episodes : int
        Episodes per callback evaluation.
    eval_freq : int, optional
        Env steps between evaluations, rounded to whole rollouts (at least one; default about
        5 per run; see :func:`eval_steps`).
    checkpoint_freq : int, optional
        Env steps between checkpoints (default a fifth of the run); saved at rollout starts.
    progress_bar : bool
        Show SB3's progress bar (tqdm / rich).
    trust_pickle : bool
        Allow resuming an older run whose statistics are pickles (logs what it trusts).
    restart : bool
        Start afresh in ``out``: remove the files wing-env wrote there (never others) first.
    env_id : str, optional
        Env id (its scenario set resolves ``scenario``); default :data:`wing_env.ENV_ID`.
        Recorded in ``run.json``; a run folder of another env id is not resumed.
    plateau : agents.learned.plateau.Plateau, optional
        Stop before ``timesteps`` (then the cap) once the evaluation curve has plateaued
        (:mod:`agents.learned.plateau`); evaluations default to about every tenth of its
        ``min_timesteps``. Recorded in ``run.json``; how the run ended is written to
        ``convergence.json``. A run that stopped at its plateau is finished: resuming it
        trains no further.

    Raises
    ------
    ConfigError
        Bad settings; a run folder recorded with other settings (or another algorithm).
    wing_env.report.io.ArtefactError
        No usable checkpoint to resume (each corrupt one is logged), a file that would need
        unpickling, a corrupt ``run.json`` or evaluation log.
    wing_env.report.io.OutputError
        ``out`` is a user's folder or a wing-env folder of another kind, its ``checkpoints``,
        ``eval`` or ``tb`` is a symlink, or another process trains into it (its lock).
    """
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.learned.residual import residual_env
    from wing_env import ENV_ID

    cls = algo_class(algo)
    env_id = ENV_ID if env_id is None else env_id
    run = _settings(
        algo,
        scenario,
        seed,
        timesteps,
        config,
        n_envs=n_envs,
        eval_episodes=eval_episodes,
        eval_freq=eval_freq,
        checkpoint_freq=checkpoint_freq,
        env_id=env_id,
        plateau=plateau,
    )
    wrap = functools.partial(residual_env, algo=algo, scale=run.residual_scale)
    base_venv = wrap(_make_train_env(scenario, run.n_envs, seed, env_id))
    _check_network(algo, run, base_venv, config)  # the env's sizes, before any file is written
    out, existing = _open_run_folder(Path(out), algo, run.record, trust_pickle, restart)
    eval_env = _make_eval_env(scenario, run.normalize, run.frame_stack, env_id, eval_episodes, wrap)
    tb = _tensorboard_folder(out)
    found = checkpoints(out) if existing else []
    if found:
        model, venv = _resume(
            out,
            found,
            algo,
            base_venv,
            run.hp,
            run.policy,
            run.normalize,
            run.frame_stack,
            trust_pickle,
            tb,
            algo_spec(algo).on_policy,
        )
        log.info("resuming %s from %d steps", out, model.num_timesteps)
    else:
        venv = base_venv
        if run.normalize:
            gamma = run.hp.get("gamma", 0.99)
            venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma)
        venv = stack_frames(venv, run.frame_stack)
        model = cls(run.policy, venv, seed=seed, verbose=0, tensorboard_log=tb, **run.hp)
    start = model.num_timesteps
    stop = None if plateau is None else StopOnPlateau(plateau)
    callbacks = _callbacks(out, run, eval_env, start, eval_episodes, stop)  # checks the eval log
    ended = read_convergence(out) if found else None
    remaining = 0 if ended and ended.get("stopped") == "plateau" else run.total - start
    if remaining > 0:
        model.learn(
            remaining,
            callback=callbacks,
            reset_num_timesteps=not found,
            progress_bar=progress_bar and _has_progress_bar(),
        )
    _save_run(model, out, "")
    if remaining > 0 or ended is None:
        verdict = None if stop is None else stop.verdict
        record = convergence_record(plateau, verdict, int(model.num_timesteps), run.total)
        atomic_write_text(out / CONVERGENCE_FILE, json.dumps(record, indent=2) + "\n")
    venv.close()
    eval_env.close()
    return out


@dataclass(frozen=True)
class _RunSettings:
    """A run's resolved settings: the SB3 keyword arguments and the ``run.json`` record."""

    total: int
    n_envs: int
    policy: str
    normalize: bool
    frame_stack: int
    hp: dict[str, Any]  # keyword arguments of the SB3 class (action noise built)
    every: int  # env steps between callback evaluations
    ckpt_steps: int  # env steps between checkpoints
    record: dict[str, Any]  # run.json
    residual_scale: float | None = None  # a residual controller's (agents.learned.residual)


def _settings(
    algo: str,
    scenario: str,
    seed: int,
    timesteps: int | None,
    config: str | Path | None,
    *,
    n_envs: int | None,
    eval_episodes: int,
    eval_freq: int | None,
    checkpoint_freq: int | None,
    env_id: str,
    plateau: Plateau | None = None,
) -> _RunSettings:
    """The config's block with the overrides, checked (one-line ConfigError each)."""
    from agents.envs import scenario_set_of

    hp = load_hyperparameters(algo, config, env_id=env_id)
    total = int(timesteps if timesteps is not None else hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    if total < 1:
        raise ConfigError(f"timesteps = {total}: must be >= 1")
    n_envs = int(hp.pop("n_envs") if n_envs is None else n_envs)
    hp.pop("n_envs", None)
    if n_envs < 1:
        raise ConfigError(f"n_envs = {n_envs}: must be >= 1")
    if eval_episodes < 1:
        raise ConfigError(f"eval_episodes = {eval_episodes}: must be >= 1")
    for name, value in (("eval_freq", eval_freq), ("checkpoint_freq", checkpoint_freq)):
        if value is not None and value < 1:
            raise ConfigError(f"{name} = {value}: must be >= 1")
    policy = hp.pop("policy", "MlpPolicy")
    normalize = bool(hp.pop("normalize", True))
    frame_stack = int(hp.pop("frame_stack", 1))
    if hp.get("noise_type") is not None:
        hp["noise_std"] = float(hp.get("noise_std", 0.1))
    recorded_hp = dict(hp)  # JSON-able: the config's keys as given (SB3 defaults for the rest)
    if frame_stack != 1:  # recorded (and hashed) only when stacking: older runs keep their hash
        recorded_hp["frame_stack"] = frame_stack
    residual_scale = hp.pop("residual_scale", None)  # the wrapper's, not the learner's
    noise_type = hp.pop("noise_type", None)
    noise_std = float(hp.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise

        hp["action_noise"] = NormalActionNoise(np.zeros(1), noise_std * np.ones(1))
    if eval_freq is None and plateau is not None:
        eval_freq = max(1, min(plateau.min_timesteps, total) // 10)
    every = eval_steps(total, rollout_steps(algo, hp, n_envs), eval_freq)
    ckpt_steps = max(1, checkpoint_freq or max(total // 5, 1))
    record = run_settings_record(
        {
            "env_id": env_id,
            "algo": algo,
            "scenario": scenario,
            "seed": seed,
            "timesteps": total,
            "n_envs": n_envs,
            "policy": policy,
            "normalize": normalize,
            "hyperparameters": recorded_hp,
            "eval_episodes": eval_episodes,
            "eval_freq": every,
            "checkpoint_freq": ckpt_steps,
            # only when given: the runs before the criterion keep their settings_sha256
            **({} if plateau is None else {"plateau": plateau.record()}),
            # recorded, not in settings_sha256
            "scenario_sha256": scenario_sha256(scenario, scenario_set_of(env_id)),
        }
    )
    return _RunSettings(
        total, n_envs, policy, normalize, frame_stack, hp, every, ckpt_steps, record, residual_scale
    )


def _check_network(algo: str, run: _RunSettings, venv, config) -> None:
    """Refuse (one line) a ``net_arch`` beyond the parameter bound for this env's sizes.

    The agent YAML was checked with a lower bound (sizes 1); this is the exact count, with the
    observation stacked ``frame_stack`` times
    (:func:`agents.learned.hyperparams.check_network_size`).
    """
    from agents.learned.hyperparams import check_network_size
    from wing_env.config_core import short_path
    from wing_env.resources import config_file

    arch = (run.hp.get("policy_kwargs") or {}).get("net_arch")
    n_obs = int(np.prod(venv.observation_space.shape)) * run.frame_stack
    n_act = int(np.prod(venv.action_space.shape))
    where = f"agent config error in {short_path(config or config_file('agents', algo))}"
    check_network_size(algo, arch, n_obs, n_act, f"{where}: policy_kwargs")


def _open_run_folder(
    out: Path, algo: str, settings: dict[str, Any], trust_pickle: bool, restart: bool
) -> tuple[Path, bool]:
    """Check (or clear, ``restart``) the run folder, then write ``run.json``: (folder, resume?)."""
    out, existing = prepare_run_folder(out, trust_pickle=trust_pickle)
    if existing:
        previous = read_run_settings(out)
        if previous is not None and previous.get("algo", algo) != algo:
            raise ArtefactError(
                f"run folder {out}: trained with algo = {previous['algo']!r}, not {algo!r} "
                "(each algorithm has its own run folder)"
            )
        if restart:
            removed = clear_run_folder(out)
            log.info("--restart: removed %d files wing-env wrote in %s", len(removed), out)
            existing = False
        else:
            check_run_settings(out, settings, previous)
    start_run_folder(out, adopt=trust_pickle)
    atomic_write_text(out / "run.json", json.dumps(settings, indent=2) + "\n")
    return out, existing


def _make_eval_env(
    scenario: str, normalize: bool, frame_stack: int, env_id: str, n_episodes: int, wrap
):
    """The callback's evaluation env: ``n_episodes`` batched wings, the training env's wrappers.

    All episodes of an evaluation run at once, one policy forward per step for every wing
    (SB3's ``evaluate_policy`` gives env i exactly one episode when there are as many envs as
    episodes); :class:`agents.learned.callbacks.SeededEval` seeds env i with ``EVAL_SEED + i``
    before each evaluation. The statistics are not updated (``training=False``). ``wrap`` is
    the training env's innermost wrapper (a residual controller's, else the identity).
    """
    from stable_baselines3.common.vec_env import VecNormalize

    eval_env = wrap(_make_train_env(scenario, n_episodes, EVAL_SEED, env_id))
    if normalize:
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    return stack_frames(eval_env, frame_stack)


def _tensorboard_folder(out: Path) -> str | None:
    """``<out>/tb`` when tensorboard is installed (None otherwise)."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(out / "tb")


def _callbacks(out: Path, run: _RunSettings, eval_env, start: int, eval_episodes: int, stop=None):
    """Atomic checkpoints at rollout starts and the seeded evaluations, from step ``start``.

    ``stop`` (a :class:`agents.learned.plateau.StopOnPlateau`) runs after each evaluation.
    """
    from stable_baselines3.common.callbacks import CallbackList

    from agents.learned.callbacks import AtomicCheckpoint, SeededEval

    return CallbackList(
        [
            AtomicCheckpoint(out / "checkpoints", run.ckpt_steps, True, _save_checkpoint, start),
            SeededEval(
                eval_env,
                eval_seed=EVAL_SEED,
                n_eval_episodes=eval_episodes,
                eval_steps=run.every,
                start_steps=start,
                log_path=str(out / "eval"),
                best_model_save_path=None,
                callback_after_eval=stop,
                deterministic=True,
                warn=False,
                verbose=0,
            ),
        ]
    )


def _resume(
    out, found, algo, base_venv, hp, policy, normalize, frame_stack, trust_pickle, tb, on_policy
):
    """Load the newest usable checkpoint: (model, venv); corrupt ones are skipped with a warning.

    A checkpoint is usable when its model zip, its VecNormalize statistics (``normalize``) and
    its replay buffer (SAC/TD3) all load and fit. A file that would need unpickling is not
    skipped: it stops the resume (:class:`wing_env.report.io.PickleRefused`).
    """
    skipped = []
    for steps, path in found:
        try:
            checked = read_model_file(path, follow=False)  # read once: the bytes loaded below
            venv = base_venv
            if normalize:
                stats = find_stats(path, trust_pickle, base_venv.observation_space.shape)
                if stats is None:
                    raise ArtefactError(
                        f"checkpoint {path}: its VecNormalize statistics "
                        f"{stats_path(path).name} are missing"
                    )
                venv = apply_vecnormalize_stats(stats, base_venv)
            venv = stack_frames(venv, frame_stack)
            model = load_model(
                path,
                algo,
                observation_space=venv.observation_space,
                action_space=venv.action_space,
                env=venv,
                hp=hp,
                policy=policy,
                trust_pickle=trust_pickle,
                tensorboard_log=tb,
                model_file=checked,
            )
            if not on_policy:
                load_replay_buffer(replay_buffer_path(path), model.replay_buffer)
        except PickleRefused:
            raise
        except ArtefactError as exc:
            log.warning("resume: skipping checkpoint %d steps: %s", steps, exc)
            skipped.append(str(exc))
            continue
        if skipped:
            log.warning(
                "resume: %d newer checkpoint(s) unusable (%s); resuming from %s (%d steps)",
                len(skipped),
                skipped[0],
                path,
                steps,
            )
        return model, venv
    raise ArtefactError(
        f"run folder {out}: no usable checkpoint (newest: {skipped[0]}); use --restart to start "
        "afresh"
    )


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


def _save_checkpoint(model, folder: Path, suffix: str) -> None:
    """A checkpoint: the replay buffer (SAC/TD3) first, then statistics and model.

    Only the newest :data:`agents.learned.sb3_files.KEEP_BUFFERS` checkpoints keep their buffer
    (a full buffer is ``buffer_size x (2 obs + action + 3) x 4`` bytes, 100k SAC steps on this
    env about 10 MB), so older checkpoints cannot be resumed from.
    """
    buffer = getattr(model, "replay_buffer", None)
    if buffer is not None:
        save_replay_buffer(buffer, folder / f"replay_buffer{suffix}.npz")
    _save_run(model, folder, suffix)
    if buffer is not None:
        prune_replay_buffers(folder)
