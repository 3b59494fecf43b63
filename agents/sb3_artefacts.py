"""Run-folder artefacts of SB3 training, saved and loaded without running code from the files.

Nothing here unpickles user data by default:

- VecNormalize statistics are JSON (``vecnormalize.json``: ``obs_rms``/``ret_rms`` mean, var
  and count, ``clip_obs``, ``clip_reward``, ``gamma``, ``epsilon``, ``norm_obs``,
  ``norm_reward``), loaded into a fresh ``VecNormalize``.
- SB3 models (``model.zip``) are loaded with ``custom_objects`` covering every
  ``":serialized:"`` (cloudpickled) entry of the zip's ``data`` JSON, rebuilt from the env, the
  algorithm and the hyperparameters, so cloudpickle is never called; an entry we cannot rebuild
  is refused. Weights are read with ``torch.load(weights_only=True)`` (checked here before SB3
  reads them, as SB3 2.9 does too).
- ``run.json`` is plain JSON; the run folder carries :data:`wing_env.report.io.MARKER`.

Older runs (``vecnormalize*.pkl``, models with entries we cannot rebuild) need
``trust_pickle=True`` (``--trust-pickle``), which logs a warning naming what it trusts. Every
corrupt, truncated or refused file raises :class:`wing_env.report.io.ArtefactError` (one line).
"""

from __future__ import annotations

import io
import json
import logging
import os
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from wing_env.report.io import (
    MARKER,
    ArtefactError,
    OutputError,
    atomic_write_bytes,
    atomic_write_text,
    read_marker,
    write_marker,
)

__all__ = [
    "RUN_ENTRIES",
    "apply_vecnormalize_stats",
    "load_model",
    "load_vecnormalize_stats",
    "prepare_run_folder",
    "read_model_data",
    "read_run_settings",
    "save_model",
    "save_vecnormalize",
    "start_run_folder",
    "stats_path",
]

log = logging.getLogger(__name__)

STATS_FORMAT = "wing-env-vecnormalize"
RUN_ENTRIES = ("run.json", "model.zip", "vecnormalize.json", "checkpoints", "eval", "tb")
_MAX_ZIP = 512 << 20  # uncompressed bytes of a model.zip
_MAX_DATA = 16 << 20  # the zip's JSON "data" entry
_MAX_JSON = 64 << 20  # statistics / run.json


def _first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:200]}" if text else type(exc).__name__


def _no_constants(name: str):
    raise ValueError(f"non-finite number {name}")


