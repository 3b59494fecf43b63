"""Record how long a benchmark run took, beside its results (``wall-time.json``).

    s=$(date +%s); wing-env benchmark --name standard --out results; e=$(date +%s)
    python scripts/record_wall_time.py --start $s --end $e \
        --command "wing-env benchmark --name standard --out results" \
        --record results/standard/wall-time.json

The start and end are the shell's clock around the command (seconds since the epoch); the
record adds the processor and core count of this machine. ``wing-env report-docs`` states it
in the docs section (:mod:`agents.benchmark.wall_time`).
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
    p.add_argument("--start", type=int, required=True, help="start, seconds since the epoch")
    p.add_argument("--end", type=int, required=True, help="end, seconds since the epoch")
    p.add_argument("--command", required=True, help="the command that was timed")
    p.add_argument("--record", type=Path, required=True, help="the wall-time.json to write")
    a = p.parse_args()
    try:
        rec = wall_time_record(a.command, a.start, a.end)
    except ValueError as exc:
        p.error(str(exc))
    atomic_write_text(a.record, json.dumps(rec, indent=1) + "\n")
    print(f"{a.record}: {rec['wall_s']} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
