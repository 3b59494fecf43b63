"""How long a benchmark run took: the ``wall-time.json`` record beside its ``results.json``.

``results.json`` holds no clock times (a killed and resumed run must give the same file as an
uninterrupted one, :mod:`agents.benchmark.compare`). The wall time of a committed run is
measured outside it, by the shell that ran it, and recorded next to it by
``scripts/record_wall_time.py``; ``wing-env report-docs`` states it in the docs section when
the record is there, so no doc carries a hand-typed time.

    >>> rec = wall_time_record("wing-env benchmark --name standard", 0, 5400, cpu="x", cores=2)
    >>> wall_time_sentence(rec)
    'Wall time: 90.0 min (5400 s) on 2 cores (x), `wing-env benchmark --name standard`.'
"""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path
from typing import Any

__all__ = ["WALL_TIME_FILE", "read_wall_time", "wall_time_record", "wall_time_sentence"]

#: File name of the record, in the benchmark's output folder.
WALL_TIME_FILE = "wall-time.json"

_KEYS = {"command": str, "start_utc": str, "end_utc": str, "wall_s": int, "cpu": str, "cores": int}


def _utc(epoch: int) -> str:
    return dt.datetime.fromtimestamp(epoch, dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _cpu_model() -> str:
    from wing_env.envs.bench import machine_info

    return str(machine_info(None)["cpu"])


def wall_time_record(
    command: str, start: int, end: int, *, cpu: str | None = None, cores: int | None = None
) -> dict[str, Any]:
    """The record of one run's wall time.

    Parameters
    ----------
    command : str
        The command that was timed.
    start, end : int
        Its start and end, seconds since the epoch (``date +%s``) [s].
    cpu : str, optional
        The processor (default: this machine's, from ``/proc/cpuinfo``).
    cores : int, optional
        Its core count (default: ``os.cpu_count()``).

    Raises
    ------
    ValueError
        ``end`` before ``start``, or a negative time (the field and the value).
    """
    for name, v in (("start", start), ("end", end)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"{name} = {v!r}: must be seconds since the epoch (an int >= 0)")
    if end < start:
        raise ValueError(f"end = {end}: must be >= start = {start}")
    return {
        "command": command,
        "start_utc": _utc(start),
        "end_utc": _utc(end),
        "wall_s": end - start,
        "cpu": cpu if cpu is not None else _cpu_model(),
        "cores": cores if cores is not None else (os.cpu_count() or 1),
    }


def read_wall_time(folder: str | Path) -> dict[str, Any] | None:
    """The ``wall-time.json`` of a benchmark folder (None: there is none).

    Raises
    ------
    ValueError
        A record that is not JSON or lacks a field or has the wrong type (one line).
    """
    from wing_env.report.io import read_json

    path = Path(folder) / WALL_TIME_FILE
    if not os.path.lexists(path):
        return None
    data = read_json(path, "wall-time record")
    if not isinstance(data, dict):
        raise ValueError(f"wall-time record {path}: not a JSON object")
    for key, kind in _KEYS.items():
        v = data.get(key)
        if isinstance(v, bool) or not isinstance(v, kind):
            raise ValueError(f"wall-time record {path}: {key} = {v!r}: must be a {kind.__name__}")
    if data["wall_s"] < 0 or data["cores"] < 1:
        raise ValueError(f"wall-time record {path}: wall_s >= 0 and cores >= 1 required")
    return data


def wall_time_sentence(rec: dict[str, Any]) -> str:
    """One sentence for the docs: minutes, seconds, cores, processor, command."""
    return (
        f"Wall time: {rec['wall_s'] / 60:.1f} min ({rec['wall_s']} s) on {rec['cores']} cores "
        f"({rec['cpu']}), `{rec['command']}`."
    )
