"""The report's opening (agents/benchmark/glance.py), on small synthetic results (issue 21 §4).

One table (scenario x controller, IQM efficacy [95 % CI], the best of each row in bold) and one
aggregate figure open the report; the claims are one table with each unordered pair once; a
quick run says at its top what was trained and on how few episodes, and gives no target
verdicts; quiet episodes (tiny efficacy denominator) are flagged and the returns are reported.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.stats import trim_mean

from agents.benchmark import glance
from agents.benchmark.presets import MIN_CLAIM_EPISODES
from agents.benchmark.report import AGGREGATE_FIGURE, render_report
from agents.benchmark.summary import summarize

CONTROLLERS = ["openloop", "lqr", "lqg", "clairvoyant", "ppo"]
#: Efficacy of each causal controller per scenario (ppo: per training seed).
EFFICACY = {"lqr": 0.9, "lqg": 0.8, "ppo": (0.5, 0.3)}


def _rec(scenario, c, s, eff, j_open, j_clair, train_seed=None) -> dict:
    j = j_open - eff * (j_open - j_clair)  # efficacy = (J_open - J)/(J_open - J_clair)
    return {
        "scenario": scenario,
        "controller": c,
        "train_seed": train_seed,
        "episode_seed": s,
        "return": -j,
        "efficacy": eff,
        "failure": False,
    }


def _records(scenario: str, n: int, quiet: int = 0, seed: int = 0) -> list[dict]:
    """Episode records of one scenario; the first ``quiet`` episodes have 5 % headroom."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        j_open = 100.0 * (1 + rng.random())
        headroom = 0.05 if i < quiet else 0.8
        s = 2_000_000 + i
        costs = (j_open, j_open * (1 - headroom))
        noise = 0.05 * rng.standard_normal(3) / headroom  # a quiet episode amplifies it
        out += [_rec(scenario, "openloop", s, 0.0, *costs)]
        out += [_rec(scenario, "clairvoyant", s, 1.0, *costs)]
        out += [_rec(scenario, "lqr", s, EFFICACY["lqr"] + noise[0], *costs)]
        out += [_rec(scenario, "lqg", s, EFFICACY["lqg"] + noise[1], *costs)]
        out += [
            _rec(scenario, "ppo", s, e + noise[2], *costs, train_seed=k * 100)
            for k, e in enumerate(EFFICACY["ppo"])
        ]
    return out


def _results(n: int = 12, quick: bool = False, quiet: int = 0) -> dict:
    eps = _records("gust", n) + _records("flutter", n, quiet=quiet, seed=1)
    stats = summarize(eps, dict.fromkeys(("gust", "flutter"), CONTROLLERS), n_resamples=200)
    runs = [
        {"algo": "ppo", "scenario": sc, "train_seed": k * 100, "timesteps": 4096}
        for sc in ("gust", "flutter")
        for k in range(2)
    ]
    return {
        "name": "t",
        "command": "wing-env benchmark" + (" --quick" if quick else ""),
        "quick": quick,
        "seed": 0,
        "episodes_per_scenario": n,
        "metadata": {
            "package_version": "0",
            "env_id": "wing_env/GustAlleviation-v2",
            "seeds": {"episodes": [2_000_000 + i for i in range(n)]},
            "training_runs": runs,
            "any_training_resumed": False,
        },
        "agents": {"ppo": {"n_envs": "64"}},
        "statistics": stats,
        "results": [],
        "learning_curves": [],
        "episodes": eps,
    }


@pytest.fixture(scope="module")
def full():
    return _results()


def _bold(cell: str) -> bool:
    return cell.startswith("**") and cell.endswith("**")


