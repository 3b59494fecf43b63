"""Training to a plateau: the criterion, the stop, its record and the finished run."""

from __future__ import annotations

import json

import pytest

from agents.learned.plateau import (
    CONVERGENCE_FILE,
    Plateau,
    plateau_verdict,
    read_convergence,
)


def test_the_verdict_follows_the_stated_criterion():
    p = Plateau(fraction=0.1, min_timesteps=200, gap=100.0)  # threshold 10
    steps = [100, 200, 300, 400]
    # best return -50 at 300; the best at or before 3/4 * 400 = 300 is also -50: no improvement
    v = plateau_verdict(p, steps, [-90.0, -60.0, -50.0, -55.0])
    assert v.plateaued and v.improvement == 0.0 and v.threshold == 10.0 and v.best_return == -50
    # the last quarter improved the best by 15 > 10: still learning
    v = plateau_verdict(p, steps, [-90.0, -60.0, -50.0, -35.0])
    assert not v.plateaued and v.improvement == 15.0
    # before min_timesteps nothing stops, however flat
    assert not plateau_verdict(p, [100, 150], [-50.0, -50.0]).plateaued
    # no evaluation at or before 3t/4: no verdict yet
    v = plateau_verdict(Plateau(0.1, 1, 100.0), [400], [-50.0])
    assert v.improvement is None and not v.plateaued


def test_a_gap_of_zero_never_counts_as_a_plateau_and_bad_settings_are_refused():
    flat = plateau_verdict(Plateau(0.5, 1, -3.0), [1, 2, 3, 4], [-1.0] * 4)
    assert flat.threshold == 0.0 and not flat.plateaued  # 0 < 0 is false: train to the cap
    with pytest.raises(ValueError, match="fraction = 1.5"):
        Plateau(1.5, 10, 1.0)
    with pytest.raises(ValueError, match="min_timesteps = 0"):
        Plateau(0.1, 0, 1.0)
    with pytest.raises(ValueError, match="gap = nan"):
        Plateau(0.1, 10, float("nan"))


def test_a_run_stops_at_its_plateau_records_it_and_is_finished(tmp_path):
    from stable_baselines3 import PPO

    from agents.benchmark.tasks import run_complete
    from agents.learned.export import export_policy
    from agents.learned.train import train

    # a huge gap: the first evaluation past min_timesteps with an earlier one stops the run
    plateau = Plateau(fraction=0.5, min_timesteps=256, gap=1e9)
    kw = dict(n_envs=2, eval_episodes=1, eval_freq=128, progress_bar=False, plateau=plateau)
    out = train("ppo", "gust", 0, 4096, tmp_path / "run", **kw)
    ended = read_convergence(out)
    assert ended["stopped"] == "plateau" and ended["steps"] == 256 and ended["cap"] == 4096
    assert ended["improvement"] is not None and ended["improvement"] < ended["threshold"]
    assert json.loads((out / "run.json").read_text())["plateau"] == plateau.record()
    assert PPO.load(out / "model.zip").num_timesteps == 256
    export_policy(out, out / "policy")
    assert run_complete(out, 4096)  # finished below its cap: the benchmark reuses it
    train("ppo", "gust", 0, 4096, out, **kw)  # resuming it trains no further
    assert PPO.load(out / "model.zip").num_timesteps == 256
    assert read_convergence(out) == ended


def test_a_fixed_budget_is_recorded_as_such(tmp_path):
    from agents.learned.train import train

    out = train("ppo", "gust", 0, 128, tmp_path / "run", n_envs=2, eval_episodes=1,
                progress_bar=False)  # fmt: skip
    assert read_convergence(out) == {"criterion": None, "stopped": "budget", "steps": 128,
                                     "cap": 128}  # fmt: skip
    assert "plateau" not in json.loads((out / "run.json").read_text())


def test_a_corrupt_convergence_record_is_one_line(tmp_path):
    from wing_env.report.io import ArtefactError

    assert read_convergence(tmp_path) is None
    (tmp_path / CONVERGENCE_FILE).write_text('{"stopped": "maybe"}')
    with pytest.raises(ArtefactError, match="corrupt"):
        read_convergence(tmp_path)


def test_min_timesteps_needs_until_plateau(capsys):
    from wing_env.cli import main

    assert main(["train", "--min-timesteps", "10", "--timesteps", "10"]) == 2
    assert "--min-timesteps: only with --until-plateau" in capsys.readouterr().err
