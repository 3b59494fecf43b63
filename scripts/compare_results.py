"""Compare two benchmark results.json files apart from their resume bookkeeping.

    python scripts/compare_results.py results/standard/results.json other/standard/results.json

Exit 0 and "identical" when every record and statistic agrees bit for bit (a killed and
resumed run against an uninterrupted one, or a rerun on the same machine); else exit 1 and
the first differing paths (:mod:`agents.reproduce`).
"""

from __future__ import annotations

import argparse

from agents.reproduce import differences, read_results, without_resume_flags


def main() -> int:
    """Compare the two files given on the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("first")
    p.add_argument("second")
    p.add_argument("--limit", type=int, default=20, help="differences shown at most")
    a = p.parse_args()
    try:
        one, two = (without_resume_flags(read_results(f)) for f in (a.first, a.second))
    except ValueError as exc:
        p.error(str(exc))
    diff = differences(one, two, a.limit)
    if not diff:
        print("identical apart from the resume bookkeeping")
        return 0
    print(f"differ (first {len(diff)}):")
    for line in diff:
        print("  " + line)
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
