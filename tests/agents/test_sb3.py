import json

import numpy as np
import pytest

from agents.evaluate import make_env, run_episode
from agents.sb3 import (
    SB3Policy,
    _parse_policy_kwargs,
    latest_checkpoint,
    load_hyperparameters,
    train,
)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_short_training_save_load_and_deterministic_eval(algo, tmp_path):
    out = train(
        algo,
        "gust",
        seed=1,
        timesteps=256,
        out=tmp_path / algo,
        n_envs=2 if algo == "ppo" else 1,
        progress_bar=False,
        eval_episodes=1,
    )
    assert (out / "model.zip").exists()
    assert (out / "vecnormalize.json").exists()
    assert (out / ".wing-env-output.json").exists()
    assert latest_checkpoint(out) is not None
    settings = json.loads((out / "run.json").read_text())
    assert settings["algo"] == algo and settings["timesteps"] == 256
    env = make_env("gust")
    pol = SB3Policy(out, algo=algo)
    a = run_episode(env, pol, seed=3)
    b = run_episode(env, SB3Policy(out, algo=algo), seed=3)
    assert a["return"] == b["return"]
    np.testing.assert_array_equal(a["tip_deflection"], b["tip_deflection"])


def test_hyperparameter_files_and_policy_kwargs():
    for algo in ("ppo", "sac", "td3"):
        hp = load_hyperparameters(algo)
        assert hp["n_envs"] >= 1 and hp["n_timesteps"] >= 1
        assert isinstance(hp["policy_kwargs"], dict)
    assert _parse_policy_kwargs("dict(net_arch=[64, 64], log_std_init=-1.0)") == {
        "net_arch": [64, 64],
        "log_std_init": -1.0,
    }
    with pytest.raises(ValueError, match="policy_kwargs"):
        _parse_policy_kwargs("dict(act=__import__('os'))")
    with pytest.raises(ValueError, match="algo"):
        load_hyperparameters("dqn")


def test_corrupt_model_is_a_clear_error(tmp_path):
    (tmp_path / "model.zip").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match="corrupt or truncated"):
        SB3Policy(tmp_path)
    with pytest.raises(ValueError, match="not found"):
        SB3Policy(tmp_path / "nothing")