def _regular_file(path: Path, where: str, *, follow: bool, hint: str = "") -> os.stat_result:
    """``stat`` (``lstat`` unless ``follow``) of a regular file, or a one-line ArtefactError."""
    try:
        st = os.stat(path) if follow else os.lstat(path)
    except FileNotFoundError:
        raise ArtefactError(f"{where}: not found{hint}") from None
    except OSError as exc:
        raise ArtefactError(f"{where}: cannot read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        raise ArtefactError(f"{where}: not a regular file")
    return st


def _read_json(path: Path, what: str) -> Any:
    """A JSON file (regular file, bounded size, finite numbers) or a one-line error."""
    st = _regular_file(path, f"{what} {path}", follow=False)
    if st.st_size > _MAX_JSON:
        raise ArtefactError(f"{what} {path}: {st.st_size} bytes, more than {_MAX_JSON}")
    try:
        raw = path.read_bytes()
        if raw[:1] == b"\x80":  # pickle protocol >= 2
            raise ArtefactError(f"{what} {path}: is a pickle, not JSON; refusing to unpickle it")
        return json.loads(raw.decode("utf-8"), parse_constant=_no_constants)
    except ArtefactError:
        raise
    except OSError as exc:
        raise ArtefactError(f"{what} {path}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ArtefactError(f"{what} {path}: corrupt or truncated ({_first_line(exc)})") from None


# --------------------------------------------------------------------------- run folder


def _is_legacy_run(folder: Path) -> bool:
    return (folder / "run.json").is_file() and (folder / "checkpoints").is_dir()


def prepare_run_folder(
    out: str | Path, *, option: str = "--out", trust_pickle: bool = False
) -> tuple[Path, bool]:
    """Check (before training) that ``out`` may hold a run: absent, empty, or a wing-env run.

    An older run folder (``run.json`` and ``checkpoints/`` but no manifest) is adopted only with
    ``trust_pickle`` (its statistics are pickles); a warning says so.

    Returns
    -------
    (Path, bool)
        The folder and whether it already is a wing-env run folder (to resume).

    Raises
    ------
    wing_env.report.io.OutputError
        A file, symlink or special file; a non-empty folder without the run manifest; not
        writable.
    """
    from wing_env.report.io import prepare_output_folder

    target = prepare_output_folder(out, overwrite=True, option=option)
    if target.state == "foreign":
        legacy = _is_legacy_run(target.path)
        if legacy and trust_pickle:
            log.warning("--trust-pickle: adopting the older run folder %s (no manifest)", out)
            return target.path, True
        raise OutputError(
            f"{option} = {target.shown}: exists and is not a wing-env run folder (no {MARKER})"
            + (
                "; an older run? resume it with --trust-pickle, or train into a new folder"
                if legacy
                else "; choose another folder"
            )
        )
    return target.path, target.state == "ours"


def start_run_folder(out: Path, *, adopt: bool = False) -> None:
    """Create the run folder (if needed) and its manifest (before anything else is written).

    ``adopt``: an older run folder without a manifest gets one (see :func:`prepare_run_folder`).
    """
    from wing_env.report.io import _mkdirs

    _mkdirs(out)
    owned = read_marker(out)
    if owned is None:
        with os.scandir(out) as it:
            foreign = any(e.name != MARKER for e in it)
        if foreign and not (adopt and _is_legacy_run(out)):
            raise OutputError(f"run folder {out}: not empty and not a wing-env run folder")
        write_marker(out, RUN_ENTRIES, "run")


def read_run_settings(folder: Path) -> dict[str, Any] | None:
    """``run.json`` of a run folder (None if absent), validated; a one-line error if corrupt."""
    path = folder / "run.json"
    if not os.path.lexists(path):
        return None
    data = _read_json(path, "run settings")
    if not isinstance(data, dict):
        raise ArtefactError(f"run settings {path}: corrupt (expected a JSON object)")
    for key, kind in (("algo", str), ("scenario", str), ("policy", str)):
        if key in data and not isinstance(data[key], kind):
            raise ArtefactError(f"run settings {path}: {key} = {data[key]!r}: expected a string")
    return data


# --------------------------------------------------------------------------- statistics


def stats_path(model_path: Path) -> Path:
    """``model<suffix>.zip`` -> ``vecnormalize<suffix>.json`` next to it."""
    name = model_path.name.replace("model", "vecnormalize", 1)
    return model_path.with_name(name).with_suffix(".json")


def save_vecnormalize(vn, path: Path) -> None:
    """VecNormalize statistics as JSON (exact floats), atomically."""

    def rms(r) -> dict[str, Any]:
        return {
            "mean": np.asarray(r.mean, dtype=np.float64).tolist(),
            "var": np.asarray(r.var, dtype=np.float64).tolist(),
            "count": float(r.count),
        }

    payload = {
        "format": STATS_FORMAT,
        "version": 1,
        "norm_obs": bool(vn.norm_obs),
        "norm_reward": bool(vn.norm_reward),
        "clip_obs": float(vn.clip_obs),
        "clip_reward": float(vn.clip_reward),
        "gamma": float(vn.gamma),
        "epsilon": float(vn.epsilon),
        "obs_rms": rms(vn.obs_rms),
        "ret_rms": rms(vn.ret_rms),
    }
    atomic_write_text(path, json.dumps(payload, allow_nan=False, indent=1) + "\n")


def load_vecnormalize_stats(path: Path, obs_shape: tuple[int, ...] | None = None) -> dict:
    """Read and validate a statistics file written by :func:`save_vecnormalize`.

    Returns
    -------
    dict
        The JSON fields, with ``obs_rms``/``ret_rms`` mean and var as float64 arrays.
    """
    data = _read_json(path, "VecNormalize statistics")
    where = f"VecNormalize statistics {path}"
    if not isinstance(data, dict) or data.get("format") != STATS_FORMAT:
        raise ArtefactError(f"{where}: corrupt (format must be {STATS_FORMAT!r})")
    if data.get("version") != 1:
        raise ArtefactError(f"{where}: version = {data.get('version')!r}: allowed 1")
    for key in ("norm_obs", "norm_reward"):
        if not isinstance(data.get(key), bool):
            raise ArtefactError(f"{where}: {key} = {data.get(key)!r}: expected true/false")
    for key, lo in (("clip_obs", 0.0), ("clip_reward", 0.0), ("gamma", 0.0), ("epsilon", 0.0)):
        v = data.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > lo:
            raise ArtefactError(f"{where}: {key} = {v!r}: must be a number > {lo:g}")
    if data["gamma"] > 1:
        raise ArtefactError(f"{where}: gamma = {data['gamma']!r}: allowed (0, 1]")
    shapes = {"obs_rms": obs_shape, "ret_rms": ()}
    for key, shape in shapes.items():
        block = data.get(key)
        if not isinstance(block, dict):
            raise ArtefactError(f"{where}: {key}: expected an object with mean, var, count")
        try:
            mean = np.asarray(block.get("mean"), dtype=np.float64)
            var = np.asarray(block.get("var"), dtype=np.float64)
        except (TypeError, ValueError):
            raise ArtefactError(f"{where}: {key}: mean/var must be numbers") from None
        count = block.get("count")
        if isinstance(count, bool) or not isinstance(count, (int, float)) or not count > 0:
            raise ArtefactError(f"{where}: {key}.count = {count!r}: must be a number > 0")
        if mean.shape != var.shape or (shape is not None and mean.shape != tuple(shape)):
            raise ArtefactError(
                f"{where}: {key}: mean/var shapes {mean.shape}/{var.shape}, expected "
                f"{tuple(shape) if shape is not None else mean.shape} (trained on another env?)"
            )
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(var)) and np.all(var >= 0)):
            raise ArtefactError(f"{where}: {key}: mean/var must be finite, var >= 0")
        data[key] = {"mean": mean, "var": var, "count": float(count)}
    return data


