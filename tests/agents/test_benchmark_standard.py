"""Standard preset pieces: chunked evaluation (equal to per-episode tasks, cached), targets."""

from __future__ import annotations

import json

import pytest

from agents import benchmark
from agents.benchmark import PRESETS, STANDARD, EpisodeChunk, rl_targets, run_chunk
from agents.evaluate import EpisodeTask, run_task
from agents.executor import LocalExecutor


def test_standard_preset_has_every_learned_algo_and_five_seeds():
    assert PRESETS["standard"] is STANDARD
    assert {"ppo", "sac", "td3"} <= set(STANDARD["controllers"])
    assert {"lqr", "lqg", "mpc", "clairvoyant", "lqr-fixed"} <= set(STANDARD["controllers"])
    assert STANDARD["train_seeds"] >= 5
    assert set(STANDARD["scenarios"]) == {"gust", "mach-random", "servo", "flutter", "saturated"}
    assert STANDARD["episodes"] >= benchmark.MIN_CLAIM_EPISODES


@pytest.mark.parametrize("controller", ["lqr", "mpc"])
def test_a_chunk_gives_the_records_of_per_episode_tasks(controller, tmp_path):
    seeds = (2_000_000, 2_000_001)
    chunk = EpisodeChunk("servo", controller, seeds, keep_first_history=True)
    got = run_chunk(chunk)
    for i, (rec, s) in enumerate(zip(got, seeds)):
        ref = run_task(EpisodeTask("servo", controller, s, keep_history=i == 0))
        assert rec.keys() == ref.keys()
        for k, v in ref.items():
            if k in ("time", "tip_deflection", "tip_twist", "control_moment"):
                assert list(v) == rec[k]
            else:
                assert rec[k] == v, k


def test_a_cached_chunk_is_reused_only_under_its_key(tmp_path):
    cache = tmp_path / "c.json"
    chunk = EpisodeChunk("gust", "lqr", (2_000_003,), cache=str(cache), key="k1")
    first = run_chunk(chunk)
    data = json.loads(cache.read_text())
    data["records"][0]["return"] = 123.0  # a tampered cache shows whether it is read
    cache.write_text(json.dumps(data))
    assert run_chunk(chunk)[0]["return"] == 123.0
    fresh = run_chunk(EpisodeChunk("gust", "lqr", (2_000_003,), cache=str(cache), key="k2"))
    assert fresh[0]["return"] == first[0]["return"]
    assert json.loads(cache.read_text())["key"] == "k2"


def _iv(est, lo, hi):
    return {"estimate": est, "ci_low": lo, "ci_high": hi, "n": 20}


def _stats(learned_iv, lqg=0.5, fixed=0.3):
    def entry(kind, iv):
        return {"kind": kind, "efficacy_iqm": iv, "vs": {}}

    per = {
        "openloop": entry("model-based", _iv(0, 0, 0)),
        "lqg": entry("model-based", _iv(lqg, lqg - 0.1, lqg + 0.1)),
        "lqr-fixed": entry("model-based", _iv(fixed, fixed - 0.1, fixed + 0.1)),
        "ppo": entry("learned", learned_iv),
        "sac": entry("learned", _iv(-1.0, -2.0, 0.0)),
    }
    return {"gust": {"controllers": per}, "mach-random": {"controllers": per}}


def test_targets_are_met_only_when_the_ci_clears_them():
    rows = rl_targets(_stats(_iv(0.6, 0.55, 0.7)))
    by = {(r["scenario"], r["target"]): r for r in rows}
    assert by[("gust", "best SB3 policy >= LQG efficacy")]["met"]
    assert by[("gust", "best SB3 policy >= LQG efficacy")]["controller"] == "ppo"
    assert by[("mach-random", "best SB3 policy >= lqr-fixed + 0.1")]["met"]  # 0.55 >= 0.4
    rows = rl_targets(_stats(_iv(0.6, 0.45, 0.7)))  # estimate above LQG, CI not
    by = {(r["scenario"], r["target"]): r for r in rows}
    assert not by[("gust", "best SB3 policy >= LQG efficacy")]["met"]
    assert by[("gust", "best SB3 policy above open loop (CI > 0)")]["met"]
    rows = rl_targets(_stats(_iv(0.05, 0.0, 0.1)))
    assert not [r for r in rows if r["target"].endswith("(CI > 0)") and r["met"]]


def test_progress_weights_must_match_the_tasks():
    with pytest.raises(ValueError, match="weights"):
        LocalExecutor(1).map(abs, [1, 2], progress="x", weights=[1.0])
    assert LocalExecutor(1).map(abs, [-1, -2], progress=None, weights=[1.0, 2.0]) == [1, 2]


def test_a_finished_run_is_reused_only_with_its_own_settings(tmp_path):
    from agents.benchmark import TrainTask, run_train_task
    from wing_env.config_core import ConfigError

    task = TrainTask("ppo", "gust", 0, 256, str(tmp_path / "run"), eval_episodes=1, n_envs=1)
    policy = run_train_task(task)
    npz = (tmp_path / "run" / "policy" / "policy.npz").read_bytes()
    assert run_train_task(task) == policy  # reused: the same policy
    assert (tmp_path / "run" / "policy" / "policy.npz").read_bytes() == npz
    other = TrainTask("ppo", "gust", 0, 256, task.out, eval_episodes=2, n_envs=1)
    with pytest.raises(ConfigError, match="settings differ"):
        run_train_task(other)  # another config is never passed off as this run
