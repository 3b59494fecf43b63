"""Compare two benchmark results.json files apart from their resume bookkeeping.

    python scripts/compare_results.py results/standard/results.json other/standard/results.json
    python scripts/compare_results.py A B --record results/standard/resume-check.json

(``results/standard-v1/resume-check.json`` is the record of this check on the v1 run.)

Exit 0 and "identical" when every record and statistic agrees bit for bit (a killed and
resumed run against an uninterrupted one, or a rerun on the same machine); else exit 1 and
the first differing paths (:mod:`agents.benchmark.compare`). ``--record`` also writes a JSON record
of the check: each file's sha256 without the bookkeeping, and how its training runs were
obtained (reused, retrained after an interruption).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.benchmark.compare import (
    bookkeeping,
    canonical_sha256,
    differences,
    read_results,
    without_resume_flags,
)
from wing_env.report.io import atomic_write_text


def main() -> int:
    """Compare the two files given on the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("first")
    p.add_argument("second")
    p.add_argument("--limit", type=int, default=20, help="differences shown at most")
    p.add_argument("--record", type=Path, help="write a JSON record of the check here")
    a = p.parse_args()
    try:
        raw = [read_results(f) for f in (a.first, a.second)]
    except ValueError as exc:
        p.error(str(exc))
    one, two = (without_resume_flags(d) for d in raw)
    diff = differences(one, two, a.limit)
    if a.record is not None:
        rec = {
            "command": " ".join(["python scripts/compare_results.py", *sys.argv[1:]]),
            "identical": not diff,
            "differences": diff,
            "files": [
                {"path": str(f), "sha256_without_bookkeeping": canonical_sha256(d)} | bookkeeping(d)
                for f, d in zip((a.first, a.second), raw)
            ],
        }
        atomic_write_text(a.record, json.dumps(rec, indent=1) + "\n")
    if not diff:
        print("identical apart from the resume bookkeeping")
        return 0
    print(f"differ (first {len(diff)}):")
    for line in diff:
        print("  " + line)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
