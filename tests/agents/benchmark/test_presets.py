"""The benchmark presets and targets are data (agents/benchmark/presets.py)."""

from __future__ import annotations

import json
from pathlib import Path

from agents.benchmark.presets import MIN_CLAIM_EPISODES, PRESETS, STANDARD, STANDARD_V1, TARGETS

#: The committed v1 run (``--name standard-v1``); ``results/standard/`` is the v2 rerun's.
V1_RUN = Path(__file__).resolve().parents[3] / "results" / "standard-v1" / "results.json"


def test_standard_preset_has_every_learned_algo_and_five_seeds():
    assert PRESETS["standard"] is STANDARD
    assert {"ppo", "sac", "td3"} <= set(STANDARD["controllers"])
    assert {"lqr", "lqg", "mpc", "clairvoyant", "lqr-fixed"} <= set(STANDARD["controllers"])
    assert STANDARD["train_seeds"] >= 5
    assert set(STANDARD["scenarios"]) == {"gust", "mach-random", "servo", "flutter", "saturated"}
    assert STANDARD["episodes"] >= MIN_CLAIM_EPISODES


def test_the_v1_preset_is_what_the_committed_v1_run_ran():
    """``--name standard-v1`` repeats results/standard-v1/: env id, scenarios, controllers."""
    assert PRESETS["standard-v1"] is STANDARD_V1
    data = json.loads(V1_RUN.read_text())
    meta = data["metadata"]
    assert meta["env_id"] == STANDARD_V1["env_id"]
    assert tuple(data["scenarios"]) == STANDARD_V1["scenarios"]
    assert data["episodes_per_scenario"] == STANDARD_V1["episodes"]
    assert data["training_timesteps"] is STANDARD_V1["timesteps"] is None  # the configs' budgets
    ran = {c for controllers in meta["controllers"].values() for c in controllers}
    assert ran == set(STANDARD_V1["controllers"])
    for sc in STANDARD_V1["scenarios"]:
        for algo in ("ppo", "sac", "td3"):
            runs = [r for r in meta["training_runs"] if (r["algo"], r["scenario"]) == (algo, sc)]
            assert len(runs) == STANDARD_V1["train_seeds"], (algo, sc)


def test_targets_name_registered_controllers_and_shipped_scenarios():
    from agents import registry
    from wing_env.envs.scenario import scenario_names

    for t in TARGETS:
        assert t.reference is None or t.reference in registry.CONTROLLERS
        assert t.scenario is None or t.scenario in scenario_names()


def test_the_docs_v1_budget_is_the_committed_v1_runs():
    """README.md and docs/benchmark.md state the v1 run's envs and steps as its results.json."""
    import re

    agents = json.loads(V1_RUN.read_text())["agents"]
    n_envs = {int(a["n_envs"]) for a in agents.values()}
    steps = [int(a["n_timesteps"]) for a in agents.values()]
    root = V1_RUN.parents[2]
    for doc in ("README.md", "docs/benchmark.md"):
        text = " ".join((root / doc).read_text().split())
        said = re.findall(r"(\d+) envs per training run, (\d+)k–(\d+)k env steps", text)
        assert said, f"{doc}: the v1 run's budget is not stated"
        for envs, lo, hi in said:
            assert n_envs == {int(envs)}, doc
            assert (min(steps), max(steps)) == (int(lo) * 1000, int(hi) * 1000), doc


def test_the_v2_standard_plan_trains_to_a_plateau_with_its_seeds(tmp_path):
    """PPO x 10 seeds, SAC/TD3 x 5, ppo+lqg x 5 on servo/saturated only; PPO's caps 2x."""
    from agents.benchmark.run import _plan, _train_tasks
    from wing_env.report.io import prepare_output_folder

    plan = _plan(STANDARD, None, None, None, None, None, 0)
    assert plan.env_id == "wing_env/GustAlleviation-v2"
    target = prepare_output_folder(tmp_path / "report", option="--out", kind="benchmark")
    tasks = _train_tasks(plan, tmp_path / "runs", False, target)
    count = {}
    for t in tasks:
        count.setdefault(t.algo, set()).add((t.scenario, t.seed))
        assert t.plateau_fraction == STANDARD["plateau_fraction"] and t.eval_episodes == 10
        factor = STANDARD["cap_factor"].get(t.algo, 1)
        assert t.timesteps == factor * plan.hps[t.algo]["n_timesteps"]
        assert t.timesteps >= (2_000_000 if t.algo == "ppo" else 1_000_000)  # issue 21's floors
    assert len(count["ppo"]) == 5 * 10 and len(count["sac"]) == len(count["td3"]) == 5 * 5
    assert {sc for sc, _ in count["ppo+lqg"]} == {"servo", "saturated"}
    assert len(count["ppo+lqg"]) == 2 * 5
    assert "ppo+lqg" not in plan.per_scenario["gust"] and "ppo" in plan.per_scenario["gust"]
