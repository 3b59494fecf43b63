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


# Keys of an rl-zoo3 hyperparameter block that are not keyword arguments of the algorithm.
_ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "noise_type", "noise_std"}


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_agent_configs_are_valid_rl_zoo3_blocks(algo):
    import inspect

    import yaml

    from agents.registry import ENV_ID
    from agents.sb3 import _algo_class
    from wing_env.resources import config_text

    data = yaml.safe_load(config_text("agents", algo))
    assert list(data) == [ENV_ID] == ["wing_env/GustAlleviation-v1"]
    block = data[ENV_ID]
    allowed = set(inspect.signature(_algo_class(algo).__init__).parameters) - {"self", "env"}
    unknown = set(block) - _ZOO_KEYS - allowed
    assert not unknown, f"{algo}.yaml: keys neither rl-zoo3's nor {algo}'s: {sorted(unknown)}"
    assert isinstance(block["policy_kwargs"], str)  # rl-zoo3 evaluates the "dict(...)" string


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_rl_zoo3_trains_and_saves_with_the_shipped_config(algo, tmp_path):
    """The README's rl-zoo3 command, shortened (tiny rollout / warm-up via -params)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    pytest.importorskip("rl_zoo3")
    root = Path(__file__).resolve().parents[2]
    small = {"ppo": ["n_envs:2", "n_steps:128"], "td3": ["learning_starts:32", "batch_size:16"]}
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo]
    cmd += ["--env", "wing_env/GustAlleviation-v1", "--gym-packages", "wing_env"]
    cmd += ["-n", "256", "-conf", f"configs/agents/{algo}.yaml", "-f", str(tmp_path)]
    cmd += ["--eval-freq", "-1", "--seed", "0", "--log-interval", "-2", "-params", *small[algo]]
    env = dict(os.environ, PYTHONPATH=str(root), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    res = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    (run,) = (tmp_path / algo).glob("wing_env-GustAlleviation-v1_*")
    model = run / "wing_env-GustAlleviation-v1.zip"
    assert model.stat().st_size > 0
    assert (run / "wing_env-GustAlleviation-v1" / "vecnormalize.pkl").exists()

    from agents.sb3 import _algo_class

    policy = _algo_class(algo).load(model, device="cpu")
    obs, _ = make_env("gust").reset(seed=0)
    action, _ = policy.predict(obs, deterministic=True)
    assert action.shape == (1,) and np.all(np.abs(action) <= 1.0)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_policy_fast_path_matches_sb3_predict(algo, tmp_path):
    out = train(
        algo, "gust", seed=2, timesteps=128, out=tmp_path / algo, n_envs=1, progress_bar=False
    )
    pol = SB3Policy(out, algo=algo)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs = (3.0 * rng.standard_normal(pol.model.observation_space.shape)).astype(np.float32)
        ref, _ = pol.model.predict(obs, deterministic=True)
        np.testing.assert_array_equal(pol._predict(obs), np.asarray(ref, dtype=np.float32))
