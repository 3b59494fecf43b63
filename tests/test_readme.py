"""The README's generated claims agree with the records they come from."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_headline_sentence_is_the_committed_records():
    """README's PPO-vs-LQG sentence is ``headline_sentence`` of docs/img/headline_ppo_gust.json."""
    headline = _script("headline_ppo_gust")
    record = json.loads(headline.OUT.read_text())
    text = (ROOT / "README.md").read_text()
    block = text.split(headline.BEGIN)[1].split(headline.END)[0].strip()
    assert block == headline.headline_sentence(record)
    # the claim is what the record carries: the CI's lower end against LQG's IQM, the clock
    iv = record["ppo_efficacy_iqm"]
    assert record["beats_lqg"] == (iv["ci_low"] > record["lqg_efficacy_iqm"])
    assert record["within_limit"] == (record["max_train_wall_s"] <= headline.LIMIT_S)
    assert len(record["train_seeds"]) >= 5 and iv["n"] >= 30