def test_the_opening_table_is_scenario_by_controller_with_the_best_marked(full):
    head, rows, flagged = glance.glance_table(full)
    assert head == ["scenario", "n", "headroom [%]", "`lqr`", "`lqg`", "`ppo`"]
    assert [r[0] for r in rows] == ["`gust`", "`flutter`"] and flagged == []
    for row, sc in zip(rows, ("gust", "flutter")):
        per = full["statistics"][sc]["controllers"]
        cells = dict(zip(("lqr", "lqg", "ppo"), row[3:]))
        for c, cell in cells.items():
            assert cell.strip("*") == glance.fmt_iv(per[c]["efficacy_iqm"])
        best = max(cells, key=lambda c: per[c]["efficacy_iqm"]["estimate"])
        assert [c for c, cell in cells.items() if _bold(cell)] == [best] == ["lqr"]
        assert row[1] == str(full["statistics"][sc]["efficacy_episodes"])


def test_the_report_opens_with_the_table_and_the_aggregate_figure(full, tmp_path):
    md = render_report(full, tmp_path).to_markdown()
    sections = re.findall(r"^## (.+)$", md, flags=re.M)
    assert sections[0].startswith("At a glance") and sections[1].startswith("Claims")
    assert sections.index("Scenario `gust`") > sections.index("Returns: IQM [95 % CI]")
    first_table = md.index("| scenario | n | headroom")
    assert md.index(f"]({AGGREGATE_FIGURE})") > first_table
    assert md.index(f"]({AGGREGATE_FIGURE})") < md.index("## Claims")
    assert (tmp_path / AGGREGATE_FIGURE).stat().st_size > 1000
    assert "Learned controllers against their targets" in md and "Quick run" not in md
    html = render_report(full, tmp_path).to_html(tmp_path)
    assert "<td><b>0.9" in html  # a best cell is bold in HTML too, not literal asterisks


def test_each_unordered_pair_is_claimed_once(full):
    rows = glance.claim_rows(full["statistics"])
    for sc in ("gust", "flutter"):
        pairs = [frozenset((r["x"], r["y"])) for r in rows if r["scenario"] == sc]
        assert len(pairs) == len(set(pairs))  # lqr vs lqg is in both entries' "vs": once here
        assert set(pairs) == {
            frozenset(p) for p in (("ppo", "lqr"), ("ppo", "lqg"), ("lqr", "lqg"))
        }
    # the learned controller first, as X; verdicts where the CI excludes 0.5
    gust = [r for r in rows if r["scenario"] == "gust"]
    assert [r["x"] for r in gust] == ["ppo", "ppo", "lqr"]
    assert [r["verdict"] for r in gust] == ["`lqr` better", "`lqg` better", "`lqr` better"]
    head, table = glance.claims_table(full["statistics"])
    assert head[3] == "P(X > Y) [95 % CI]" and len(table) == len(rows) == 6


@pytest.mark.parametrize(
    ("low", "high", "n", "verdict"),
    [
        (0.6, 0.9, 20, "`ppo` better"),
        (0.1, 0.4, 20, "`lqr` better"),
        (0.4, 0.7, 20, "no ordering (CI contains 0.5)"),
        (0.6, 0.9, MIN_CLAIM_EPISODES - 1, f"too few episodes (< {MIN_CLAIM_EPISODES})"),
    ],
)
def test_a_verdict_only_where_the_ci_carries_it(low, high, n, verdict):
    p = {"estimate": 0.5 * (low + high), "ci_low": low, "ci_high": high, "n": n}
    ppo = {"kind": "learned", "runs": 2, "vs": {"lqr": {"p_improvement": p}}}
    open_ = {"kind": "model-based", "runs": 1, "vs": {"lqr": {"p_improvement": p}}}
    stats = {"gust": {"controllers": {"openloop": open_, "ppo": ppo}}}
    assert [r["verdict"] for r in glance.claim_rows(stats)] == [verdict]  # the bound: no claim


