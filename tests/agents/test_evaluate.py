"""The one evaluator (agents/evaluate.py): seeded episodes, paired metrics, CIs."""

import numpy as np
import pytest

from agents.evaluate import RECORD_KEYS, aggregate, evaluate
from agents.executor import LocalExecutor
from agents.stats import bootstrap_ci

METRICS = {
    "return",
    "peak_tip_deflection_m",
    "rms_tip_deflection_m",
    "peak_tip_twist_rad",
    "rms_tip_twist_rad",
    "peak_root_bending_moment_nm",
    "peak_root_torque_nm",
    "rms_control",
    "reduction_peak_tip_deflection_pct",
    "efficacy",
}


def test_bootstrap_ci_is_deterministic_and_covers_the_mean():
    x = np.random.default_rng(1).normal(3.0, 1.0, size=50)
    m, lo, hi = bootstrap_ci(x)
    assert lo < m < hi and (m, lo, hi) == bootstrap_ci(x)
    assert bootstrap_ci([2.0, 2.0]) == (2.0, 2.0, 2.0)
    assert np.isnan(bootstrap_ci([])[0])


def test_evaluate_pairs_with_open_loop_and_clairvoyant():
    res = evaluate(["lqr"], "gust", episodes=3, seed=5)
    rows = {(r["controller"], r["metric"]): r for r in res["results"]}
    assert {"openloop", "lqr", "clairvoyant"} == {r["controller"] for r in res["results"]}
    assert rows[("clairvoyant", "efficacy")]["mean"] == pytest.approx(1.0)
    assert rows[("openloop", "efficacy")]["mean"] == pytest.approx(0.0)
    assert 0 < rows[("lqr", "efficacy")]["mean"] <= 1.0 + 1e-9
    assert rows[("lqr", "reduction_peak_tip_deflection_pct")]["mean"] > 10.0
    assert rows[("lqr", "return")]["n"] == 3
    for e in res["episodes"]:
        assert tuple(e)[:4] == RECORD_KEYS and e["train_seed"] is None
    assert sorted({e["episode_seed"] for e in res["episodes"]}) == [5, 6, 7]


def test_process_pool_gives_the_same_numbers():
    a = evaluate(["lqr"], "boom", episodes=2, seed=0)
    b = evaluate(["lqr"], "boom", episodes=2, seed=0, executor=LocalExecutor(2))
    assert a["results"] == b["results"]


def test_aggregate_rejects_nothing_and_keeps_long_format():
    eps = [
        {
            "scenario": "s",
            "controller": "openloop",
            "train_seed": None,
            "episode_seed": 0,
            **{m: 1.0 for m in METRICS},
            "peak_control_nm": 0.0,
            "failure": 0,
        }
    ]
    rows = aggregate(eps)
    assert {"scenario", "controller", "metric", "mean", "ci_low", "ci_high", "n"} == set(rows[0])


def test_unknown_controller_named():
    with pytest.raises(ValueError, match="allowed"):
        evaluate(["no-such-controller"], "gust", episodes=1)


def test_on_step_sees_every_step_and_changes_nothing():
    from agents.envs import make_env
    from agents.evaluate import run_episode
    from agents.registry import make_controller

    env = make_env("servo")
    try:
        ctrl = make_controller("lqr", env)
        plain = run_episode(env, ctrl, 7)
        seen = []
        watched = run_episode(env, ctrl, 7, on_step=seen.append)
    finally:
        env.close()
    assert len(seen) == watched["steps"] and "action_applied" in seen[-1]
    assert seen[-1]["time"] == watched["time"][-1]
    for k, v in plain.items():
        np.testing.assert_array_equal(v, watched[k], err_msg=k)


def test_a_recorded_env_id_is_honoured_when_a_policy_is_loaded(tmp_path):
    from pathlib import Path

    import wing_env
    from agents.learned.load import model_env_id
    from wing_env.config_core import ConfigError
    from wing_env.report.io import read_json

    root = Path(__file__).resolve().parents[2]
    policy = root / "results" / "standard-v1" / "policies" / "ppo-gust-seed0"
    assert model_env_id(policy) == wing_env.ENV_ID_V1  # results/standard-v1/ is a v1 run
    assert read_json(policy / "policy.json", "policy")["env_id"] == wing_env.ENV_ID_V1
    assert model_env_id(None) is None and model_env_id(tmp_path) is None
    with pytest.raises(ConfigError, match="models were trained on 'wing_env/GustAlleviation-v1"):
        evaluate(
            ["ppo"], "gust", 1, models={"ppo": str(policy)}, env_kwargs={"env_id": wing_env.ENV_ID}
        )
