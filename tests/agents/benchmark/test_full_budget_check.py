"""docs/tuning/v2/td3-gust-full-budget.json is what scripts/full_budget_check.py gives."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
RECORD = ROOT / "docs" / "tuning" / "v2" / "td3-gust-full-budget.json"


def test_the_committed_record_is_the_scripts_output_of_its_committed_inputs(tmp_path):
    rec = json.loads(RECORD.read_text())
    args = rec["command"].split()[2:]  # after "python scripts/full_budget_check.py"
    at = args.index("--record")
    args[at + 1] = str(tmp_path / "again.json")
    out = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "full_budget_check.py"), *args],
        capture_output=True, text=True, cwd=ROOT, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    again = json.loads((tmp_path / "again.json").read_text())
    assert {k: v for k, v in again.items() if k != "command"} == {
        k: v for k, v in rec.items() if k != "command"
    }
    # what the docs say of it: above the open loop (CI clear of 0), below the benchmark's LQG
    lqg = json.loads((ROOT / "results" / "standard" / "results.json").read_text())
    lqg_iqm = lqg["statistics"]["gust"]["controllers"]["lqg"]["efficacy_iqm"]["estimate"]
    full = rec["iqm_efficacy"]["full_budget"]
    assert full["ci_low"] > 0 and full["estimate"] < lqg_iqm
