"""The learned controllers' targets are judged on the CI (agents/benchmark/summary.py)."""

from __future__ import annotations

from agents.benchmark.summary import rl_targets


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
    by = {(r["scenario"], r["target"], r["controller"]): r for r in rows}
    assert by[("gust", "best learned > LQG", "ppo")]["met"]  # 0.55 > 0.5
    assert by[("mach-random", "best learned > lqr-fixed + 0.05", "ppo")]["met"]  # 0.55 > 0.35
    rows = rl_targets(_stats(_iv(0.6, 0.45, 0.7)))  # estimate above LQG, CI not
    by = {(r["scenario"], r["target"], r["controller"]): r for r in rows}
    assert not by[("gust", "best learned > LQG", "ppo")]["met"]
    assert by[("gust", "each algorithm above open loop (CI > 0)", "ppo")]["met"]
    rows = rl_targets(_stats(_iv(0.05, 0.0, 0.1)))
    assert not [r for r in rows if r["target"].endswith("(CI > 0)") and r["met"]]
    # a strict target is not met at equality; references that did not run are skipped
    rows = rl_targets(_stats(_iv(0.6, 0.5, 0.7)))
    assert not next(r for r in rows if r["target"] == "best learned > LQG")["met"]
    assert not [r for r in rows if "LQR" in r["target"] or "MPC" in r["target"]]


def test_each_algorithm_is_judged_where_a_target_says_so():
    rows = rl_targets(_stats(_iv(0.6, 0.55, 0.7)))
    each = [r for r in rows if r["scenario"] == "gust" and r["target"].startswith("each")]
    assert [(r["controller"], r["met"]) for r in each] == [("ppo", True), ("sac", False)]
    best = [r for r in rows if r["scenario"] == "gust" and r["target"].startswith("best")]
    assert [r["controller"] for r in best] == ["ppo"]  # the highest IQM only
