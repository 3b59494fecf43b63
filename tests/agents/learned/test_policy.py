import json

import numpy as np
import pytest

from agents.envs import make_env
from agents.evaluate import run_episode
from agents.learned.hyperparams import load_hyperparameters, parse_policy_kwargs
from agents.learned.policy import SB3Policy
from agents.learned.run_folder import latest_checkpoint
from agents.learned.train import train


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
    assert parse_policy_kwargs("dict(net_arch=[64, 64], log_std_init=-1.0)") == {
        "net_arch": [64, 64],
        "log_std_init": -1.0,
    }
    with pytest.raises(ValueError, match="policy_kwargs"):
        parse_policy_kwargs("dict(act=__import__('os'))")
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

    from agents.registry import ENV_ID, algo_class
    from wing_env.resources import config_text

    data = yaml.safe_load(config_text("agents", algo))
    # one block per env id: v1's (results/standard-v1/) and the default's (v2)
    assert (
        list(data)
        == ["wing_env/GustAlleviation-v1", ENV_ID]
        == [
            "wing_env/GustAlleviation-v1",
            "wing_env/GustAlleviation-v2",
        ]
    )
    # v1's block is the one results/standard-v1/ was trained with (its recorded config hash)
    _assert_v1_block_is_the_committed_runs(algo)
    block = data[ENV_ID]
    allowed = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "env"}
    unknown = set(block) - _ZOO_KEYS - allowed
    assert not unknown, f"{algo}.yaml: keys neither rl-zoo3's nor {algo}'s: {sorted(unknown)}"
    assert isinstance(block["policy_kwargs"], str)  # rl-zoo3 evaluates the "dict(...)" string


def _assert_v1_block_is_the_committed_runs(algo: str) -> None:
    import json
    from pathlib import Path

    from agents.benchmark.provenance import config_hash
    from agents.learned.hyperparams import load_hyperparameters

    # the committed v1 run (results/standard/ is the v2 rerun's, trained with the v2 blocks)
    results = Path(__file__).resolve().parents[3] / "results" / "standard-v1" / "results.json"
    meta = json.loads(results.read_text())["metadata"]
    assert meta["env_id"] == "wing_env/GustAlleviation-v1"
    hp = load_hyperparameters(algo, env_id="wing_env/GustAlleviation-v1")
    assert config_hash(hp) == meta["config_sha256"]["agents"][algo]


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "td3"])
def test_rl_zoo3_trains_and_saves_with_the_shipped_config(algo, tmp_path):
    """The README's rl-zoo3 command, shortened (tiny rollout / warm-up via -params)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    pytest.importorskip("rl_zoo3")
    root = Path(__file__).resolve().parents[3]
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

    from agents.registry import algo_class

    policy = algo_class(algo).load(model, device="cpu")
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


def _episode(policy, raw, reset=True):
    if reset:
        policy.reset(7, {})
    return np.array([policy.act(o) for o in raw])


def test_frame_stack_policy_equals_sb3_on_vec_frame_stack(stacked_run, stacked_reference):
    settings = json.loads((stacked_run / "run.json").read_text())
    assert settings["hyperparameters"]["frame_stack"] == 3
    raw, expected = stacked_reference
    assert len(raw) > 10
    pol = SB3Policy(stacked_run, algo="ppo")
    assert pol.frame_stack == 3
    assert pol.model.observation_space.shape == (3 * raw[0].size,)
    # trained and evaluated through VecFrameStack: the saved normalisation is single-frame
    assert np.shape(pol.filter.mean) == raw[0].shape
    got = _episode(pol, raw)
    np.testing.assert_allclose(got, np.asarray(expected), rtol=0, atol=1e-5)
    assert np.ptp(got) > 0  # not a constant policy: the comparison means something
    # a policy shown only the newest frame (zeros before it) acts the same at the first step
    # only: the agreement above checks the history, not just the newest observation
    newest_only = []
    for o in raw:
        pol.reset()
        newest_only.append(pol.act(o))
    newest_only = np.array(newest_only)
    np.testing.assert_array_equal(newest_only[0], got[0])
    assert np.max(np.abs(newest_only[1:] - got[1:])) > 1e-4


def test_frame_stack_history_is_cleared_by_reset(stacked_run, stacked_reference):
    raw, _ = stacked_reference
    pol = SB3Policy(stacked_run, algo="ppo")
    first = _episode(pol, raw)
    np.testing.assert_array_equal(_episode(pol, raw), first)  # the same episode, the same actions
    carried = _episode(pol, raw, reset=False)  # the previous episode's frames still in the stack
    assert np.any(carried[:2] != first[:2])
    # run_episode resets the controller: two evaluations of one seed are identical
    env = make_env("gust")
    a, b = run_episode(env, pol, seed=4), run_episode(env, pol, seed=4)
    np.testing.assert_array_equal(a["control_moment"], b["control_moment"])


def test_frame_stack_run_refuses_single_frame_observations(stacked_run, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(stacked_run, copy)
    rec = json.loads((copy / "run.json").read_text())
    del rec["hyperparameters"]["frame_stack"]  # as if trained without stacking
    (copy / "run.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match=r"shape \(\d+,\), scenario 'gust' gives \(\d+,\)"):
        SB3Policy(copy, algo="ppo")
    rec["hyperparameters"]["frame_stack"] = 17
    (copy / "run.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="frame_stack = 17: allowed integers 1 to 16"):
        SB3Policy(copy, algo="ppo")
