"""How long a benchmark run took: the ``wall-time.json`` record beside its ``results.json``.

``results.json`` holds no clock times (a killed and resumed run must give the same file as an
uninterrupted one, :mod:`agents.benchmark.compare`). The wall time of a committed run is
measured outside it, by the shell that ran it, and recorded next to it by
``scripts/record_wall_time.py``; ``wing-env report-docs`` states it in the docs section when
the record is there, so no doc carries a hand-typed time.

    >>> rec = wall_time_record("wing-env benchmark", [(0, 5400)], cpu="x", cores=2)
    >>> wall_time_sentence(rec)
    'Wall time: 90.0 min (5400 s) on 2 cores (x), `wing-env benchmark`.'

A run killed and started again is timed in segments, one per start of the command; its wall
time is their sum (the time between them, when nothing ran, is not counted) and the sentence
says how many there were.
"""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["WALL_TIME_FILE", "read_wall_time", "wall_time_record", "wall_time_sentence"]

#: File name of the record, in the benchmark's output folder.
WALL_TIME_FILE = "wall-time.json"

_KEYS = {
    "command": str,
    "start_utc": str,
    "end_utc": str,
    "segments": int,
    "wall_s": int,
    "cpu": str,
    "cores": int,
}


def _utc(epoch: int) -> str:
    return dt.datetime.fromtimestamp(epoch, dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _cpu_model() -> str:
    from wing_env.envs.bench import machine_info

    return str(machine_info(None)["cpu"])


def wall_time_record(
    command: str,
    segments: Sequence[tuple[int, int]],
    *,
    cpu: str | None = None,
    cores: int | None = None,
) -> dict[str, Any]:
    """The record of one run's wall time.

    Parameters
    ----------
    command : str
        The command that was timed.
    segments : sequence of (int, int)
        Start and end of each execution of the command, seconds since the epoch
        (``date +%s``), in order: one for an uninterrupted run, one more per kill and
        restart [s].
    cpu : str, optional
        The processor (default: this machine's, from ``/proc/cpuinfo``).
    cores : int, optional
        Its core count (default: ``os.cpu_count()``).

    Raises
    ------
    ValueError
        No segment, a segment that ends before it starts or before the previous one ends, a
        time that is not an int >= 0 (the field and the value).
    """
    if not segments:
        raise ValueError("segments = []: at least one (start, end) is required")
    last_end = 0
    for i, seg in enumerate(segments):
        start, end = seg
        for name, v in (("start", start), ("end", end)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(
                    f"segment {i} {name} = {v!r}: must be seconds since the epoch (an int >= 0)"
                )
        if end < start or start < last_end:
            raise ValueError(
                f"segment {i} = ({start}, {end}): must start after the previous end "
                f"({last_end}) and end after its start"
            )
        last_end = end
    return {
        "command": command,
        "start_utc": _utc(segments[0][0]),
        "end_utc": _utc(segments[-1][1]),
        "segments": len(segments),
        "wall_s": sum(end - start for start, end in segments),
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
    if data["wall_s"] < 0 or data["cores"] < 1 or data["segments"] < 1:
        raise ValueError(
            f"wall-time record {path}: wall_s >= 0, cores >= 1 and segments >= 1 required"
        )
    return data


def wall_time_sentence(rec: dict[str, Any], source: str | None = None) -> str:
    """One sentence for the docs: minutes, seconds, segments, cores, processor, command.

    ``source``: the record's file name, cited at the end of the sentence.
    """
    n = rec["segments"]
    again = "once" if n == 2 else f"{n - 1} times"
    parts = f", in {n} segments: killed and started again {again}" if n > 1 else ""
    cite = f" (`{source}`)" if source else ""
    return (
        f"Wall time: {rec['wall_s'] / 60:.1f} min ({rec['wall_s']} s{parts}) on "
        f"{rec['cores']} cores ({rec['cpu']}), `{rec['command']}`{cite}."
    )
