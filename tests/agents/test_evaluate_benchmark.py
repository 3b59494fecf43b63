import json

import numpy as np
import pytest

from agents.benchmark import run_benchmark
from agents.evaluate import aggregate, bootstrap_ci, evaluate
from agents.executor import LocalExecutor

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


def test_process_pool_gives_the_same_numbers():
    a = evaluate(["lqr"], "boom", episodes=2, seed=0)
    b = evaluate(["lqr"], "boom", episodes=2, seed=0, executor=LocalExecutor(2))
    assert a["results"] == b["results"]


def test_aggregate_rejects_nothing_and_keeps_long_format():
    eps = [
        {
            "scenario": "s",
            "controller": "openloop",
            "seed": 0,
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


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    path = run_benchmark(
        "t",
        quick=True,
        scenarios=("gust",),
        episodes=2,
        timesteps=256,
        out_root=root / "reports",
        runs_root=root / "runs",
    )
    return root, path.parent


def test_quick_benchmark_report(bench):
    root, folder = bench
    data = json.loads((folder / "results.json").read_text())
    assert {r["metric"] for r in data["results"]} >= METRICS
    assert {r["controller"] for r in data["results"]} == {
        "openloop",
        "lqr",
        "lqg",
        "clairvoyant",
        "ppo",
    }
    assert "gust" in data["scenarios"] and "numpy" in data["packages"]
    html = (folder / "report.html").read_text()
    assert html.count("data:image/png;base64") >= 2
    assert [p.name for p in (root / "reports").iterdir()] == ["t"]


def test_benchmark_results_are_byte_identical_for_the_same_seeds(bench, tmp_path):
    _, folder = bench
    again = run_benchmark(
        "t",
        quick=True,
        scenarios=("gust",),
        episodes=2,
        timesteps=256,
        out_root=tmp_path / "again",
        runs_root=tmp_path / "runs2",
    )
    assert (again.parent / "results.json").read_bytes() == (folder / "results.json").read_bytes()


def test_report_renders_in_headless_chromium(bench, tmp_path):
    import shutil
    import subprocess

    from matplotlib.image import imread

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium not installed (.ci/run installs it)")
    _, folder = bench
    shot = tmp_path / "shot.png"
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1100,2400",
        f"--screenshot={shot}",
        (folder / "report.html").as_uri(),
    ]
    subprocess.run(cmd, capture_output=True, timeout=120, check=True)
    img = imread(shot)[..., :3]
    assert img.shape[0] >= 2000 and img.shape[1] >= 1000
    dark = np.mean(img.sum(axis=2) < 1.5)  # text and lines
    blue = np.mean((img[..., 2] > 0.6) & (img[..., 0] < 0.35))  # the bar charts' tab:blue
    assert dark > 0.005, "page looks blank"
    assert blue > 0.002, "embedded plots did not render"
