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

- SAC/TD3 replay buffers are ``.npz`` archives of plain arrays (``replay_buffer_<steps>_steps.npz``:
  ``observations``, ``next_observations`` unless ``optimize_memory_usage``, ``actions``,
  ``rewards``, ``dones``, ``timeouts``, ``pos``, ``full``, ``buffer_size``; only the filled rows),
  loaded with ``np.load(allow_pickle=False)`` and checked against the model's buffer.
- ``run.json`` records the settings that determine a run and their ``settings_sha256``
  (:func:`run_settings_record`, :func:`check_run_settings`).

Older runs (``vecnormalize*.pkl``, models with entries we cannot rebuild) need
``trust_pickle=True`` (``--trust-pickle``), which logs a warning naming what it trusts. Every
corrupt, truncated or refused file raises :class:`wing_env.report.io.ArtefactError` (one line);
a file refused because loading it would unpickle raises its subclass :class:`PickleRefused`.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import os
import re
import stat
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from wing_env.config_core import ConfigError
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
    "HASHED_SETTINGS",
    "RUN_ENTRIES",
    "PickleRefused",
    "apply_vecnormalize_stats",
    "check_run_settings",
    "clear_run_folder",
    "load_replay_buffer",
    "prune_replay_buffers",
    "replay_buffer_path",
    "run_settings_record",
    "save_replay_buffer",
    "settings_sha256",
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
_MAX_BUFFER = 8 << 30  # bytes of a replay-buffer archive
KEEP_BUFFERS = 2  # checkpoints that keep their replay buffer (the newest ones)

# Files wing-env writes inside the run folder's sub-folders (``--restart`` removes only these).
_OWNED_IN = {
    "checkpoints": re.compile(
        r"(model_\d+_steps\.zip|vecnormalize_\d+_steps\.json|replay_buffer_\d+_steps\.npz"
        r"|\.(model|vecnormalize|replay_buffer)_\d+_steps\.\w+\..*\.tmp)"
    ),
    "eval": re.compile(r"evaluations\.npz|\.evaluations\.npz\..*\.tmp"),
}
_TB_RUN = re.compile(r"(PPO|SAC|TD3)_\d+")
_TB_FILE = re.compile(r"events\.out\.tfevents\.[A-Za-z0-9._-]+")
_TOP_OWNED = re.compile(r"run\.json|model\.zip|vecnormalize\.json")


class PickleRefused(ArtefactError):
    """A file would need unpickling (running code) to load; refused without ``trust_pickle``.

    Unlike a corrupt file it is not skipped when resuming: the user decides (``--trust-pickle``).
    """


def first_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:200]}" if text else type(exc).__name__


def _no_constants(name: str):
    raise ValueError(f"non-finite number {name}")


def regular_file(path: Path, where: str, *, follow: bool, hint: str = "") -> os.stat_result:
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