def apply_vecnormalize_stats(stats: dict, venv, *, training: bool = True):
    """A fresh ``VecNormalize`` around ``venv`` carrying the loaded statistics."""
    from stable_baselines3.common.vec_env import VecNormalize

    vn = VecNormalize(
        venv,
        training=training,
        norm_obs=stats["norm_obs"],
        norm_reward=stats["norm_reward"],
        clip_obs=stats["clip_obs"],
        clip_reward=stats["clip_reward"],
        gamma=stats["gamma"],
        epsilon=stats["epsilon"],
    )
    for key in ("obs_rms", "ret_rms"):
        rms = getattr(vn, key)
        if np.shape(rms.mean) != stats[key]["mean"].shape:
            raise ArtefactError(
                f"VecNormalize statistics: {key} shape {stats[key]['mean'].shape}, the env's "
                f"{np.shape(rms.mean)} (trained on another env?)"
            )
        rms.mean = stats[key]["mean"].copy()
        rms.var = stats[key]["var"].copy()
        rms.count = stats[key]["count"]
    return vn


def load_legacy_vecnormalize(path: Path, trust_pickle: bool):
    """An older run's ``vecnormalize*.pkl`` (a pickle): only with ``trust_pickle``."""
    if not trust_pickle:
        raise ArtefactError(
            f"VecNormalize statistics {path}: a pickle file (older wing-env run); unpickling can "
            "run arbitrary code: pass --trust-pickle only if you trust where it came from"
        )
    import pickle

    log.warning("--trust-pickle: unpickling %s (this can run arbitrary code)", path)
    try:
        with path.open("rb") as fh:
            return pickle.load(fh)
    except Exception as exc:  # any unpickling failure of a trusted file is a file error
        raise ArtefactError(f"VecNormalize file {path}: corrupt ({_first_line(exc)})") from None


