"""The README's headline: the shipped PPO config beats LQG on ``gust`` in <= 2 minutes a seed.

    python scripts/headline_ppo_gust.py [--seeds 5] [--episodes 30] [--jobs 1] [--write]

Trains ``wing-env train --algo ppo --scenario gust`` (the shipped config, default env id)
from ``--seeds`` training seeds (``TRAIN_SEED_STRIDE * j``, as the benchmark numbers its
runs), each a separate process timed by its wall clock (start-up included), ``--jobs`` at a
time (1: the per-seed time on an otherwise idle machine). Every policy and LQG play the same
``--episodes`` benchmark episodes (seeds from ``EPISODE_SEEDS.start``). Prints the IQM efficacy
of PPO over seeds x episodes with its 95 % stratified-bootstrap CI, LQG's IQM, the verdict
(met: the CI's lower end above LQG's IQM) and each seed's training time; ``--write`` stores it
in ``docs/img/headline_ppo_gust.json`` and rewrites the README's marked sentence from it
(:func:`headline_sentence`; ``tests/test_readme.py`` checks that the two agree).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "img" / "headline_ppo_gust.json"
README = ROOT / "README.md"
LIMIT_S = 120.0  # the README's promise: at most two minutes of training per seed
BEGIN = "<!-- headline (scripts/headline_ppo_gust.py --write; do not edit) -->"
END = "<!-- headline end -->"


def headline_sentence(record: dict) -> str:
    """The README's sentence, from the record (numbers as the record has them)."""
    iv = record["ppo_efficacy_iqm"]
    verdict = "beats" if record["beats_lqg"] else "does not beat"
    return (
        f"`{record['command']}` with the shipped config {verdict} LQG on `gust`: IQM efficacy "
        f"{iv['estimate']:.3f} [95 % CI {iv['ci_low']:.3f}, {iv['ci_high']:.3f}] over "
        f"{len(record['train_seeds'])} training seeds x {iv['n']} episodes, against LQG's "
        f"{record['lqg_efficacy_iqm']:.3f}; each seed trained in at most "
        f"{record['max_train_wall_s']:.0f} s on {record['cpu_count']} cores "
        f"({record['jobs']} training process at a time; `python scripts/headline_ppo_gust.py`)."
    )


def write_readme(record: dict) -> None:
    """Replace the README's marked sentence with :func:`headline_sentence`."""
    text = README.read_text(encoding="utf-8")
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        raise SystemExit(f"{README}: expected one marked headline ({BEGIN} ... {END})")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    README.write_text(f"{head}{BEGIN}\n{headline_sentence(record)}\n{END}{tail}", "utf-8")


def train_one(seed: int, folder: Path) -> float:
    """Wall time [s] of one ``wing-env train`` process (the shipped PPO config on gust)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "wing_env.cli", "train", "--algo", "ppo", "--scenario", "gust"]
    cmd += ["--seed", str(seed), "--out", str(folder), "--no-progress"]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    return time.perf_counter() - t0


def scores(folders: dict[int, Path], episodes: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """(PPO efficacy (seeds, episodes), LQG efficacy (1, episodes), episode seeds)."""
    from agents.evaluate import evaluate
    from agents.seeds import EPISODE_SEEDS

    first = EPISODE_SEEDS.start
    ppo = []
    lqg = None
    for _, folder in sorted(folders.items()):
        res = evaluate(["ppo", "lqg"] if lqg is None else ["ppo"], "gust", episodes, first,
                       models={"ppo": str(folder)})  # fmt: skip
        eff = {c: [e["efficacy"] for e in res["episodes"] if e["controller"] == c]
               for c in ("ppo", "lqg")}  # fmt: skip
        ppo.append(eff["ppo"])
        lqg = np.array([eff["lqg"]]) if lqg is None else lqg
    return np.array(ppo), lqg, [first + i for i in range(episodes)]


def main() -> None:
    """Train, score, print; ``--write`` stores the record."""
    from agents import stats
    from agents.seeds import TRAIN_SEED_STRIDE
    from wing_env import ENV_ID

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--jobs", type=int, default=1, help="training processes at a time")
    p.add_argument("--write", action="store_true", help=f"write {OUT.relative_to(ROOT)}")
    a = p.parse_args()
    train_seeds = [TRAIN_SEED_STRIDE * j for j in range(a.seeds)]
    with tempfile.TemporaryDirectory() as tmp:
        folders = {s: Path(tmp) / f"ppo-gust-seed{s}" for s in train_seeds}
        with ThreadPoolExecutor(a.jobs) as pool:
            walls = dict(zip(train_seeds, pool.map(lambda s: train_one(s, folders[s]),
                                                   train_seeds)))  # fmt: skip
        ppo, lqg, episode_seeds = scores(folders, a.episodes)
    ppo_iv = stats.iqm_interval(ppo, seed=0)
    lqg_iqm = stats.iqm_interval(lqg, seed=0).estimate
    record = {
        "env_id": ENV_ID,
        "scenario": "gust",
        "command": "wing-env train --algo ppo --scenario gust --seed S",
        "train_seeds": train_seeds,
        "episode_seeds": [episode_seeds[0], episode_seeds[-1]],
        "jobs": a.jobs,
        "train_wall_s": {str(s): round(w, 1) for s, w in walls.items()},
        "max_train_wall_s": round(max(walls.values()), 1),
        "ppo_efficacy_iqm": ppo_iv.as_dict(),
        "lqg_efficacy_iqm": lqg_iqm,
        "beats_lqg": bool(ppo_iv.low > lqg_iqm),
        "within_limit": bool(max(walls.values()) <= LIMIT_S),
        "cpu_count": os.cpu_count(),
    }
    print(json.dumps(record, indent=1))
    if a.write:
        OUT.write_text(json.dumps(record, indent=1) + "\n")
        write_readme(record)
        print(f"written to {OUT.relative_to(ROOT)} and README.md")


if __name__ == "__main__":
    main()
