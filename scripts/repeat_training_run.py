"""Train a benchmark's training run again from its recorded settings: the same policy, bit for bit?

    python scripts/repeat_training_run.py runs/standard/ppo-servo-seed8000 --scratch runs/repeat \
        --record results/standard/retrain-check.json

A killed benchmark trains an unfinished run again from its first step (it does not resume a
checkpoint), so its resumed results equal an uninterrupted run's only if a training run is a
pure function of its settings on one machine. This script checks that for given run folders:
it rebuilds each run's task from its ``run.json`` (algorithm, scenario, seed, cap, envs,
callback evaluations, plateau criterion), trains it in ``--scratch`` through the benchmark's own
task (:func:`agents.benchmark.tasks.run_train_task`) and compares the exported policies
(``policy.npz``, ``policy.json``) and the ``convergence.json`` byte for byte. Exit 0 when every
run repeats exactly. ``--record`` writes the result as JSON.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

from agents.benchmark.tasks import TrainTask, run_train_task
from agents.learned.run_folder import read_run_settings
from wing_env.report.io import atomic_write_text

#: The files of a run compared byte for byte (relative to the run folder).
COMPARED = ("policy/policy.npz", "policy/policy.json", "convergence.json")


def _sha(path: Path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def task_of(run: Path, scratch: Path) -> TrainTask:
    """The benchmark task that trained ``run``, writing into ``scratch / run.name``."""
    s = read_run_settings(run)
    if s is None:
        raise ValueError("no run.json (not a training run folder)")
    plateau = s.get("plateau") or {}
    return TrainTask(
        algo=s["algo"],
        scenario=s["scenario"],
        seed=s["seed"],
        timesteps=s["timesteps"],
        out=str(scratch / run.name),
        eval_episodes=s["eval_episodes"],
        eval_freq=s["eval_freq"],
        n_envs=s["n_envs"],
        env_id=s["env_id"],
        plateau_fraction=plateau.get("fraction"),
        min_timesteps=plateau.get("min_timesteps"),
    )


def main() -> int:
    """Repeat the runs named on the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="training run folders of a benchmark")
    p.add_argument("--scratch", type=Path, required=True, help="where the repeats are trained")
    p.add_argument("--record", type=Path, help="write a JSON record of the check here")
    a = p.parse_args()
    rows = []
    for run in a.runs:
        try:
            task = task_of(run, a.scratch)
        except (ValueError, KeyError) as exc:
            p.error(f"{run}: {exc}")
        if Path(task.out).exists():
            p.error(f"--scratch: {task.out} exists; a repeat trains into a new folder")
        t0 = time.perf_counter()
        run_train_task(task)
        wall = time.perf_counter() - t0
        files = {f: (_sha(run / f), _sha(Path(task.out) / f)) for f in COMPARED}
        same = all(x is not None and x == y for x, y in files.values())
        rows.append(
            {
                "run": str(run),
                "repeat": task.out,
                "identical": same,
                "wall_s": round(wall, 1),
                "sha256": {f: {"run": x, "repeat": y} for f, (x, y) in files.items()},
            }
        )
        print(f"{run}: {'identical' if same else 'DIFFERS'} ({wall:.0f} s)")
    ok = all(r["identical"] for r in rows)
    if a.record is not None:
        cmd = " ".join(["python scripts/repeat_training_run.py", *sys.argv[1:]])
        rec = {"command": cmd, "identical": ok, "runs": rows}
        atomic_write_text(a.record, json.dumps(rec, indent=1) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