def legacy_stats(vn) -> dict:
    """The statistics of an unpickled legacy VecNormalize, as :func:`load_vecnormalize_stats`."""
    try:
        return {
            "norm_obs": bool(vn.norm_obs),
            "norm_reward": bool(vn.norm_reward),
            "clip_obs": float(vn.clip_obs),
            "clip_reward": float(vn.clip_reward),
            "gamma": float(vn.gamma),
            "epsilon": float(vn.epsilon),
            **{
                k: {
                    "mean": np.asarray(getattr(vn, k).mean, dtype=np.float64),
                    "var": np.asarray(getattr(vn, k).var, dtype=np.float64),
                    "count": float(getattr(vn, k).count),
                }
                for k in ("obs_rms", "ret_rms")
            },
        }
    except (AttributeError, TypeError, ValueError) as exc:
        raise ArtefactError(f"VecNormalize pickle: not VecNormalize statistics ({exc})") from None


def find_stats(model_path: Path, trust_pickle: bool, obs_shape=None) -> dict | None:
    """The statistics belonging to a model file (JSON, or a legacy pickle with trust)."""
    js = stats_path(model_path)
    pkl = js.with_suffix(".pkl")
    if os.path.lexists(js):
        return load_vecnormalize_stats(js, obs_shape)
    if os.path.lexists(pkl):
        return legacy_stats(load_legacy_vecnormalize(pkl, trust_pickle))
    return None


# --------------------------------------------------------------------------- models


def save_model(model, path: Path) -> None:
    """``model.save`` into memory, then one atomic write (mode 0666 & ~umask)."""
    buf = io.BytesIO()
    model.save(buf)
    atomic_write_bytes(path, buf.getvalue())


def read_model_data(path: Path) -> dict[str, Any]:
    """Validate a model.zip (sizes, CRCs, JSON ``data``, weights loadable as plain tensors)."""
    import torch

    where = f"model file {path}"
    _regular_file(path, where, follow=True, hint=" (train one with wing-env train)")
    try:
        with zipfile.ZipFile(path) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            if total > _MAX_ZIP:
                raise ArtefactError(f"{where}: {total} bytes uncompressed, more than {_MAX_ZIP}")
            names = {i.filename: i for i in infos}
            if "data" not in names or "policy.pth" not in names:
                raise ArtefactError(f"{where}: not an SB3 model (no data / policy.pth entry)")
            if names["data"].file_size > _MAX_DATA:
                raise ArtefactError(f"{where}: data entry larger than {_MAX_DATA} bytes")
            bad = zf.testzip()
            if bad is not None:
                raise ArtefactError(f"{where}: corrupt member {bad}")
            data = json.loads(zf.read("data").decode("utf-8"))
            for name in names:
                if name.endswith(".pth"):
                    try:
                        torch.load(io.BytesIO(zf.read(name)), map_location="cpu", weights_only=True)
                    except Exception as exc:  # torch raises many kinds on bad tensor files
                        raise ArtefactError(
                            f"{where}: entry {name} is not a plain tensor file, refused "
                            f"({_first_line(exc)})"
                        ) from None
    except ArtefactError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError) as exc:
        raise ArtefactError(f"{where}: corrupt or truncated ({_first_line(exc)})") from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ArtefactError(f"{where}: corrupt data entry ({_first_line(exc)})") from None
    if not isinstance(data, dict):
        raise ArtefactError(f"{where}: corrupt data entry (expected a JSON object)")
    return data


def _serialized_keys(data: dict[str, Any]) -> list[str]:
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def _constant(value: float):
    from stable_baselines3.common.utils import ConstantSchedule

    return ConstantSchedule(float(value))


