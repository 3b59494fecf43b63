"""Tests of agents/ablation.py: paired ablations of one agent-config key."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from agents.ablation import FIRST_TRIAL, ablation_config, run_ablation
from agents.registry import ENV_ID
from agents.seeds import TUNING_SEEDS
from agents.tune import objective_seeds, trial_seed
from wing_env.config_core import ConfigError


def test_config_replaces_or_adds_the_key():
    block = yaml.safe_load(ablation_config("ppo", "learning_rate", 0.001))[ENV_ID]
    assert block["learning_rate"] == 0.001
    from agents.learned.hyperparams import load_hyperparameters

    # the rest of the shipped block is kept
    assert block["n_envs"] == load_hyperparameters("ppo", env_id=ENV_ID)["n_envs"]
    block = yaml.safe_load(ablation_config("sac", "frame_stack", 4))[ENV_ID]
    assert block["frame_stack"] == 4


@pytest.mark.parametrize(
    ("algo", "key", "value", "match"),
    [
        ("a2c", "gamma", 0.9, "algo"),
        ("ppo", "Bad Key", 1, "key"),
        ("ppo", "gamma", [0.9], "gamma"),
        ("ppo", "gamma", None, "gamma"),
    ],
)
def test_config_refuses_bad_input(algo, key, value, match):
    with pytest.raises(ConfigError, match=match):
        ablation_config(algo, key, value)


def test_seeds_are_in_the_tuning_range_and_not_a_study_trial():
    seed = trial_seed(FIRST_TRIAL)
    assert seed in range(TUNING_SEEDS.start, TUNING_SEEDS.stop)
    assert seed not in objective_seeds(1000)


def test_ablation_is_paired_and_reuses_finished_runs(tmp_path):
    kw = dict(seeds=1, timesteps=128, episodes=2, workdir=tmp_path, workers=1)
    rec = run_ablation("ppo", "gust", "learning_rate", [0.0003, 0.003], **kw)
    assert [r["value"] for r in rec["runs"]] == [0.0003, 0.003]
    assert rec["runs"][0]["train_seed"] == rec["runs"][1]["train_seed"]  # paired by seed
    assert all(len(r["returns"]) == 2 for r in rec["runs"])
    (c,) = rec["comparisons"]
    d = c["paired_difference"]
    assert d["n"] == 2
    expected = c["mean_return"] - c["reference_mean_return"]
    assert d["estimate"] == pytest.approx(expected)
    evals = sorted(tmp_path.rglob("evaluations.npz"))
    counts = [len(np.load(f)["timesteps"]) for f in evals]
    again = run_ablation("ppo", "gust", "learning_rate", [0.0003, 0.003], **kw)
    assert again["runs"] == rec["runs"]  # the same runs, not retrained
    assert [len(np.load(f)["timesteps"]) for f in evals] == counts  # no training steps


def test_ablation_needs_two_values(tmp_path):
    with pytest.raises(ConfigError, match="values"):
        run_ablation("ppo", "gust", "gamma", [0.9], workdir=tmp_path)


def test_config_base_keys_apply_to_every_value():
    text = ablation_config("sac", "frame_stack", 4, {"normalize": False})
    block = yaml.safe_load(text)[ENV_ID]
    assert block["frame_stack"] == 4 and block["normalize"] is False
    assert text.count("normalize:") == 1


def test_table_rows_and_bad_records(tmp_path):
    from agents.ablation import ablation_table, read_ablation

    rec = {
        "algo": "sac",
        "scenario": "gust",
        "key": "frame_stack",
        "values": [1, 4],
        "base": {"normalize": False},
        "train_seeds": [1, 2, 3],
        "runs": [
            {"value": v, "train_seed": k, "mean_return": -240.0 - (200.0 + k) * (v == 4)}
            for v in (1, 4)
            for k in (1, 2, 3)
        ],
        "episode_seeds": list(range(10)),
        "comparisons": [
            {
                "value": 4,
                "against": 1,
                "mean_return": -440.0,
                "reference_mean_return": -240.0,
                "paired_difference": {"estimate": -200.0, "ci_low": -300.0, "ci_high": -110.0},
                "helps": False,
                "hurts": True,
            }
        ],
    }
    head, rows = ablation_table([rec])
    assert len(head) == len(rows[0])
    assert rows[0][2] == "`normalize: false`" and rows[0][4] == "3 x 10"
    assert rows[0][3] == "`frame_stack` 1 -> 4" and rows[0][-1] == "hurts"
    assert rows[0][-2] == "-201, -202, -203"  # each training seed's difference
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(ValueError, match="expected the keys"):
        read_ablation(bad)
    with pytest.raises(ValueError, match="not found"):
        read_ablation(tmp_path / "missing.json")
