"""Record how long a benchmark run took, beside its results (``wall-time.json``).

    s=$(date +%s); wing-env benchmark --name standard --out results; e=$(date +%s)
    python scripts/record_wall_time.py --segment $s $e \
        --command "wing-env benchmark --name standard --out results" \
        --record results/standard/wall-time.json

Each ``--segment START END`` is the shell's clock around one execution of the command (seconds
since the epoch); a run that was killed and started again gives one segment per start, and
its wall time is their sum. The record adds the processor and core count of this machine;
``wing-env report-docs`` states it in the docs section (:mod:`agents.benchmark.wall_time`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agents.benchmark.wall_time import wall_time_record
from wing_env.report.io import atomic_write_text


def main() -> int:
    """Write the record named on the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--segment",
        nargs=2,
        type=int,
        action="append",
        required=True,
        metavar=("START", "END"),
        help="one execution's start and end, seconds since the epoch (repeat per restart)",
    )
    p.add_argument("--command", required=True, help="the command that was timed")
    p.add_argument("--record", type=Path, required=True, help="the wall-time.json to write")
    a = p.parse_args()
    try:
        rec = wall_time_record(a.command, [tuple(x) for x in a.segment])
    except ValueError as exc:
        p.error(str(exc))
    atomic_write_text(a.record, json.dumps(rec, indent=1) + "\n")
    print(f"{a.record}: {rec['wall_s']} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