def _custom_objects(
    data: dict[str, Any],
    cls,
    policy: str,
    observation_space,
    action_space,
    hp: dict[str, Any] | None,
    trust_pickle: bool,
    where: str,
) -> dict[str, Any]:
    """Replacements for every cloudpickled entry of ``data`` (so cloudpickle never runs).

    ``hp`` (training resume) gives the schedules, noise and train frequency of the config; without
    it (evaluation) the training-only entries get inert placeholders, and the buffer sizes are
    shrunk (``predict`` never reads them).
    """
    if policy not in cls.policy_aliases:
        raise ArtefactError(f"{where}: policy = {policy!r}: allowed {sorted(cls.policy_aliases)}")
    train = hp is not None
    hp = hp or {}
    known: dict[str, Any] = {
        "policy_class": cls.policy_aliases[policy],
        "observation_space": observation_space,
        "action_space": action_space,
        "rollout_buffer_class": None,  # SB3 picks its default for Box spaces
        "replay_buffer_class": None,
        "lr_schedule": None,  # rebuilt from learning_rate by _setup_model
        "learning_rate": hp.get("learning_rate", 3e-4),
        "clip_range": hp.get("clip_range", 0.2),
        "clip_range_vf": hp.get("clip_range_vf"),
        "action_noise": hp.get("action_noise"),
        "train_freq": hp.get("train_freq", 1),
        "_last_obs": None,  # fresh env: learn() resets it
        "_last_episode_starts": None,
        "_last_original_obs": None,
        "ep_info_buffer": None,
        "ep_success_buffer": None,
    }
    objects: dict[str, Any] = {}
    refused = []
    for key in _serialized_keys(data):
        if key in known:
            objects[key] = known[key]
        else:
            refused.append(key)
    # the spaces and the policy class always come from us, serialized or not
    for key in ("policy_class", "observation_space", "action_space"):
        objects[key] = known[key]
    if train:
        for key, value in hp.items():
            if key in data and key not in ("policy_kwargs",):
                objects[key] = value
    else:
        objects.update(n_envs=1)
        if "buffer_size" in data:
            objects["buffer_size"] = 1
        if "n_steps" in data:
            objects["n_steps"] = 2
    if refused:
        if not trust_pickle:
            raise ArtefactError(
                f"{where}: entries {', '.join(sorted(refused))} are pickled objects; unpickling "
                "can run arbitrary code: pass --trust-pickle only if you trust where it came from"
            )
        log.warning(
            "--trust-pickle: unpickling entries %s of %s (this can run arbitrary code)",
            ", ".join(sorted(refused)),
            where,
        )
    return objects


def load_model(
    path: str | Path,
    algo: str,
    *,
    observation_space,
    action_space,
    env=None,
    hp: dict[str, Any] | None = None,
    policy: str = "MlpPolicy",
    trust_pickle: bool = False,
    device: str = "cpu",
    data: dict[str, Any] | None = None,
    **kwargs: Any,
):
    """Load an SB3 model without unpickling anything from the file (see the module notes).

    Parameters
    ----------
    path : str or Path
        ``model.zip``.
    algo : {"ppo", "sac", "td3"}
        Algorithm.
    observation_space, action_space : gymnasium.spaces.Space
        The env's spaces (the model's own, pickled, are never read).
    env : VecEnv, optional
        Env to attach (training resume).
    hp : dict, optional
        Algorithm keyword arguments of the config (training resume); None for evaluation.
    policy : str
        Policy alias (``MlpPolicy``).
    trust_pickle : bool
        Allow unpickling entries we cannot rebuild (logs a warning naming them).
    device : str
        Torch device.
    data : dict, optional
        The checked ``data`` entry from :func:`read_model_data` (read here when None).
    **kwargs
        Passed to ``cls.load`` (e.g. ``tensorboard_log``).
    """
    from agents.sb3 import _algo_class

    cls = _algo_class(algo)
    path = Path(path)
    where = f"model file {path}"
    data = read_model_data(path) if data is None else data
    objects = _custom_objects(
        data, cls, policy, observation_space, action_space, hp, trust_pickle, where
    )
    for key in ("num_timesteps", "_total_timesteps", "_num_timesteps_at_start"):
        v = data.get(key, 0)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ArtefactError(f"{where}: {key} = {v!r}: must be an integer >= 0")
    pk = data.get("policy_kwargs", {})
    if not isinstance(pk, dict):
        raise ArtefactError(f"{where}: policy_kwargs: expected a JSON object")
    try:
        return cls.load(str(path), env=env, device=device, custom_objects=objects, **kwargs)
    except ArtefactError:
        raise
    except Exception as exc:  # a file that passed the checks but does not fit: a file error
        raise ArtefactError(
            f"{where}: does not load as a {algo} model for this env ({_first_line(exc)})"
        ) from None
