"""Safe file output: atomic writes, output folders that never destroy a user's data.

Rules (docs/reliability.md, "Outputs never destroy data"):

- A file is written to a temporary file in its target folder and renamed into place, so it is
  either absent/old or complete. Its mode follows the umask (0666 & ~umask), folders
  0777 & ~umask.
- Symlinks, FIFOs, sockets and device files are never replaced and never written through: an
  output path that is one is an error. So is a directory where a file is expected.
- An output folder the project wrote carries a manifest :data:`MARKER` (JSON) listing the files
  it wrote. An existing non-empty folder without it is an error unless ``overwrite``; even with
  ``overwrite`` only the files the manifest lists are removed or replaced, never a user's file
  (a name clash with a user's file is an error). An existing non-folder is always an error.
- Names (``benchmark --name``) are one plain path component: letters, digits, ``._-``, starting
  with a letter or digit, at most :data:`MAX_NAME` characters.
- Every check runs at argument time (:func:`check_output_file`, :func:`prepare_output_folder`):
  an output that cannot be written is reported before any computation starts.
- The manifest records the folder's ``kind`` (``run``, ``report``, ``policy``, ...): a writer of
  one kind never writes into a folder of another (:func:`check_folder_kind`), ``overwrite`` or not.
- A writer holds an exclusive lock on the folder (:func:`folder_lock`: ``fcntl.flock`` on the
  file :data:`LOCK` in it, non-blocking): a second wing-env process writing the same folder is a
  one-line error instead of a mix of both outputs.
- A full disk (``ENOSPC``/``EDQUOT``) is a one-line :class:`OutputError`; the temporary file is
  removed, the old file (if any) stays.
- :func:`check_distinct_outputs`: outputs that are one file through a symlinked folder (same
  ``st_dev``/``st_ino``, or the same ``os.path.realpath``) are refused.

Reading is hardened the same way, in one place (docs/reliability.md, "What is checked is what is
loaded", "Memory and time before work"): :func:`read_input_bytes` reads a file once through one
descriptor (regular files only, bounded; the caller uses those bytes, never the path again);
:func:`open_zip`, :func:`read_zip_members` and :class:`NpzArchive` check an archive's declared
sizes before decompressing or allocating anything. :func:`read_json` reads a JSON file the project
(or a user) wrote only when it is a regular file (not a symlink) of bounded size holding finite
numbers, refuses a pickle (:class:`PickleRefused`), and turns every failure into a one-line
:class:`ArtefactError` naming the file.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import fcntl
import io
import json
import os
import re
import shutil
import stat
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from wing_env.config_core import ConfigError

__all__ = [
    "ArtefactError",
    "MAX_JSON",
    "PickleRefused",
    "DiskFull",
    "LOCK",
    "MARKER",
    "MEMORY_BUDGET",
    "MAX_NAME",
    "OutputError",
    "NpzArchive",
    "NpyHeader",
    "OutputFolder",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_distinct_outputs",
    "check_folder_kind",
    "check_name",
    "check_no_clash",
    "check_output_file",
    "disk_full_message",
    "folder_lock",
    "is_disk_full",
    "make_dirs",
    "first_line",
    "open_zip",
    "own_files",
    "prepare_output_folder",
    "prepare_owned_folder",
    "read_input_bytes",
    "read_json",
    "read_member",
    "read_npz",
    "read_zip_members",
    "regular_file",
    "size_text",
    "stored_zip",
    "write_csv",
    "write_output_folder",
]

MARKER = ".wing-env-output.json"
LOCK = ".wing-env.lock"  # the lock file of a folder being written (never listed, never removed)
_INTERNAL = frozenset({MARKER, LOCK})
_DISK_FULL = (errno.ENOSPC, errno.EDQUOT)
MAX_NAME = 64
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
#: The names a manifest may list (the files and sub-folders the project writes): as a
#: ``--name``, plus ``+`` (a controller such as ``ppo+lqg`` names its run, policy and
#: episode-cache files).
_ENTRY = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]*")
_MAX_PATH = 4096
_MAX_COMPONENT = 255


class OutputError(ConfigError):
    """An output path cannot be written safely; the message names the option and the path."""


class DiskFull(OutputError):
    """A write found the device full (``ENOSPC``) or the quota spent (``EDQUOT``)."""


class ArtefactError(ConfigError):
    """A file the project loads is corrupt, truncated, or would need unpickling (running code).

    Covers models, VecNormalize statistics, checkpoints and ``run.json``; unpickling needs the
    user's opt-in (``--trust-pickle``).
    """


class PickleRefused(ArtefactError):
    """A file would need unpickling (running code) to load; refused without ``trust_pickle``.

    Unlike a corrupt file it is not skipped when resuming: the user decides (``--trust-pickle``).
    """


MAX_JSON = 64 << 20  # bytes of a JSON file read by read_json


def first_line(exc: BaseException) -> str:
    """``Type: message`` of an exception on one line, at most 200 characters of message."""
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


def read_json(path: str | Path, what: str, *, allow_nan: bool = False) -> object:
    """A JSON file (regular file, bounded size, finite numbers) or a one-line ArtefactError.

    Parameters
    ----------
    path : str or Path
        The file (a symlink is refused).
    what : str
        What it is, for the message (``"run settings"``, ``"results file"``).
    allow_nan : bool
        Accept ``NaN`` (a benchmark's ``results.json`` records undefined metrics so).

    Raises
    ------
    ArtefactError
        Missing, not a regular file, larger than :data:`MAX_JSON` bytes, unreadable, not
        UTF-8 JSON, holding NaN or infinity (unless ``allow_nan``); :class:`PickleRefused`
        for a pickle.
    """
    path = Path(path)
    # one bounded read through one descriptor: a symlink, device or FIFO is refused unread
    raw = read_input_bytes(path, what, MAX_JSON, follow=False)
    try:
        if raw[:1] == b"\x80":  # pickle protocol >= 2
            raise PickleRefused(f"{what} {path}: is a pickle, not JSON; refusing to unpickle it")
        text = raw.decode("utf-8")
        return json.loads(text) if allow_nan else json.loads(text, parse_constant=_no_constants)
    except ArtefactError:
        raise
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ArtefactError(f"{what} {path}: corrupt or truncated ({first_line(exc)})") from None


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _kind(mode: int) -> str:
    if stat.S_ISLNK(mode):
        return "a symlink"
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device file"
    return "a regular file" if stat.S_ISREG(mode) else "a special file"


def _lstat(path: Path) -> os.stat_result | None:
    try:
        return os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None  # absent (NotADirectoryError: a file is in the way above it)
    except OSError as exc:
        raise OutputError(f"output {path}: cannot inspect ({exc.strerror})") from None


def check_name(name: str, option: str = "--name") -> str:
    """Validate a report name: one plain path component (no ``..``, separators or odd characters).

    Returns
    -------
    str
        The name, unchanged.
    """
    if not isinstance(name, str) or not name:
        raise OutputError(f"{option} = {name!r}: must be a non-empty name")
    if len(name) > MAX_NAME or not _NAME.fullmatch(name):
        raise OutputError(
            f"{option} = {name!r}: allowed letters, digits and '._-', starting with a letter or "
            f"digit, at most {MAX_NAME} characters"
        )
    return name


def _check_path_text(path: str | Path, option: str) -> Path:
    text = os.fspath(path)
    if not text:
        raise OutputError(f"{option} = '': needs a path")
    if len(text) > _MAX_PATH or any(len(c.encode()) > _MAX_COMPONENT for c in Path(text).parts):
        raise OutputError(
            f"{option} = {text[:60]!r}...: path too long (at most {_MAX_PATH} characters, "
            f"{_MAX_COMPONENT} bytes a component)"
        )
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in text):
        raise OutputError(f"{option} = {text!r}: control characters are not allowed in a path")
    return Path(os.path.abspath(text))


def _probe_dir(folder: Path, option: str, shown: str) -> None:
    """The nearest existing ancestor of ``folder`` is a writable directory (real probe)."""
    p = folder
    while True:
        st = _lstat(p)
        if st is not None:
            break
        if p.parent == p:
            raise OutputError(f"{option} = {shown}: no existing parent folder")
        p = p.parent
    try:
        mode = os.stat(p).st_mode  # a symlink to a folder above the output is fine
    except OSError:
        mode = st.st_mode  # a dangling symlink
    if not stat.S_ISDIR(mode):
        raise OutputError(f"{option} = {shown}: {p} is {_kind(st.st_mode)}, not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=p, prefix=".wing-env-probe.")
    except OSError as exc:
        raise OutputError(f"{option} = {shown}: cannot write in {p} ({exc.strerror})") from None
    os.close(fd)
    os.unlink(tmp)


def check_output_file(path: str | Path, *, overwrite: bool = False, option: str = "output") -> Path:
    """Check, before any computation, that a single output file can be written safely.

    A missing file whose nearest existing ancestor is a writable folder is fine; an existing
    regular file only with ``overwrite``; a directory, symlink or special file never.

    Returns
    -------
    Path
        The absolute path to write.
    """
    shown = os.fspath(path)
    target = _check_path_text(path, option)
    st = _lstat(target)
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(
                f"{option} = {shown}: is {_kind(st.st_mode)}; outputs never replace or write "
                "through it"
            )
        if not overwrite:
            raise OutputError(f"{option} = {shown}: exists; pass --overwrite to replace it")
    _probe_dir(target.parent, option, shown)
    return target


def make_dirs(folder: Path) -> None:
    """Create missing folders with mode 0777 & ~umask (``os.makedirs`` honours the umask)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"output folder {folder}: a file is in the way") from None
    except OSError as exc:
        raise OutputError(f"output folder {folder}: cannot create ({exc.strerror})") from None


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write bytes so that the file is either absent/old or complete, never half-written.

    The mode is 0666 & ~umask. A symlink, directory or special file at ``path`` is refused
    (never replaced, never written through).
    """
    path = Path(path)
    st = _lstat(path)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputError(
            f"output {path}: is {_kind(st.st_mode)}; outputs never replace or write through it"
        )
    make_dirs(path.parent)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"output {path}: cannot write ({exc.strerror})") from None
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError) and is_disk_full(exc):
            raise DiskFull(f"output {path}: {disk_full_message(exc)}") from None
        raise
    return path


def is_disk_full(exc: BaseException) -> bool:
    """True for ``ENOSPC`` / ``EDQUOT`` (also an ``OSError(errno.ENOSPC)`` built with one arg)."""
    if not isinstance(exc, OSError):
        return False
    code = exc.errno if exc.errno is not None else (exc.args[0] if exc.args else None)
    return code in _DISK_FULL


def disk_full_message(exc: BaseException) -> str:
    """The one-line text of a full disk or quota: what happened and that nothing was replaced."""
    quota = getattr(exc, "errno", None) == errno.EDQUOT
    what = "disk quota exceeded (EDQUOT)" if quota else "no space left on the device (ENOSPC)"
    return (
        f"{what}; nothing was replaced and no partial file is left: "
        "free some space and run the command again"
    )


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Atomic text write (UTF-8)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_csv(path: str | Path, columns: Mapping[str, Sequence[float]]) -> Path:
    """Write equal-length columns as CSV (header = column names), atomically."""
    names = list(columns)
    lengths = {len(columns[n]) for n in names}
    if len(lengths) > 1:
        raise ValueError(f"columns: unequal lengths {sorted(lengths)}")
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(names)
    for row in zip(*(columns[n] for n in names)):
        writer.writerow([f"{float(v):.10g}" for v in row])
    return atomic_write_text(path, buf.getvalue())


# --------------------------------------------------------------------------- output folders


def _read_manifest(folder: Path) -> tuple[list[str], str | None] | None:
    """(files, kind) of a project-written folder's manifest; None if it has none."""
    try:  # one bounded read through one descriptor (a symlink, FIFO or device is refused unread)
        raw = read_input_bytes(folder / MARKER, "manifest", 1 << 20, follow=False)
        data = json.loads(raw.decode("utf-8"))
    except (ArtefactError, UnicodeDecodeError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or data.get("wing_env_output") != 1:
        return None
    files = data.get("files")
    if not isinstance(files, list) or not all(
        isinstance(f, str) and _ENTRY.fullmatch(f) and f not in _INTERNAL for f in files
    ):
        return None
    kind = data.get("kind")
    return list(files), kind if isinstance(kind, str) else None


def read_marker(folder: Path) -> list[str] | None:
    """The file names a project-written folder lists in its manifest; None if it has none.

    A manifest that is a symlink, unreadable or malformed counts as absent (the folder is then
    treated as a user's folder).
    """
    found = _read_manifest(folder)
    return None if found is None else found[0]


def read_marker_kind(folder: Path) -> str | None:
    """The ``kind`` a project-written folder's manifest records (None: no manifest or no kind)."""
    found = _read_manifest(folder)
    return None if found is None else found[1]


def check_folder_kind(folder: Path, kind: str, option: str, shown: str | None = None) -> None:
    """Refuse to write a ``kind`` output into a wing-env folder of another kind.

    A training run folder is never a report's target (nor the reverse), ``--overwrite`` or not:
    a writer replaces only the files of its own kind of folder.

    Raises
    ------
    OutputError
        The folder's manifest records another kind (or none).
    """
    found = _read_manifest(folder)
    if found is None or found[1] == kind:
        return
    other = f"a wing-env {found[1]} folder" if found[1] else "a wing-env folder of unknown kind"
    raise OutputError(
        f"{option} = {shown or folder}: is {other}, not {_article(kind)} {kind} folder; "
        "wing-env never writes one kind of output over another (--overwrite or not): "
        "choose another folder"
    )


def _article(word: str) -> str:
    """'an' before a vowel, else 'a' (a run folder, an episode-cache folder)."""
    return "an" if word[:1].lower() in "aeiou" else "a"


def write_marker(folder: Path, files: Sequence[str], kind: str) -> None:
    """Write (atomically) the manifest of a project-written folder.

    Every name must be one the manifest reader accepts (:data:`_ENTRY`): a manifest the reader
    then ignored would make the folder a user's, and its writer could never resume into it.
    """
    bad = [f for f in files if not _ENTRY.fullmatch(f) or f in _INTERNAL]
    if bad:
        raise RuntimeError(f"manifest of {folder}: names {bad[:3]} are not plain entry names")
    payload = {"wing_env_output": 1, "kind": kind, "files": sorted(set(files))}
    atomic_write_text(folder / MARKER, json.dumps(payload, indent=2) + "\n")


@dataclass(frozen=True)
class OutputFolder:
    """An output folder checked at argument time (see :func:`prepare_output_folder`).

    Attributes
    ----------
    path : Path
        Absolute folder path.
    state : {"absent", "empty", "ours", "foreign"}
        What exists there: nothing, an empty folder, a folder with the project's manifest, or a
        user's non-empty folder (only with ``overwrite``).
    owned : tuple of str
        Files the existing manifest lists (the only ones that may be replaced or removed).
    shown : str
        The path as the user wrote it (for messages).
    option : str
        The option it came from.
    kind : str, optional
        The kind of output it is checked for (:func:`check_folder_kind`).
    """

    path: Path
    state: str
    owned: tuple[str, ...]
    shown: str
    option: str
    kind: str | None = None


def prepare_output_folder(
    path: str | Path,
    *,
    overwrite: bool = False,
    option: str = "--out",
    kind: str | None = None,
    offers_overwrite: bool = True,
) -> OutputFolder:
    """Check, before any computation, that a report folder can be written without data loss.

    Parameters
    ----------
    path : str or Path
        The folder.
    overwrite : bool
        Allow writing into an existing non-empty folder that lacks the manifest (only the
        project's files are added; a clash with a user's file is still an error).
    option : str
        Option name for messages.
    kind : str, optional
        The kind of output to write (``report``, ``policy``, ``run``, ...): a wing-env folder
        of another kind is refused (:func:`check_folder_kind`).
    offers_overwrite : bool
        Whether the caller has an ``--overwrite`` to offer: the refusal of a user's folder
        suggests it only then (``export-policy``, ``report-docs`` and the episode cache have
        none).

    Raises
    ------
    OutputError
        The path is a file, symlink or special file; a user's non-empty folder without
        ``overwrite``; a wing-env folder of another kind; or not writable.
    """
    shown = os.fspath(path)
    folder = _check_path_text(path, option)
    st = _lstat(folder)
    if st is None:
        _probe_dir(folder.parent, option, shown)
        return OutputFolder(folder, "absent", (), shown, option, kind)
    if not stat.S_ISDIR(st.st_mode):
        raise OutputError(
            f"{option} = {shown}: is {_kind(st.st_mode)}, not a folder; outputs never replace it"
        )
    mst = _lstat(folder / MARKER)
    if mst is not None and not stat.S_ISREG(mst.st_mode):
        raise OutputError(
            f"{option} = {shown}: {MARKER} there is {_kind(mst.st_mode)}; outputs never replace it"
        )
    if kind is not None:
        check_folder_kind(folder, kind, option, shown)
    owned = read_marker(folder)
    if owned is not None:
        state = "ours"
    elif _is_empty(folder):
        state = "empty"
    elif overwrite:
        state = "foreign"
    else:
        hint = " or pass --overwrite (adds files, never replaces yours)" if offers_overwrite else ""
        raise OutputError(
            f"{option} = {shown}: exists and was not written by wing-env (no {MARKER}); "
            f"choose another folder{hint}"
        )
    _probe_dir(folder, option, shown)
    return OutputFolder(folder, state, tuple(owned or ()), shown, option, kind)


def _is_empty(folder: Path) -> bool:
    """No entry but (possibly) a lock file wing-env left there."""
    with os.scandir(folder) as it:
        return not any(e.name != LOCK for e in it)


def _clashes(folder: Path, names: Sequence[str], owned: set[str]) -> list[str]:
    """The entries of ``names`` in ``folder`` a writer may not replace, each with its reason.

    An entry wing-env did not write (not in ``owned``) or one that is no regular file.
    """
    clashes = []
    for name in names:
        st = _lstat(folder / name)
        if st is None:
            continue
        if name not in owned:
            clashes.append(f"{name} (not written by wing-env)")
        elif not stat.S_ISREG(st.st_mode):
            clashes.append(f"{name} ({_kind(st.st_mode)})")
    return clashes


def _commit_into(target: OutputFolder, tmp: Path, new: list[str], kind: str) -> None:
    """Move the new files from ``tmp`` into an existing folder, replacing only owned files."""
    folder = target.path
    check_folder_kind(folder, kind, target.option, target.shown)  # re-read: may have changed
    owned = set(read_marker(folder) or ())
    clashes = _clashes(folder, new, owned)
    if clashes:
        raise OutputError(
            f"{target.option} = {target.shown}: would replace "
            + ", ".join(clashes)
            + f"; nothing changed, the new output is in {tmp}"
        )
    write_marker(folder, sorted(owned | set(new)), kind)  # a kill midway leaves all listed
    for name in new:
        os.replace(tmp / name, folder / name)
    for name in sorted(owned - set(new)):
        p = folder / name
        st = _lstat(p)
        if st is not None and stat.S_ISREG(st.st_mode):
            p.unlink()
    write_marker(folder, new, kind)
    shutil.rmtree(tmp, ignore_errors=True)


def write_output_folder(
    target: OutputFolder, build: Callable[[Path], None], kind: str = "report"
) -> Path:
    """Build an output folder's files in a temporary folder, then move them into place.

    Parameters
    ----------
    target : OutputFolder
        From :func:`prepare_output_folder` (called at argument time).
    build : callable
        ``build(tmp_folder)`` writes plain files (no sub-folders) into ``tmp_folder``.
    kind : str
        Recorded in the manifest.

    Returns
    -------
    Path
        The folder.

    Notes
    -----
    An absent folder is created by one rename of the complete temporary folder. Into an existing
    folder, each file is renamed into place (each atomic); the manifest lists old and new files
    while they move, then the new ones; owned files the new output lacks are removed.
    """
    folder = target.path
    created: list[Path] = []  # parent folders this call creates (removed again on a failure)
    if target.state == "absent":
        created = _missing_folders(folder.parent)
        make_dirs(folder.parent)
        base = folder.parent
    else:
        base = folder
    with contextlib.ExitStack() as held:
        if target.state != "absent":  # the folder exists: lock it for the whole write
            held.enter_context(folder_lock(folder, target.option, target.shown))
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.tmp-", dir=base))
        except OSError as exc:
            _remove_empty(created)
            raise OutputError(
                f"{target.option} = {target.shown}: cannot write ({exc.strerror})"
            ) from None
        try:
            os.chmod(tmp, 0o777 & ~_umask())
            if target.state == "absent":  # the lock moves into place with the folder
                lock = held.enter_context(folder_lock(tmp, target.option, target.shown))
            build(tmp)
            new = []
            for entry in sorted(os.scandir(tmp), key=lambda e: e.name):
                if entry.name == LOCK:
                    continue
                if not entry.is_file(follow_symlinks=False) or not _ENTRY.fullmatch(entry.name):
                    raise RuntimeError(f"output builder wrote {entry.name!r}: plain files only")
                new.append(entry.name)
            if target.state == "absent":
                write_marker(tmp, new, kind)
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            held.close()  # the lock file goes before its folders
            _remove_empty(created)
            if is_disk_full(exc) or isinstance(exc, DiskFull):
                raise DiskFull(
                    f"{target.option} = {target.shown}: {disk_full_message(exc)}"
                ) from None
            raise
        # commit: on a clash nothing in the target changes and the complete output stays in tmp
        if target.state == "absent":
            if _lstat(folder) is not None:
                raise OutputError(
                    f"{target.option} = {target.shown}: appeared while computing; nothing "
                    f"changed, the new output is in {tmp}"
                )
            try:
                os.rename(tmp, folder)
                lock.moved(folder)
            except OSError as exc:  # another process created it between the check and here
                raise OutputError(
                    f"{target.option} = {target.shown}: appeared while computing "
                    f"({exc.strerror}); nothing changed, the new output is in {tmp}"
                ) from None
        else:
            _commit_into(target, tmp, new, kind)
    return folder


def _missing_folders(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, deepest first."""
    missing = []
    p = Path(folder)
    while _lstat(p) is None and p.parent != p:
        missing.append(p)
        p = p.parent
    return missing


def _remove_empty(folders: Sequence[Path]) -> None:
    """Remove the folders (deepest first) while they are empty: what a failed write created."""
    for p in folders:
        try:
            os.rmdir(p)
        except OSError:
            return


# --------------------------------------------------------------------------- locks

#: Locks this process holds: (st_dev, st_ino) of the lock file -> its FolderLock. A nested
#: ``folder_lock`` of the same folder in the same process is re-entrant (an ``flock`` on a second
#: open file would conflict with the first one).
_HELD: dict[tuple[int, int], FolderLock] = {}


@dataclass
class FolderLock:
    """A held folder lock: the open lock file, where it lies now, the nesting depth."""

    fd: int
    path: Path
    key: tuple[int, int]
    pid: int
    depth: int = 1

    def moved(self, folder: Path) -> None:
        """The locked folder was renamed to ``folder`` (the lock file moved with it)."""
        self.path = Path(folder) / LOCK


def _lock_holder(fd: int) -> str:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return ""
    return f" (pid {text})" if text.isdigit() else ""


def _same_file(path: Path, key: tuple[int, int]) -> bool:
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return (st.st_dev, st.st_ino) == key


def _acquire(folder: Path, option: str, shown: str) -> FolderLock:
    path = folder / LOCK
    flags = os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | getattr(os, "O_NOFOLLOW", 0)
    for _ in range(100):  # retried only while other processes remove their lock files
        try:
            fd = os.open(path, flags, 0o666 & ~_umask())
        except OSError as exc:
            if is_disk_full(exc):
                raise DiskFull(f"{option} = {shown}: {disk_full_message(exc)}") from None
            raise OutputError(
                f"{option} = {shown}: cannot create its lock file {LOCK} ({exc.strerror}); "
                "outputs never write through a symlink or special file"
            ) from None
        st = os.fstat(fd)
        key = (st.st_dev, st.st_ino)
        held = _HELD.get(key)
        if held is not None and held.pid == os.getpid():
            os.close(fd)
            held.depth += 1
            return held
        if not stat.S_ISREG(st.st_mode):
            os.close(fd)
            raise OutputError(f"{option} = {shown}: its lock file {LOCK} is {_kind(st.st_mode)}")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = _lock_holder(fd)
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputError(
                    f"{option} = {shown}: in use by another wing-env process{holder}; wait "
                    "for it to finish or choose another folder"
                ) from None
            raise OutputError(f"{option} = {shown}: cannot lock ({exc.strerror})") from None
        if not _same_file(path, key):  # its holder removed it as we opened it: a stale inode
            os.close(fd)
            continue
        try:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        except OSError:
            pass  # the pid is only for the message
        lock = FolderLock(fd, path, key, os.getpid())
        _HELD[key] = lock
        return lock
    raise OutputError(f"{option} = {shown}: cannot lock (its lock file keeps changing)")


def _release(lock: FolderLock) -> None:
    lock.depth -= 1
    if lock.depth > 0:
        return
    _HELD.pop(lock.key, None)
    try:
        if _same_file(lock.path, lock.key):  # removed while still locked: no stale lock file
            os.unlink(lock.path)
    except OSError:
        pass
    finally:
        os.close(lock.fd)  # releases the flock


@contextlib.contextmanager
def folder_lock(
    folder: str | Path, option: str = "output folder", shown: str | None = None
) -> Iterator[FolderLock]:
    """Hold an exclusive, non-blocking lock on an existing output folder while writing it.

    The lock is ``fcntl.flock`` on the file :data:`LOCK` in the folder (mode 0666 & ~umask,
    never followed if it is a symlink), removed again while still locked when the block ends
    (a process that opened the removed file sees that and retries on the new one). A killed
    process's lock is released by the kernel; the file it leaves is taken over. Re-entrant
    within one process.

    Raises
    ------
    OutputError
        Another process holds the lock (one line naming the folder and the holder's pid), or
        the lock file cannot be created.
    """
    folder = Path(folder)
    lock = _acquire(folder, option, shown or os.fspath(folder))
    try:
        yield lock
    finally:
        _release(lock)


# --------------------------------------------------------------------------- distinct outputs


def _identity(path: Path) -> tuple[str, tuple[int, int] | None]:
    """(realpath, (st_dev, st_ino) or None if absent) of a path, following symlinked folders."""
    real = os.path.realpath(path)
    try:
        st = os.stat(real)
    except OSError:
        return real, None
    return real, (st.st_dev, st.st_ino)


def check_distinct_outputs(paths: Mapping[str, str | Path | None]) -> None:
    """Refuse two outputs (or an output and an input) that are one file.

    Parameters
    ----------
    paths : mapping
        Option name (as shown, e.g. ``"--csv"``) -> path; None entries are skipped.
        Compared by ``os.path.realpath`` (a symlinked folder on the way is followed) and, for
        existing files, by ``st_dev``/``st_ino`` (hard links, bind mounts).

    Raises
    ------
    OutputError
        Naming both options.
    """
    seen_real: dict[str, str] = {}
    seen_ino: dict[tuple[int, int], str] = {}
    for option, path in paths.items():
        if path is None or os.fspath(path) == "":
            continue
        real, ino = _identity(Path(path))
        other = seen_real.get(real) or (seen_ino.get(ino) if ino is not None else None)
        if other is not None:
            raise OutputError(
                f"{option} = {os.fspath(path)}: the same file as {other} (through a symlink or "
                "link); choose distinct paths"
            )
        seen_real[real] = option
        if ino is not None:
            seen_ino[ino] = option


def check_no_clash(target: OutputFolder, names: Sequence[str]) -> None:
    """Before any work: none of the files an output will write is a user's file in its folder.

    ``names`` are the entries the writer will create in ``target`` (files or sub-folders).
    In a folder the project wrote, listed names are fine; anything else that exists is a
    clash (one line, naming each), as :func:`write_output_folder` would find after the work.
    """
    if target.state == "absent":
        return
    clashes = _clashes(target.path, sorted(set(names)), set(read_marker(target.path) or ()))
    if clashes:
        raise OutputError(
            f"{target.option} = {target.shown}: would replace "
            + ", ".join(clashes)
            + "; nothing was computed: move them or choose another folder"
        )


# --------------------------------------------------------------------------- owned files


def prepare_owned_folder(
    path: str | Path, names: Sequence[str], kind: str, option: str
) -> OutputFolder:
    """Check and create a folder of ``kind`` whose files are written one by one (a cache).

    The folder follows :func:`prepare_output_folder` (a symlink, a user's non-empty folder or a
    folder of another kind is refused) and ``names`` must not be a user's files there
    (:func:`check_no_clash`). Lock it (:func:`folder_lock`), then :func:`own_files` lists the
    names in its manifest before any is written, so a killed writer leaves only listed files.
    """
    target = prepare_output_folder(path, option=option, kind=kind, offers_overwrite=False)
    check_no_clash(target, names)
    make_dirs(target.path)
    st = _lstat(target.path)
    if st is None or not stat.S_ISDIR(st.st_mode):
        raise OutputError(f"{option} = {target.shown}: not a folder")
    return OutputFolder(target.path, "ours", target.owned, target.shown, option, kind)


def own_files(target: OutputFolder, names: Sequence[str]) -> None:
    """Add ``names`` to the manifest of ``target`` (hold its lock): they may then be written.

    Re-checks the kind and that none of them became a user's file meanwhile.
    """
    check_folder_kind(target.path, target.kind or "", target.option, target.shown)
    check_no_clash(target, names)
    owned = set(read_marker(target.path) or ())
    write_marker(target.path, sorted(owned | set(names)), target.kind or "")


# --------------------------------------------------------------------------- safe readers
#
# Every file the project loads is read once, through one file descriptor, into memory: the
# descriptor's fstat must say "regular file" (a device, FIFO or socket is refused before a byte is
# read, and a FIFO's open does not block) and its size must be within the caller's bound, which
# the read itself enforces again (a file that grows meanwhile is refused). What is checked is
# then what is used: callers parse, validate and load from these bytes, never from the path again.
#
# Archives (zip, npz) are checked from their declared sizes before anything is decompressed or
# allocated: the central directory's member count and size, each member's declared uncompressed
# size (their sum against a bound), the compression method (stored or deflate: the only ones whose
# decompression zipfile bounds per read), and for npy members the header's shape x dtype against
# the member's size. Members are then read in bounded chunks, so a member that inflates beyond its
# declared size never does so in memory, and zipfile checks each CRC.

#: The most bytes one input file may declare (uncompressed) where the caller states no tighter
#: bound (a model archive, an evaluation log) [bytes]; see docs/reliability.md.
MEMORY_BUDGET = 1 << 30
_CHUNK = 1 << 20
_ZIP_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
_EOCD = b"PK\x05\x06"
_ZIP64_LOCATOR = b"PK\x06\x07"


def size_text(n: int) -> str:
    """A byte count for messages, short for any size: ``1536`` -> ``'1.5 KiB (1536 bytes)'``."""
    n = int(n)
    if n < 1024:
        return f"{n} bytes"
    if n.bit_length() > 1000:
        return f"about 2^{n.bit_length() - 1} bytes"
    units = ("KiB", "MiB", "GiB", "TiB", "PiB", "EiB")
    k = min(len(units), (n.bit_length() - 1) // 10)
    value = n / float(1 << (10 * k))
    shown = f"{value:.3g}" if value < 1e4 else f"{value:.3e}"
    return f"{shown} {units[k - 1]}" + (f" ({n} bytes)" if n < 10**15 else "")


def read_input_bytes(
    path: str | Path,
    what: str,
    limit: int,
    *,
    follow: bool = True,
    hint: str = "",
    error: type[ConfigError] = ArtefactError,
) -> bytes:
    """Read a whole input file once, through one descriptor, refusing anything but a bounded file.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What it is, for messages (``"model file"``).
    limit : int
        Most bytes it may hold [bytes].
    follow : bool
        Follow a symlink at ``path`` (False: a symlink is refused, ``O_NOFOLLOW``).
    hint : str
        Appended to the "not found" message.
    error : type
        The exception class raised (one line naming ``what``, the path and the bound).

    Returns
    -------
    bytes
        The content, exactly as checked (the caller uses these bytes, never the path again).

    Notes
    -----
    The file is opened with ``O_NONBLOCK`` (a FIFO's open does not wait for a writer) and
    ``fstat`` of the open descriptor decides: a device (``/dev/zero``), FIFO, socket or directory
    is refused before reading, as is a regular file larger than ``limit``; the read stops after
    ``limit + 1`` bytes, so a file that grows while being read is refused too.
    """
    where = f"{what} {path}"
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise error(f"{where}: not found{hint}") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow:
            raise error(f"{where}: not a regular file (a symlink)") from None
        raise error(f"{where}: cannot read ({exc.strerror})") from None
    except ValueError as exc:  # an embedded NUL byte
        raise error(f"{where}: cannot read ({exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{where}: not a regular file ({_kind(st.st_mode)})")
        if st.st_size > limit:
            raise error(f"{where}: {size_text(st.st_size)}, more than {size_text(limit)}")
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while True:
            block = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not block:
                break
            chunks.append(block)
            total += len(block)
            if total > limit:
                raise error(f"{where}: grew beyond {size_text(limit)} while read")
    except OSError as exc:
        raise error(f"{where}: cannot read ({exc.strerror})") from None
    finally:
        os.close(fd)
    return b"".join(chunks)


def _zip_directory(raw: bytes, where: str, max_members: int) -> None:
    """Refuse an archive whose end record declares more than ``max_members`` members.

    Checked on the bytes before ``zipfile`` builds one object per member (a crafted central
    directory of millions of members would take gigabytes).
    """
    at = raw.rfind(_EOCD, max(0, len(raw) - (22 + 0xFFFF)))
    if at < 0 or len(raw) < at + 22:
        raise ArtefactError(f"{where}: corrupt or truncated (not a zip archive)")
    count = int.from_bytes(raw[at + 10 : at + 12], "little")
    cd_size = int.from_bytes(raw[at + 12 : at + 16], "little")
    loc = at - 20
    if loc >= 0 and raw[loc : loc + 4] == _ZIP64_LOCATOR:
        rec = int.from_bytes(raw[loc + 8 : loc + 16], "little")
        body = raw[rec : rec + 56]
        if len(body) == 56 and body[:4] == b"PK\x06\x06":
            count = max(count, int.from_bytes(body[32:40], "little"))
            cd_size = max(cd_size, int.from_bytes(body[40:48], "little"))
    if count > max_members or cd_size > max_members * (46 + 1024):
        raise ArtefactError(
            f"{where}: the archive declares {count} members ({size_text(cd_size)} of directory), "
            f"at most {max_members} allowed"
        )


def open_zip(raw: bytes, where: str, *, limit: int, max_members: int = 64) -> zipfile.ZipFile:
    """A zip archive in memory, checked from its declared sizes before anything is decompressed.

    Parameters
    ----------
    raw : bytes
        The archive (from :func:`read_input_bytes`).
    where : str
        For messages (``"model file runs/x/model.zip"``).
    limit : int
        Most bytes all members may declare uncompressed together [bytes].
    max_members : int
        Most members.

    Returns
    -------
    zipfile.ZipFile
        Open on ``io.BytesIO(raw)``; read members with :func:`read_member`.

    Raises
    ------
    ArtefactError
        Too many members, a total declared size above ``limit``, an encrypted member or one
        compressed otherwise than stored/deflate, a corrupt directory (one line).
    """
    _zip_directory(raw, where, max_members)
    try:
        zf = zipfile.ZipFile(io.BytesIO(raw))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, ValueError) as exc:
        raise ArtefactError(f"{where}: corrupt or truncated ({first_line(exc)})") from None
    try:
        infos = zf.infolist()
        if len(infos) > max_members:
            raise ArtefactError(f"{where}: {len(infos)} members, at most {max_members} allowed")
        total = sum(i.file_size for i in infos)
        if total > limit:
            raise ArtefactError(
                f"{where}: members declare {size_text(total)} uncompressed, more than "
                f"{size_text(limit)}"
            )
        for i in infos:
            if i.compress_type not in _ZIP_METHODS or i.flag_bits & 0x1:
                raise ArtefactError(
                    f"{where}: member {i.filename!r} is encrypted or compressed with method "
                    f"{i.compress_type} (allowed: stored, deflate)"
                )
    except BaseException:
        zf.close()
        raise
    return zf


def read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, where: str) -> bytes:
    """One member, read in bounded chunks: never more than its declared size, CRC checked."""
    parts, total = [], 0
    try:
        with zf.open(info) as fh:
            while True:
                block = fh.read(_CHUNK)
                if not block:
                    break
                total += len(block)
                parts.append(block)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as exc:
        raise ArtefactError(
            f"{where}: member {info.filename!r} corrupt or truncated ({first_line(exc)})"
        ) from None
    if total != info.file_size:
        raise ArtefactError(
            f"{where}: member {info.filename!r} holds {total} bytes, declares {info.file_size}"
        )
    return b"".join(parts)


def read_zip_members(
    raw: bytes, where: str, *, limit: int, max_members: int = 64
) -> dict[str, bytes]:
    """Every member of a zip archive in memory (:func:`open_zip`'s checks, then bounded reads)."""
    with open_zip(raw, where, limit=limit, max_members=max_members) as zf:
        infos = zf.infolist()
        names = [i.filename for i in infos]
        if len(set(names)) != len(names):
            raise ArtefactError(f"{where}: duplicate member names")
        return {i.filename: read_member(zf, i, where) for i in infos}


def stored_zip(members: Mapping[str, bytes]) -> bytes:
    """A zip archive (stored, no compression) of checked members, to hand a loader as bytes.

    A loader given this archive reads exactly the validated content: nothing it decompresses can
    differ from, or be larger than, what was checked.
    """
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


@dataclass(frozen=True)
class NpyHeader:
    """An npy member's declared array (checked against the member's size).

    Attributes
    ----------
    shape : tuple of int
        Declared shape.
    dtype : numpy.dtype
        Declared dtype (a number or bool type; never an object dtype).
    nbytes : int
        ``prod(shape) * itemsize`` [bytes]: what reading it allocates.
    """

    shape: tuple[int, ...]
    dtype: object
    nbytes: int


class NpzArchive:
    """An ``.npz`` archive in memory whose arrays are checked before any is allocated.

    Parameters
    ----------
    raw : bytes
        The archive (from :func:`read_input_bytes`).
    where : str
        For messages.
    limit : int
        Most bytes its members may declare together [bytes] (:func:`open_zip`).
    max_members : int
        Most arrays.

    Attributes
    ----------
    headers : dict of str to NpyHeader
        Each array's declared shape and dtype, by name (without ``.npy``), read from the npy
        headers only. A header whose ``shape x dtype`` is not the member's size, an object (pickle)
        dtype, a structured or zero-size dtype: one-line :class:`ArtefactError` here, before any
        array is read. Callers compare :attr:`headers` with what they expect, then :meth:`read`.
    """

    def __init__(self, raw: bytes, where: str, *, limit: int, max_members: int = 64) -> None:
        import numpy as np

        self.where = where
        self._zf = open_zip(raw, where, limit=limit, max_members=max_members)
        self._infos: dict[str, zipfile.ZipInfo] = {}
        self.headers: dict[str, NpyHeader] = {}
        try:
            for info in self._zf.infolist():
                name = info.filename
                if not name.endswith(".npy") or name[:-4] in self._infos:
                    raise ArtefactError(f"{where}: member {name!r} is not one .npy array")
                self._infos[name[:-4]] = info
                self.headers[name[:-4]] = self._header(info, np)
        except BaseException:
            self._zf.close()
            raise

    def _header(self, info: zipfile.ZipInfo, np) -> NpyHeader:
        fmt = np.lib.format
        where = f"{self.where}: array {info.filename[:-4]!r}"
        try:
            with self._zf.open(info) as fh:
                version = fmt.read_magic(fh)
                if version == (1, 0):
                    shape, _fortran, dtype = fmt.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, _fortran, dtype = fmt.read_array_header_2_0(fh)
                else:
                    raise ArtefactError(f"{where}: npy format version {version}, allowed 1.0, 2.0")
                offset = fh.tell()
        except ArtefactError:
            raise
        except (ValueError, OSError, EOFError, zipfile.BadZipFile, TypeError) as exc:
            raise ArtefactError(f"{where}: corrupt header ({first_line(exc)})") from None
        if dtype.hasobject:
            raise ArtefactError(f"{where}: holds pickled objects; refusing to unpickle them")
        if dtype.kind not in "biuf" or dtype.itemsize == 0:
            raise ArtefactError(f"{where}: dtype {dtype}: only numbers and booleans are read")
        count = 1
        for n in shape:
            count *= int(n)
        nbytes = count * dtype.itemsize
        if nbytes != info.file_size - offset:
            raise ArtefactError(
                f"{where}: declares {dtype}{list(shape)}, {size_text(nbytes)}; the member holds "
                f"{size_text(max(info.file_size - offset, 0))}"
            )
        return NpyHeader(tuple(int(n) for n in shape), dtype, nbytes)

    def read(self, name: str):
        """The array ``name`` (no pickle; read in bounded chunks, CRC checked)."""
        import numpy as np

        info = self._infos[name]
        try:
            with self._zf.open(info) as fh:
                arr = np.lib.format.read_array(fh, allow_pickle=False)
                if fh.read(1):
                    raise ValueError("data after the array")
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise ArtefactError(
                f"{self.where}: array {name!r} corrupt or truncated ({first_line(exc)})"
            ) from None
        return arr

    def close(self) -> None:
        """Close the archive."""
        self._zf.close()

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_npz(
    raw: bytes,
    where: str,
    *,
    limit: int = MEMORY_BUDGET,
    names: Sequence[str] | None = None,
) -> dict[str, object]:
    """All arrays of an ``.npz`` in memory (:class:`NpzArchive`'s checks first).

    ``names``: the exact set of arrays the archive must hold (a one-line error naming the missing
    and unexpected ones otherwise), checked before any array is read.
    """
    with NpzArchive(raw, where, limit=limit) as npz:
        if names is not None and set(npz.headers) != set(names):
            missing, extra = (
                sorted(set(names) - set(npz.headers)),
                sorted(set(npz.headers) - set(names)),
            )
            raise ArtefactError(
                f"{where}: arrays missing {missing or 'none'}, unexpected {extra or 'none'}"
            )
        return {k: npz.read(k) for k in npz.headers}
