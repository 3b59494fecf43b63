"""Hyperparameter search of the SB3 baselines; writes docs/tuning/ and configs/agents/.

    python scripts/tune_agents.py --algo ppo --trials 12 --timesteps 80000
    python scripts/tune_agents.py --algo sac --trials 8 --timesteps 30000 --write-config

Each study (:func:`agents.tune.run_study`) trains every trial for the given budget on the given
scenario with seeds of the tuning range only, and writes ``docs/tuning/<algo>-<scenario>.json``
(every trial). With ``--write-config`` the best trial's block becomes
``wing_env/configs/agents/<algo>.yaml`` (the shipped rl-zoo3 file), with a header naming the
study it came from.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from threadpoolctl import threadpool_limits

from agents.registry import ALGOS
from agents.tune import render_agent_yaml, run_study
from wing_env.report.io import read_json
from wing_env.resources import config_dir

ROOT = Path(__file__).resolve().parents[1]


def _shown(path: Path) -> str:
    """``path`` relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _write_config(a: argparse.Namespace, study: dict, record: Path) -> None:
    """Ship the study's best block as this env id's block of configs/agents/<algo>.yaml."""
    best = study["best"]
    command = (
        f"python scripts/tune_agents.py --algo {a.algo} --scenario {a.scenario} "
        f"--trials {a.trials} --timesteps {a.timesteps} --episodes {a.episodes} "
        f"--sampler-seed {a.sampler_seed}"
        + (f" --timeout-s {a.timeout_s:g}" if a.timeout_s else "")
        + (f" --first '{a.first}'" if a.first else "")
        + (f" --out {_shown(a.out)}" if a.out != ROOT / "docs" / "tuning" else "")
        + (" --space v1" if a.space == "v1" else "")
        + " --write-config"
    )
    target = Path(str(config_dir("agents"))) / f"{a.algo}.yaml"
    # this env id's block replaced; the other env ids' blocks of the file kept as they are
    old = target.read_text(encoding="utf-8") if target.exists() else None
    text = render_agent_yaml(
        a.algo,
        best["hyperparameters"],
        a.timesteps,
        [
            f"Best of {len(study['trials'])} Optuna TPE trials on scenario "
            f"{a.scenario} (trial {best['number']}, mean return "
            f"{best['mean_return']:.4f} over {a.episodes} tuning episodes).",
            f"Every trial: {_shown(record)}. Regenerate: {command}",
            "Units: steps. Seeds: the tuning range of agents/registry.py only.",
        ],
        existing=old,
    )
    target.write_text(text, encoding="utf-8")
    print(f"wrote {target}")


def main() -> int:
    """Run one study from the command line."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algo", required=True, choices=list(ALGOS))
    p.add_argument("--scenario", default="gust")
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--timesteps", type=int, help="budget of every trial")
    p.add_argument(
        "--from-record",
        type=Path,
        help="skip the search: ship the best trial of this study record (with --write-config)",
    )
    p.add_argument("--episodes", type=int, default=10, help="objective episodes")
    p.add_argument("--sampler-seed", type=int, default=0)
    p.add_argument("--timeout-s", type=float, help="start no trial after this many seconds")
    p.add_argument("--first", help="JSON parameters of the first trial (enqueued)")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "tuning")
    p.add_argument("--write-config", action="store_true", help="ship the best block")
    p.add_argument(
        "--space",
        choices=["batched", "v1"],
        default="batched",
        help="search space: the batched regime (v2 configs) or the v1 search (8 envs)",
    )
    a = p.parse_args()
    if a.from_record is not None:
        record = a.from_record
        study = read_json(record, "tuning record", allow_nan=True)
        if study["algo"] != a.algo or study["scenario"] != a.scenario:
            p.error(f"--from-record {record}: a {study['algo']} study on {study['scenario']}")
        a.timesteps, a.episodes = study["timesteps"], len(study["objective"]["episode_seeds"])
        a.trials, a.sampler_seed = len(study["trials"]), study["sampler"]["seed"]
        a.timeout_s, a.first = study.get("timeout_s"), None
        a.space = study.get("search_space", "v1")  # the records before it: the v1 search
        first = study.get("first_trial")
        a.first = json.dumps(first, separators=(", ", ": ")) if first else None
    else:
        if a.timesteps is None:
            p.error("--timesteps is required for a search")
        a.out.mkdir(parents=True, exist_ok=True)
        record = a.out / f"{a.algo}-{a.scenario}.json"

        def save(study: dict) -> None:
            record.write_text(json.dumps(study, indent=1) + "\n", encoding="utf-8")

        with threadpool_limits(1):
            study = run_study(
                a.algo,
                a.scenario,
                trials=a.trials,
                timesteps=a.timesteps,
                episodes=a.episodes,
                sampler_seed=a.sampler_seed,
                timeout_s=a.timeout_s,
                first=json.loads(a.first) if a.first else None,
                progress=lambda line: print(line, flush=True),
                checkpoint=save,
                space=a.space,
            )
        save(study)
    best = study["best"]
    print(f"best {a.algo} trial {best['number']}: mean return {best['mean_return']:.4f}")
    if a.write_config:
        _write_config(a, study, record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
