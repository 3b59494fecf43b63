import re
from pathlib import Path

import gymnasium as gym
import pytest

from agents import registry
from agents.envs import make_env

ROOT = Path(__file__).resolve().parents[2]


def test_every_controller_has_a_kind_and_a_lazy_factory():
    for spec in registry.CONTROLLERS.values():
        assert spec.kind in ("model-based", "learned")
        assert re.fullmatch(r"[\w.]+:\w+", spec.factory)
    assert registry.ALGOS == registry.LEARNED == ("ppo", "sac", "td3", "ppo+lqg")
    for name in ("openloop", "lqr", "lqr-fixed", "lqg", "mpc", "mpc-lqg", "clairvoyant"):
        assert registry.get(name).kind == "model-based"
    assert registry.get("lqr-fixed").mach_varying_only


def test_env_id_is_registered_and_used():
    import wing_env

    assert registry.ENV_ID == wing_env.ENV_ID == "wing_env/GustAlleviation-v2"  # the default
    assert registry.ENV_ID in gym.registry
    env = make_env("boom")
    assert env.spec.id == registry.ENV_ID
    assert env.unwrapped.scenario_set == "v2"  # the v2 scenario set
    env.close()
    v1 = make_env("boom", wing_env.ENV_ID_V1)  # a recorded v1 run's env
    assert v1.spec.id == wing_env.ENV_ID_V1 and v1.unwrapped.scenario_set == "v1"
    v1.close()
    with pytest.raises(ValueError, match="env_id = 'nope': allowed wing_env/GustAlleviation-v1"):
        make_env("gust", "nope")


def test_the_v1_standard_preset_is_pinned_to_v1():
    import wing_env
    from agents.benchmark.presets import FULL, PRESETS, QUICK

    assert PRESETS["standard-v1"]["env_id"] == wing_env.ENV_ID_V1
    # the default id, v2
    assert all("env_id" not in p for p in (FULL, QUICK, PRESETS["standard"]))


def test_names_and_env_id_are_written_once():
    """The algorithm tuple and the env id appear only in the registry (agents/, the CLI)."""
    files = [
        *sorted((ROOT / "agents").rglob("*.py")),
        *sorted((ROOT / "wing_env" / "cli").glob("*.py")),
    ]
    assert len(files) > 20
    for path in files:
        if path.name == "registry.py":
            continue
        text = path.read_text()
        assert not re.search(r"[(\[]\s*[\"']ppo[\"'],\s*[\"']sac[\"'],\s*[\"']td3[\"']", text), path
        assert not re.search(r"[\"']wing_env/GustAlleviation-v\d", text), path  # a literal


def test_make_controller_builds_and_names_errors():
    env = make_env("gust")
    assert registry.make_controller("lqr", env).name == "lqr"
    assert registry.make_controller("openloop", env).name == "openloop"
    with pytest.raises(ValueError, match="allowed"):
        registry.make_controller("nope", env)
    with pytest.raises(ValueError, match="needs --model"):
        registry.make_controller("ppo", env)
    with pytest.raises(ValueError, match="algo = 'dqn'"):
        registry.algo_class("dqn")
    env.close()


def test_availability_is_checked_without_building():
    assert registry.is_available("lqr") and registry.is_available("ppo")
    fake = registry.ControllerSpec("x", "model-based", "agents.no_such_module:X", "")
    registry.CONTROLLERS["x"] = fake
    try:
        assert not registry.is_available("x")
        with pytest.raises(ValueError, match="not available"):
            registry.make_controller("x", None)
    finally:
        del registry.CONTROLLERS["x"]
