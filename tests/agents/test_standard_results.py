"""The committed v1 standard run (results/standard-v1/): its policies reproduce its records."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

from agents.evaluate import evaluate  # noqa: E402

ROOT = Path(__file__).resolve().parents[2] / "results" / "standard-v1"
RESULTS = ROOT / "results.json"

pytestmark = pytest.mark.skipif(not RESULTS.is_file(), reason="no committed v1 standard run")


def _runs():
    if not RESULTS.is_file():
        return []
    data = json.loads(RESULTS.read_text())
    runs = data["metadata"]["training_runs"]
    first = {}
    for r in runs:  # one training run per algorithm
        first.setdefault(r["algo"], r)
    return list(first.values())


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
@pytest.mark.parametrize("run", _runs(), ids=lambda r: f"{r['algo']}-{r['scenario']}")
def test_a_committed_policy_reproduces_its_records(run):
    data = json.loads(RESULTS.read_text())
    rtol, pct_abs = _tolerances(data)
    seeds = data["metadata"]["seeds"]["episodes"][:5]
    algo, sc = run["algo"], run["scenario"]
    got = evaluate([algo], sc, len(seeds), seeds[0], models={algo: str(ROOT / run["policy"])})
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
