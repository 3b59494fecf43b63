"""scripts/repeat_training_run.py: a benchmark training run retrained from its run.json."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from agents.benchmark.tasks import TrainTask, run_train_task  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / "scripts" / "repeat_training_run.py"


def _repeat(run: Path, scratch: Path, record: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), str(run), "--scratch", str(scratch), "--record", str(record)],
        capture_output=True, text=True, cwd=ROOT, check=False,
    )  # fmt: skip


def test_a_run_repeats_bit_for_bit_and_a_changed_policy_is_found(tmp_path):
    run = tmp_path / "runs" / "ppo-gust-seed0"
    task = TrainTask("ppo", "gust", 0, 256, str(run), eval_episodes=1, plateau_fraction=0.5)
    run_train_task(task)
    out = _repeat(run, tmp_path / "scratch", tmp_path / "check.json")
    assert out.returncode == 0, out.stderr
    rec = json.loads((tmp_path / "check.json").read_text())
    assert rec["identical"] and rec["runs"][0]["identical"]
    assert set(rec["runs"][0]["sha256"]) == {"policy/policy.npz", "policy/policy.json",
                                            "convergence.json"}  # fmt: skip
    # the check can fail: a run whose policy differs from its repeat
    (run / "policy" / "policy.json").write_text("{}")
    again = _repeat(run, tmp_path / "scratch2", tmp_path / "check2.json")
    assert again.returncode == 1 and "DIFFERS" in again.stdout
    assert json.loads((tmp_path / "check2.json").read_text())["identical"] is False