def read_json(path: Path, what: str) -> Any:
    """A JSON file (regular file, bounded size, finite numbers) or a one-line error."""
    st = regular_file(path, f"{what} {path}", follow=False)
    if st.st_size > _MAX_JSON:
        raise ArtefactError(f"{what} {path}: {st.st_size} bytes, more than {_MAX_JSON}")
    try:
        raw = path.read_bytes()
        if raw[:1] == b"\x80":  # pickle protocol >= 2
            raise PickleRefused(f"{what} {path}: is a pickle, not JSON; refusing to unpickle it")
        return json.loads(raw.decode("utf-8"), parse_constant=_no_constants)
    except ArtefactError:
        raise
    except OSError as exc:
        raise ArtefactError(f"{what} {path}: cannot read ({exc.strerror})") from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ArtefactError(f"{what} {path}: corrupt or truncated ({first_line(exc)})") from None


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
    from wing_env.report.io import make_dirs

    make_dirs(out)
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
    data = read_json(path, "run settings")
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
    data = read_json(path, "VecNormalize statistics")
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
        raise PickleRefused(
            f"VecNormalize statistics {path}: a pickle file (older wing-env run); unpickling can "
            "run arbitrary code: pass --trust-pickle only if you trust where it came from"
        )
    import pickle

    log.warning("--trust-pickle: unpickling %s (this can run arbitrary code)", path)
    try:
        with path.open("rb") as fh:
            return pickle.load(fh)
    except Exception as exc:  # any unpickling failure of a trusted file is a file error
        raise ArtefactError(f"VecNormalize file {path}: corrupt ({first_line(exc)})") from None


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
    regular_file(path, where, follow=True, hint=" (train one with wing-env train)")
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
                        raise PickleRefused(
                            f"{where}: entry {name} is not a plain tensor file, refused "
                            f"({first_line(exc)})"
                        ) from None
    except ArtefactError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError) as exc:
        raise ArtefactError(f"{where}: corrupt or truncated ({first_line(exc)})") from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ArtefactError(f"{where}: corrupt data entry ({first_line(exc)})") from None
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
            raise PickleRefused(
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
    from agents.registry import algo_class

    cls = algo_class(algo)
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
            f"{where}: does not load as a {algo} model for this env ({first_line(exc)})"
        ) from None


# --------------------------------------------------------------------------- run settings

#: ``run.json`` keys that determine a run (and its learning curve); ``settings_sha256`` hashes
#: them. ``checkpoint_freq`` is recorded but not hashed: it changes no result.
HASHED_SETTINGS = (
    "env_id",
    "algo",
    "scenario",
    "seed",
    "timesteps",
    "n_envs",
    "policy",
    "normalize",
    "hyperparameters",
    "eval_episodes",
    "eval_freq",
)


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def settings_sha256(settings: dict[str, Any]) -> str:
    """SHA-256 (hex) of the canonical JSON of the :data:`HASHED_SETTINGS` of ``settings``."""
    return hashlib.sha256(
        _canonical({k: settings.get(k) for k in HASHED_SETTINGS}).encode()
    ).hexdigest()


def run_settings_record(settings: dict[str, Any]) -> dict[str, Any]:
    """The ``run.json`` payload: the settings (JSON round-tripped) plus ``settings_sha256``."""
    try:
        plain = json.loads(_canonical(settings))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"run settings: not JSON-able ({first_line(exc)})") from None
    return {**plain, "settings_sha256": settings_sha256(plain)}


#: Hyperparameters ``run.json`` records only when not their default (so that runs which do not
#: use them keep the hash they had before the key existed); a difference shows the default.
OMITTED_DEFAULTS: dict[str, Any] = {"frame_stack": 1}


def _flat(settings: dict[str, Any]) -> dict[str, Any]:
    """Hashed settings with ``hyperparameters`` spread out (their names are unique)."""
    out = {k: settings[k] for k in HASHED_SETTINGS if k in settings and k != "hyperparameters"}
    hp = settings.get("hyperparameters")
    if isinstance(hp, dict):
        out.update({**OMITTED_DEFAULTS, **hp})
    return out


def _shown(value: Any) -> str:
    if value is _UNSET:
        return "(unset)"
    text = value if isinstance(value, str) else _canonical(value)
    return text if len(text) <= 60 else text[:57] + "..."


_UNSET = object()


