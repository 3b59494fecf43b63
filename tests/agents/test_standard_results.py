"""The committed standard runs (results/standard-v1/, results/standard/): their contracts, and
their policies reproduce their records."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from agents.evaluate import evaluate  # noqa: E402

RESULTS_DIR = Path(__file__).resolve().parents[2] / "results"
ROOT = RESULTS_DIR / "standard-v1"
RESULTS = ROOT / "results.json"
V2 = RESULTS_DIR / "standard"
#: The committed runs: their folder and the preset that made them.
RUNS = {"standard-v1": ROOT, "standard": V2}

pytestmark = pytest.mark.skipif(not RESULTS.is_file(), reason="no committed v1 standard run")
needs_v2 = pytest.mark.skipif(
    not (V2 / "results.json").is_file(), reason="no committed v2 standard run"
)


def _runs(folder: Path = ROOT):
    if not (folder / "results.json").is_file():
        return []
    data = json.loads((folder / "results.json").read_text())
    runs = data["metadata"]["training_runs"]
    first = {}
    for r in runs:  # one training run per algorithm
        first.setdefault(r["algo"], r)
    return [(folder.name, r) for r in first.values()]


def test_a_killed_and_resumed_repeat_gave_the_committed_results():
    """results/standard-v1/resume-check.json: a repeat of the v1 run, killed and resumed."""
    from agents.benchmark.compare import canonical_sha256

    check = json.loads((ROOT / "resume-check.json").read_text())
    committed, repeat = check["files"]
    assert check["identical"] and not check["differences"]
    assert repeat["any_training_resumed"] is True
    kinds = repeat["training_runs"]
    assert any(k.startswith("reused=false, retrained_after_interruption=true") for k in kinds)
    assert any(k.startswith("reused=true") for k in kinds)
    # the committed file is the one the record compared
    digest = canonical_sha256(json.loads(RESULTS.read_text()))
    assert digest == committed["sha256_without_bookkeeping"] == repeat["sha256_without_bookkeeping"]


def test_the_standard_run_meets_its_own_contract():
    data = json.loads(RESULTS.read_text())
    meta = data["metadata"]
    runs = meta["training_runs"]
    algos = {r["algo"] for r in runs}
    assert algos == {"ppo", "sac", "td3"}
    for algo in algos:
        for sc in data["scenarios"]:
            seeds = {r["train_seed"] for r in runs if r["algo"] == algo and r["scenario"] == sc}
            assert len(seeds) >= 5, (algo, sc)
    for r in runs:
        assert (ROOT / r["policy"] / "policy.npz").is_file()
    assert data["targets"], "the targets are reported"


@needs_v2
@pytest.mark.skipif(
    not (V2 / "resume-check.json").is_file(), reason="no resume check of the v2 run"
)
def test_the_killed_and_resumed_v2_run_equals_an_uninterrupted_repeat():
    """results/standard/resume-check.json: the committed v2 run was killed once while training
    and resumed; an uninterrupted repeat of it gave the same results.json."""
    from agents.benchmark.compare import canonical_sha256

    check = json.loads((V2 / "resume-check.json").read_text())
    committed, repeat = check["files"]
    assert check["identical"] and not check["differences"]
    assert committed["any_training_resumed"] is True and repeat["any_training_resumed"] is False
    kinds = committed["training_runs"]
    assert any(k.startswith("reused=false, retrained_after_interruption=true") for k in kinds)
    assert any(k.startswith("reused=true") for k in kinds)
    digest = canonical_sha256(json.loads((V2 / "results.json").read_text()))
    assert digest == committed["sha256_without_bookkeeping"] == repeat["sha256_without_bookkeeping"]


@needs_v2
def test_the_v2_standard_run_is_the_preset_trained_to_its_plateau_criterion():
    """results/standard/: the v2 preset's plan, each run's convergence record, its policies."""
    from agents.benchmark.presets import STANDARD
    from agents.registry import ENV_ID, LEARNED

    data = json.loads((V2 / "results.json").read_text())
    meta = data["metadata"]
    assert meta["env_id"] == ENV_ID
    assert tuple(data["scenarios"]) == STANDARD["scenarios"]
    assert len(data["episodes"]) and data["episodes_per_scenario"] == STANDARD["episodes"]
    runs = meta["training_runs"]
    learned = [c for c in STANDARD["controllers"] if c in LEARNED]
    for algo in learned:
        where = STANDARD.get("controller_scenarios", {}).get(algo, STANDARD["scenarios"])
        want = STANDARD["train_seeds_per_algo"].get(algo, STANDARD["train_seeds"])
        for sc in STANDARD["scenarios"]:
            seeds = {r["train_seed"] for r in runs if r["algo"] == algo and r["scenario"] == sc}
            assert len(seeds) == (want if sc in where else 0), (algo, sc)
    assert {r["algo"] for r in runs} == set(learned)
    for r in runs:
        assert (V2 / r["policy"] / "policy.npz").is_file()
        conv = r["convergence"]
        assert conv["fraction"] == STANDARD["plateau_fraction"]
        assert conv["stopped"] in ("plateau", "cap"), r["folder"]
        # a run trains whole steps of all its envs: up to n_envs - 1 env steps past its cap
        n_envs = int(data["agents"][r["algo"]]["n_envs"])
        assert conv["cap"] == r["timesteps"]
        assert conv["min_timesteps"] <= conv["steps"] < conv["cap"] + n_envs, r["folder"]
        if conv["stopped"] == "plateau":  # the criterion held where the run stopped
            assert conv["improvement"] < conv["threshold"], r["folder"]
    assert data["targets"], "the targets are reported"


# Matrix products are bit-reproducible only on the BLAS kernel the run was made on (OpenBLAS
# picks one per processor; agents.benchmark.provenance.blas_kernel). The committed v1 run
# predates that record. Measured on an AMD EPYC (OpenBLAS Haswell kernel) against the committed
# file: returns, peaks and RMS values agree to 1.3e-9 relative, the efficacy to 6e-9; the
# ``*_pct`` reductions (near-zero differences of two peaks, in percentage points) to 2e-9 points
# absolute. Off the recorded kernel floats are compared at RTOL (and ``*_pct`` at PCT_ABS);
# on the recorded kernel bit for bit.
RTOL = 1e-7
PCT_ABS = 1e-6


def _tolerances(data: dict) -> tuple[float, float]:
    from agents.benchmark.provenance import blas_kernel

    return (0.0, 0.0) if data["packages"].get("blas") == blas_kernel() else (RTOL, PCT_ABS)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "run"), _runs(ROOT) + _runs(V2), ids=lambda x: x if isinstance(x, str) else x["algo"]
)
def test_a_committed_policy_reproduces_its_records(name, run):
    folder = RUNS[name]
    data = json.loads((folder / "results.json").read_text())
    rtol, pct_abs = _tolerances(data)
    seeds = data["metadata"]["seeds"]["episodes"][:5]
    algo, sc = run["algo"], run["scenario"]
    got = evaluate([algo], sc, len(seeds), seeds[0], models={algo: str(folder / run["policy"])})
    mine = [e for e in got["episodes"] if e["controller"] == algo]
    assert len(mine) == len(seeds)
    ref = {
        e["episode_seed"]: e
        for e in data["episodes"]
        if e["scenario"] == sc and e["controller"] == algo and e["train_seed"] == run["train_seed"]
    }
    for e in mine:
        b = ref[e["episode_seed"]]
        assert e.keys() == b.keys()
        for k, v in e.items():
            if isinstance(v, float) and math.isnan(v):
                assert math.isnan(b[k]), k
            elif isinstance(v, float) and not isinstance(b[k], bool):
                tol = {"abs": pct_abs, "rel": 0.0} if k.endswith("_pct") else {"rel": rtol}
                assert v == pytest.approx(b[k], **tol), k
            else:
                assert v == b[k], k
