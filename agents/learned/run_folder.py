"""A training run's folder: its manifest, ``run.json`` settings, checkpoints and ``--restart``.

Run folder (``runs/<algo>-<scenario>`` by default; one per algorithm)::

    run.json                 the settings that determine the run + their settings_sha256
    model.zip, vecnormalize.json          the final policy
    checkpoints/model_<steps>_steps.zip, vecnormalize_<steps>_steps.json
    checkpoints/replay_buffer_<steps>_steps.npz  SAC/TD3; only the newest 2 checkpoints
    eval/evaluations.npz     EvalCallback log on a fixed seeded evaluation set
    tb/                      tensorboard (when installed)
    .wing-env-output.json    the manifest (:data:`wing_env.report.io.MARKER`, kind "run")
    .wing-env.lock           while a process trains into the folder (one at a time)

``checkpoints``, ``eval`` and ``tb`` must be real folders (a symlink is refused:
:func:`check_run_subfolders`). ``run.json`` also records ``scenario_sha256``
(:func:`scenario_sha256`, the scenario's resolved config; not in ``settings_sha256``): a scenario
YAML edited since the run was recorded is refused on resume.

``run.json`` is plain JSON, read by the one hardened reader (:func:`wing_env.report.io.read_json`);
it records the settings that determine a run and their ``settings_sha256``
(:func:`run_settings_record`, :func:`check_run_settings`). The files themselves are written and
read by :mod:`agents.learned.sb3_files`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from agents.learned.hyperparams import MAX_FRAME_STACK
from agents.registry import ALGO_SPECS
from wing_env.config_core import ConfigError
from wing_env.report.io import (
    LOCK,
    MARKER,
    ArtefactError,
    OutputError,
    check_folder_kind,
    first_line,
    folder_lock,
    make_dirs,
    read_json,
    read_marker,
    write_marker,
)

__all__ = [
    "HASHED_SETTINGS",
    "RUN_ENTRIES",
    "check_run_settings",
    "check_run_subfolders",
    "checkpoints",
    "clear_run_folder",
    "hold_run_folder",
    "latest_checkpoint",
    "prepare_run_folder",
    "read_run_settings",
    "run_frame_stack",
    "run_settings_record",
    "scenario_sha256",
    "settings_sha256",
    "start_run_folder",
]

log = logging.getLogger(__name__)

RUN_ENTRIES = (
    "run.json",
    "model.zip",
    "vecnormalize.json",
    "convergence.json",
    "checkpoints",
    "eval",
    "tb",
)
_SUBFOLDERS = ("checkpoints", "eval", "tb")  # written into by training: never symlinks
_CKPT = re.compile(r"model_(\d+)_steps\.zip$")

# Files wing-env writes inside the run folder's sub-folders (``--restart`` removes only these).
_OWNED_IN = {
    "checkpoints": re.compile(
        r"(model_\d+_steps\.zip|vecnormalize_\d+_steps\.json|replay_buffer_\d+_steps\.npz"
        r"|\.(model|vecnormalize|replay_buffer)_\d+_steps\.\w+\..*\.tmp)"
    ),
    "eval": re.compile(r"evaluations\.npz|\.evaluations\.npz\..*\.tmp"),
}
_TB_RUN = re.compile("(" + "|".join(a.tensorboard_prefix for a in ALGO_SPECS.values()) + r")_\d+")
_TB_FILE = re.compile(r"events\.out\.tfevents\.[A-Za-z0-9._-]+")
_TOP_OWNED = re.compile(r"run\.json|model\.zip|vecnormalize\.json|convergence\.json")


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

    target = prepare_output_folder(out, overwrite=True, option=option, kind="run")
    check_run_subfolders(target.path, option, target.shown)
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


@contextlib.contextmanager
def hold_run_folder(
    out: str | Path, *, option: str = "--out", trust_pickle: bool = False
) -> Iterator[Path]:
    """Check a run folder (:func:`prepare_run_folder`), create it, and hold its lock meanwhile.

    One process at a time trains into a folder (:func:`wing_env.report.io.folder_lock`): a
    second one, two ``train --restart`` into one folder say, is a one-line error before it
    changes anything. A folder this call created and left empty (the work failed before
    writing) is removed again.

    Raises
    ------
    wing_env.report.io.OutputError
        What :func:`prepare_run_folder` refuses; another process holds the folder.
    """
    prepare_run_folder(out, option=option, trust_pickle=trust_pickle)  # before creating it
    out = Path(out)
    created = not os.path.lexists(out)
    make_dirs(out)
    try:
        with folder_lock(out, "run folder", os.fspath(out)):
            yield out
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                os.rmdir(out)  # only if empty: nothing of the work is removed
        raise


def check_run_subfolders(out: Path, option: str, shown: str) -> None:
    """The run folder's ``checkpoints``, ``eval`` and ``tb`` are real folders (or absent).

    Training writes into them: a symlink (to a folder elsewhere), a file or a special file there
    is refused, so nothing is written through it; so is an entry in ``checkpoints`` or ``eval``
    with a name training writes or resumes from that is not a regular file.

    Raises
    ------
    wing_env.report.io.OutputError
        Naming the sub-folder and what it is.
    """
    for name in _SUBFOLDERS:
        try:
            st = os.lstat(out / name)
        except (FileNotFoundError, NotADirectoryError):
            continue
        except OSError as exc:
            raise OutputError(
                f"{option} = {shown}: cannot inspect {name} ({exc.strerror})"
            ) from None
        if not stat.S_ISDIR(st.st_mode):
            what = "a symlink" if stat.S_ISLNK(st.st_mode) else "not a folder"
            raise OutputError(
                f"{option} = {shown}: its {name} is {what}; training never writes through a "
                f"symlink or into a file: remove or rename {out / name}"
            )
        if name not in _OWNED_IN:
            continue
        # a symlink (or special file) with a name training writes or resumes from: once
        # followed on resume, and found by --restart only after the training
        with os.scandir(out / name) as it:
            odd = sorted(
                e.name
                for e in it
                if _OWNED_IN[name].fullmatch(e.name) and not e.is_file(follow_symlinks=False)
            )
        if odd:
            raise OutputError(
                f"{option} = {shown}: its {name}/{odd[0]} is not a regular file (a symlink or "
                f"special file); training never reads or writes through it: remove or rename "
                f"{out / name / odd[0]}"
            )


def start_run_folder(out: Path, *, adopt: bool = False) -> None:
    """Create the run folder (if needed) and its manifest (before anything else is written).

    ``adopt``: an older run folder without a manifest gets one (see :func:`prepare_run_folder`).
    """
    make_dirs(out)
    check_folder_kind(out, "run", "run folder")
    check_run_subfolders(out, "run folder", str(out))
    owned = read_marker(out)
    if owned is None:
        with os.scandir(out) as it:
            foreign = any(e.name not in (MARKER, LOCK) for e in it)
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
    for key in ("settings_sha256", "scenario_sha256"):  # recorded hashes: 64 hex digits
        v = data.get(key)
        if key in data and not (isinstance(v, str) and re.fullmatch(r"[0-9a-f]{64}", v)):
            raise ArtefactError(
                f"run settings {path}: {key} = {_shown(v)}: expected 64 hexadecimal digits "
                "(a damaged run.json; use --restart to start afresh)"
            )
    return data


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


def scenario_sha256(scenario: str | Path, scenario_set: str = "v1") -> str:
    """SHA-256 (hex) of a scenario's resolved config and of its wing's resolved config.

    The canonical JSON of the validated scenario YAML (a shipped name or a path) and of the wing
    it names (``wing``, ``wing_overrides``): ``run.json`` records it beside the scenario's name
    (not in ``settings_sha256``, so older runs keep their hash), so an edited scenario file (or
    wing file) is found on resume. Comments and formatting of the YAML do not count.
    """
    from wing_env.envs.scenario import load_scenario

    cfg = load_scenario(scenario, scenario_set=scenario_set)
    dump = {
        "scenario": cfg.model_dump(mode="json"),
        "wing": cfg.wing_config().model_dump(mode="json"),
    }
    text = json.dumps(dump, sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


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
            _check_scenario_hash(folder, new, old)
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
    # after the settings: another env id (scenario set) changes the hash without an edit
    _check_scenario_hash(folder, new, old)


def _check_scenario_hash(folder: Path, new: dict[str, Any], old: dict[str, Any]) -> None:
    """Refuse to resume a run whose scenario (YAML or wing) changed since it was recorded."""
    a, b = old.get("scenario_sha256"), new.get("scenario_sha256")
    if a is None or b is None or a == b:
        return  # an older run.json records no hash: resumed, and the hash recorded from now on
    raise ConfigError(
        f"run folder {folder}: scenario {_shown(new.get('scenario'))!r} changed since the run "
        f"was recorded (scenario_sha256 {a[:12]}... -> {b[:12]}...): its YAML (or its wing's) "
        "was edited; use --restart to start afresh, or train into another folder"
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


def checkpoints(out: Path) -> list[tuple[int, Path]]:
    """The checkpoints (steps, model path) of a run folder, newest first."""
    ckpts = []
    for p in (out / "checkpoints").glob("model_*_steps.zip"):
        m = _CKPT.search(p.name)
        if m:
            ckpts.append((int(m.group(1)), p))
    return sorted(ckpts, reverse=True)


def latest_checkpoint(out: Path) -> tuple[int, Path] | None:
    """Newest checkpoint (steps, model path) of a run folder, if any (not checked)."""
    found = checkpoints(out)
    return found[0] if found else None


def run_frame_stack(settings: dict[str, Any], where: str) -> int:
    """The ``frame_stack`` a ``run.json`` records (its hyperparameters; absent: 1).

    Raises
    ------
    wing_env.report.io.ArtefactError
        A recorded value that is not an integer in ``[1, MAX_FRAME_STACK]``.
    """
    hp = settings.get("hyperparameters")
    k = hp.get("frame_stack", 1) if isinstance(hp, dict) else 1
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_FRAME_STACK:
        raise ArtefactError(
            f"{where}: run.json frame_stack = {k!r}: allowed integers 1 to {MAX_FRAME_STACK}"
        )
    return k
