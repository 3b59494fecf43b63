"""A learned controller trained its whole budget against the benchmark's runs of the same seeds.

    for S in 0 1000 2000 3000 4000; do
      wing-env train --algo td3 --scenario gust --seed $S --out runs/td3-full/td3-gust-seed$S
      wing-env evaluate --controller td3 --model runs/td3-full/td3-gust-seed$S --scenario gust \
          --episodes 30 --seed 2000000 --json > runs/td3-full/eval-seed$S.json
    done
    python scripts/full_budget_check.py results/standard/results.json --algo td3 --scenario gust \
        --eval 0=runs/td3-full/eval-seed0.json ... --record docs/tuning/v2/td3-gust-full-budget.json

The benchmark's runs train to a plateau and may stop from a quarter of their cap; the runs
here train the config's whole budget with no plateau stop (``wing-env train`` without
``--until-plateau``), from the same training seeds, scored on the same benchmark episodes. The
record gives, per training seed, where the benchmark's run stopped and each run's IQM
efficacy, and the IQM efficacy [95 % CI] of both sets over training seeds x episodes
(:func:`agents.stats.iqm_interval`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.stats import trim_mean

from agents.benchmark.compare import read_results
from agents.stats import iqm_interval
from wing_env.report.io import atomic_write_text, read_json


def _efficacy(episodes: list[dict], algo: str, scenario: str, seed: int | None) -> dict[int, float]:
    return {
        e["episode_seed"]: e["efficacy"]
        for e in episodes
        if e["controller"] == algo
        and e["scenario"] == scenario
        and (seed is None or e["train_seed"] == seed)
        and e["efficacy"] is not None
        and np.isfinite(e["efficacy"])
    }


def main() -> int:
    """Compare the evaluations named on the command line with the benchmark's runs."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="the benchmark's results.json")
    p.add_argument("--algo", required=True)
    p.add_argument("--scenario", required=True)
    p.add_argument("--eval", action="append", required=True, metavar="SEED=JSON",
                   help="a training seed and its `wing-env evaluate --json` output")  # fmt: skip
    p.add_argument("--record", type=Path, help="write the JSON record here")
    a = p.parse_args()
    data = read_results(a.results)
    stops = {
        r["train_seed"]: r.get("convergence", {})
        for r in data["metadata"]["training_runs"]
        if r["algo"] == a.algo and r["scenario"] == a.scenario
    }
    rows, full, bench = [], [], []
    for item in a.eval:
        seed_text, _, path = item.partition("=")
        seed = int(seed_text)
        if seed not in stops:
            p.error(f"--eval {item}: no {a.algo} run of training seed {seed} on {a.scenario}")
        mine = _efficacy(read_json(path, "evaluation")["episodes"], a.algo, a.scenario, None)
        theirs = _efficacy(data["episodes"], a.algo, a.scenario, seed)
        common = sorted(set(mine) & set(theirs))
        full.append([mine[s] for s in common])
        bench.append([theirs[s] for s in common])
        rows.append(
            {
                "train_seed": seed,
                "benchmark_stopped": stops[seed].get("stopped"),
                "benchmark_steps": stops[seed].get("steps"),
                "benchmark_iqm_efficacy": float(trim_mean(bench[-1], 0.25)),
                "full_budget_iqm_efficacy": float(trim_mean(full[-1], 0.25)),
                "episodes": len(common),
                "evaluation": path,
            }
        )
    if len({len(r) for r in full}) != 1:
        p.error("the evaluations do not share the same episodes")
    both = {
        name: iqm_interval(np.asarray(m)).as_dict()
        for name, m in (("full_budget", full), ("benchmark", bench))
    }
    rec = {
        "command": " ".join(["python scripts/full_budget_check.py", *sys.argv[1:]]),
        "algo": a.algo,
        "scenario": a.scenario,
        "iqm_efficacy": both,
        "runs": rows,
    }
    for r in rows:
        print(
            f"seed {r['train_seed']}: benchmark {r['benchmark_stopped']} at "
            f"{r['benchmark_steps']} steps, IQM {r['benchmark_iqm_efficacy']:.3f}; "
            f"whole budget {r['full_budget_iqm_efficacy']:.3f}"
        )
    for name, iv in both.items():
        lo, hi = iv["ci_low"], iv["ci_high"]
        print(f"{name}: IQM efficacy {iv['estimate']:.3f} [{lo:.3f}, {hi:.3f}]")
    if a.record is not None:
        atomic_write_text(a.record, json.dumps(rec, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