def test_a_quick_report_says_what_was_trained_and_gives_no_target_verdicts(tmp_path):
    quick = _results(n=4, quick=True)
    assert not glance.carries_verdicts(quick)
    md = render_report(quick, tmp_path).to_markdown()
    first = md.split("\n\n")[1]  # the paragraph after the title
    assert first.startswith("**Quick run (`--quick`).**")
    for words in ("2 training seeds x 4096 env steps (64 envs)", "4 episodes per scenario"):
        assert words in first
    assert "No target verdicts" in first
    assert "against their targets" not in md and "missed" not in md
    assert "better" not in md  # 4 < MIN_CLAIM_EPISODES episodes: no claim either
    # a quick run with enough episodes still gives no target verdicts, but its claims stand
    more = _results(n=MIN_CLAIM_EPISODES, quick=True)
    md = render_report(more, tmp_path).to_markdown()
    assert "No target verdicts" in md and "against their targets" not in md
    assert "`lqr` better" in md
    assert glance.carries_verdicts(_results(n=MIN_CLAIM_EPISODES))


def test_quiet_episodes_are_flagged_and_the_returns_reported(tmp_path):
    res = _results(quiet=2)
    assert glance.quiet_episodes(res, "flutter") == (2, 12)
    assert glance.quiet_episodes(res, "gust") == (0, 12)
    _, rows, flagged = glance.glance_table(res)
    assert flagged == ["flutter"] and rows[1][0] == "`flutter` †" and rows[0][0] == "`gust`"
    md = render_report(res, tmp_path).to_markdown()
    assert "† Quiet episodes (`flutter` 2 of 12)" in md
    head, table = glance.return_table(res)
    assert head == ["scenario", "n", *[f"`{c}`" for c in CONTROLLERS]]
    ret = glance.return_iqm(res, "gust")
    assert table[0][3].strip("*") == glance.fmt_iv(ret["lqr"])
    assert _bold(table[0][3]) and not _bold(table[0][5])  # the clairvoyant bound is not best
    lqr = np.array([e["return"] for e in res["episodes"] if e["scenario"] == "gust"
                    and e["controller"] == "lqr"])  # fmt: skip
    assert ret["lqr"]["estimate"] == pytest.approx(np.mean(np.sort(lqr)[3:9]))  # IQM of 12


def test_how_the_runs_ended_is_one_table_per_algorithm_and_scenario(tmp_path):
    results = _results()
    assert glance.convergence_table(results)[1] == []  # fixed budgets: no table
    assert "plateau or cap" not in render_report(results, tmp_path).to_markdown()
    ends = [("plateau", 1500), ("cap", 4096), ("plateau", 2000), ("plateau", 3000)]
    for run, (stopped, steps) in zip(results["metadata"]["training_runs"], ends):
        run["convergence"] = {"criterion": "B(t) - B(3t/4) < f * gap", "fraction": 0.02,
                              "min_timesteps": 1024, "stopped": stopped, "steps": steps,
                              "cap": 4096}  # fmt: skip
    head, rows = glance.convergence_table(results)
    assert head[:5] == ["controller", "scenario", "runs", "plateau", "cap"]
    assert [r[:7] for r in rows] == [
        ["`ppo`", "`gust`", "2", "1", "1", "2798 [1500, 4096]", "4096"],
        ["`ppo`", "`flutter`", "2", "2", "0", "2500 [2000, 3000]", "4096"],
    ]
    # each run's IQM efficacy, in the order of its env steps (gust: seed 0 stopped first)
    for row, sc in zip(rows, ("gust", "flutter")):
        runs = sorted(
            (r["convergence"]["steps"], r["train_seed"])
            for r in results["metadata"]["training_runs"]
            if r["scenario"] == sc
        )
        want = [
            trim_mean([e["efficacy"] for e in results["episodes"] if e["scenario"] == sc
                       and e["controller"] == "ppo" and e["train_seed"] == seed], 0.25)
            for _, seed in runs
        ]  # fmt: skip
        assert row[7] == ", ".join(f"{w:.2g}" for w in want)
    md = render_report(results, tmp_path).to_markdown()
    assert md.index("## Training runs: plateau or cap") > md.index("## Returns")
