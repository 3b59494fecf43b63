"""Ablation of one hyperparameter of an SB3 baseline; writes docs/tuning/ablation-*.json.

    python scripts/ablate_agent.py --algo sac --scenario gust --key frame_stack --values 1 4

Every value trains from the same training seeds (tuning range) for the config's budget and is
scored on the same episodes (:func:`agents.ablation.run_ablation`). Finished runs in
``--workdir`` are reused, so a killed ablation resumes. The record lists every run's
per-episode returns and the paired difference of each value against the first, with its 95 %
bootstrap CI.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.ablation import run_ablation
from wing_env.report.io import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]


def _value(text: str) -> bool | int | float | str:
    if text in ("true", "false"):
        return text == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def command_line(argv: list[str]) -> str:
    """The command that reproduces a record (without --workdir/--out: they do not change it)."""
    out, skip = [], False
    for arg in argv:
        if skip:
            skip = False
        elif arg in ("--workdir", "--out"):
            skip = True
        elif not arg.startswith(("--workdir=", "--out=")):
            out.append(arg)
    return " ".join(["python scripts/ablate_agent.py", *out])


def main() -> int:
    """Run one ablation from the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", required=True, choices=["ppo", "sac", "td3"])
    p.add_argument("--scenario", default="gust")
    p.add_argument("--key", required=True, help="hyperparameter of the agent config")
    p.add_argument("--values", nargs="+", required=True, help="the first is the reference")
    p.add_argument(
        "--set", nargs="*", default=[], metavar="KEY=VALUE", help="keys set for every value"
    )
    p.add_argument("--seeds", type=int, default=3, help="training seeds per value")
    p.add_argument("--timesteps", type=int, help="budget of every run (default: the config's)")
    p.add_argument("--episodes", type=int, default=10, help="scoring episodes")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--workdir", type=Path, default=ROOT / "runs" / "ablation")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "tuning")
    a = p.parse_args()
    values = [_value(v) for v in a.values]
    base = {}
    for item in a.set:
        k, sep, v = item.partition("=")
        if not sep:
            p.error(f"--set {item!r}: expected KEY=VALUE")
        base[k] = _value(v)
    rec = run_ablation(
        a.algo, a.scenario, a.key, values, seeds=a.seeds, timesteps=a.timesteps,
        episodes=a.episodes, workdir=a.workdir, workers=a.workers, base=base,
    )  # fmt: skip
    rec["command"] = command_line(sys.argv[1:])
    tag = "".join(f"-{k}-{v}" for k, v in sorted(base.items()))
    out = a.out / f"ablation-{a.algo}-{a.scenario}{tag}-{a.key}.json"
    atomic_write_text(out, json.dumps(rec, indent=1) + "\n")
    for c in rec["comparisons"]:
        d = c["paired_difference"]
        verdict = "helps" if c["helps"] else "hurts" if c["hurts"] else "no clear effect"
        print(
            f"{a.algo} {a.scenario} {a.key}={c['value']} vs {c['against']}: paired mean return "
            f"difference {d['estimate']:.4g} [{d['ci_low']:.4g}, {d['ci_high']:.4g}] "
            f"(n = {d['n']}): {verdict}"
        )
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