def check_run_settings(folder: Path, new: dict[str, Any], old: dict[str, Any] | None) -> None:
    """Refuse (one line) to resume ``folder`` whose recorded settings ``old`` differ from ``new``.

    ``new`` is a :func:`run_settings_record`. An older ``run.json`` without ``settings_sha256``
    is compared on the keys it has (its hyperparameters were ``repr`` strings).

    Raises
    ------
    ConfigError
        Naming each differing key with its old and new value.
    """
    if old is None:
        return
    diffs = []
    if "settings_sha256" in old:
        if old["settings_sha256"] == new["settings_sha256"]:
            return
        a, b = _flat(old), _flat(new)
        for key in [*a, *(k for k in b if k not in a)]:
            va, vb = a.get(key, _UNSET), b.get(key, _UNSET)
            if va is _UNSET or vb is _UNSET or _canonical(va) != _canonical(vb):
                diffs.append(f"{key} {_shown(va)} -> {_shown(vb)}")
        if not diffs:
            diffs.append(
                f"settings_sha256 {old['settings_sha256'][:12]}... -> "
                f"{new['settings_sha256'][:12]}..."
            )
    else:  # older run.json: compare what it recorded
        for key in HASHED_SETTINGS:
            if key in old and key in new and key != "hyperparameters":
                if _canonical(old[key]) != _canonical(new[key]):
                    diffs.append(f"{key} {_shown(old[key])} -> {_shown(new[key])}")
        ohp, nhp = old.get("hyperparameters"), new.get("hyperparameters", {})
        if isinstance(ohp, dict):
            for key, text in ohp.items():
                if key in nhp and text != repr(nhp[key]):
                    diffs.append(f"{key} {_shown(text)} -> {_shown(nhp[key])}")
    if diffs:
        raise ConfigError(
            f"run folder {folder}: settings differ from the recorded run: {'; '.join(diffs)} "
            "(use --restart to start afresh)"
        )


def clear_run_folder(folder: Path) -> list[Path]:
    """Remove what wing-env wrote in a run folder (``--restart``); never anything else.

    Only regular files are removed: the manifest's top-level files, and inside its
    ``checkpoints/``, ``eval/`` and ``tb/`` folders the names wing-env (or SB3's tensorboard
    logger) writes there; folders left empty are removed. A user's file stays.

    Returns
    -------
    list of Path
        The removed files.
    """
    owned = set(read_marker(folder) or ())
    removed: list[Path] = []

    def rm(p: Path) -> None:
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            return
        if stat.S_ISREG(st.st_mode):
            p.unlink()
            removed.append(p)

    def rmdir_if_empty(p: Path) -> None:
        try:
            if stat.S_ISDIR(os.lstat(p).st_mode) and not any(os.scandir(p)):
                p.rmdir()
        except OSError:
            pass

    def entries(p: Path) -> list[os.DirEntry]:
        try:
            if not stat.S_ISDIR(os.lstat(p).st_mode):
                return []
            with os.scandir(p) as it:
                return list(it)
        except OSError:
            return []

    for name in sorted(owned):
        p = folder / name
        if name in _OWNED_IN:
            for e in entries(p):
                if _OWNED_IN[name].fullmatch(e.name):
                    rm(Path(e.path))
            rmdir_if_empty(p)
        elif name == "tb":
            for run in entries(p):
                if _TB_RUN.fullmatch(run.name):
                    for e in entries(Path(run.path)):
                        if _TB_FILE.fullmatch(e.name):
                            rm(Path(e.path))
                    rmdir_if_empty(Path(run.path))
            rmdir_if_empty(p)
        elif _TOP_OWNED.fullmatch(name):
            rm(p)
    return removed


# --------------------------------------------------------------------------- replay buffers


def replay_buffer_path(model_path: Path) -> Path:
    """``model_<steps>_steps.zip`` -> ``replay_buffer_<steps>_steps.npz`` next to it."""
    name = model_path.name.replace("model", "replay_buffer", 1)
    return model_path.with_name(name).with_suffix(".npz")


_BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def save_replay_buffer(buffer, path: Path) -> None:
    """An SB3 ``ReplayBuffer``'s filled rows as a plain ``.npz`` (no pickle), atomically.

    The archive holds ``observations``, ``next_observations`` (absent with
    ``optimize_memory_usage``), ``actions``, ``rewards``, ``dones``, ``timeouts`` (each
    ``(rows, n_envs, ...)`` with ``rows = buffer_size if full else pos``), ``pos``, ``full`` and
    ``buffer_size``. Its size is about that of the filled buffer (uncompressed):
    ``rows * n_envs * (2 obs_dim + act_dim + 3) * 4`` bytes.
    """
    rows = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {
        k: np.ascontiguousarray(getattr(buffer, k)[:rows])
        for k in _BUFFER_ARRAYS
        if getattr(buffer, k, None) is not None
    }
    arrays.update(
        pos=np.int64(buffer.pos),
        full=np.bool_(buffer.full),
        buffer_size=np.int64(buffer.buffer_size),
    )
    bio = io.BytesIO()
    np.savez(bio, **arrays)
    atomic_write_bytes(path, bio.getvalue())


def load_replay_buffer(path: Path, buffer) -> None:
    """Check a :func:`save_replay_buffer` archive against ``buffer`` and copy it in.

    Nothing is unpickled (``allow_pickle=False``); every array must have the buffer's dtype and
    row shape, ``pos``/``full`` must fit ``buffer_size``, observations and rewards be finite.

    Raises
    ------
    ArtefactError
        Missing, corrupt, truncated, or not fitting the model's buffer (one line).
    """
    where = f"replay buffer {path}"
    st = regular_file(path, where, follow=False)
    if st.st_size > _MAX_BUFFER:
        raise ArtefactError(f"{where}: {st.st_size} bytes, more than {_MAX_BUFFER}")
    expected = [k for k in _BUFFER_ARRAYS if getattr(buffer, k, None) is not None]
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            need = {*expected, "pos", "full", "buffer_size"}
            if names != need:
                raise ArtefactError(
                    f"{where}: arrays {sorted(names)}, expected {sorted(need)} (another buffer "
                    "type?)"
                )
            meta = {k: z[k] for k in ("pos", "full", "buffer_size")}
            arrays = {k: z[k] for k in expected}
    except ArtefactError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ArtefactError(f"{where}: corrupt or truncated ({first_line(exc)})") from None
    for k, v in meta.items():
        if v.shape != () or v.dtype.kind not in ("b" if k == "full" else "iu"):
            raise ArtefactError(
                f"{where}: {k}: expected a scalar {'bool' if k == 'full' else 'int'}"
            )
    size, pos, full = int(meta["buffer_size"]), int(meta["pos"]), bool(meta["full"])
    if size != buffer.buffer_size:
        raise ArtefactError(
            f"{where}: buffer_size = {size}, the model's is {buffer.buffer_size} (another config?)"
        )
    if not 0 <= pos < size:
        raise ArtefactError(f"{where}: pos = {pos}: allowed [0, {size})")
    rows = size if full else pos
    for k, a in arrays.items():
        target = getattr(buffer, k)
        if a.dtype != target.dtype or a.shape != (rows, *target.shape[1:]):
            raise ArtefactError(
                f"{where}: {k}: {a.dtype}{list(a.shape)}, expected "
                f"{target.dtype}{[rows, *target.shape[1:]]} (trained on another env?)"
            )
        if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise ArtefactError(f"{where}: {k}: non-finite values")
    for k, a in arrays.items():
        getattr(buffer, k)[:rows] = a
    buffer.pos, buffer.full = pos, full


def prune_replay_buffers(folder: Path, keep: int = KEEP_BUFFERS) -> list[Path]:
    """Remove all but the newest ``keep`` ``replay_buffer_<steps>_steps.npz`` of ``folder``."""
    found = []
    for p in folder.glob("replay_buffer_*_steps.npz"):
        m = re.fullmatch(r"replay_buffer_(\d+)_steps\.npz", p.name)
        if m and p.is_file() and not p.is_symlink():
            found.append((int(m.group(1)), p))
    old = [p for _, p in sorted(found, reverse=True)[keep:]]
    for p in old:
        p.unlink(missing_ok=True)
    return old
