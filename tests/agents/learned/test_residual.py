"""The residual controller ppo+lqg: zero correction is LQG; batched wrapper = single controller."""

import numpy as np
import pytest

from agents.control.lqr import LQG
from agents.envs import make_env, scenario_set_of
from agents.learned.residual import (
    RESIDUAL_INPUTS,
    ResidualController,
    ResidualLQGVecEnv,
    residual_env,
)
from agents.learned.vec_adapter import make_sb3_vec_env
from agents.registry import ALGO_SPECS, ENV_ID, LEARNED, get

#: A short episode (steps of 1 ms) so that a few autoresets happen in a few dozen steps.
DURATION = 0.03


class _Zero:
    """A policy whose output is exactly 0."""

    def reset(self, seed=None, info=None):
        pass

    def act(self, z):
        return np.zeros(1, dtype=np.float32)


class _Fixed:
    """A fixed nonlinear policy of the augmented observation (rows), the same for both paths."""

    def __init__(self, n_in, seed=0):
        self.w = np.random.default_rng(seed).normal(0.0, 0.5, n_in)

    def reset(self, seed=None, info=None):
        pass

    def rows(self, z):
        return np.tanh(np.asarray(z, dtype=np.float64) @ self.w).astype(np.float32)

    def act(self, z):
        return self.rows(np.asarray(z).reshape(1, -1))


def test_registered_as_a_learned_controller():
    assert "ppo+lqg" in LEARNED and get("ppo+lqg").learned
    spec = ALGO_SPECS["ppo+lqg"]
    assert spec.residual == "lqg" and spec.sb3_class == ALGO_SPECS["ppo"].sb3_class
    assert ALGO_SPECS["ppo"].residual is None


@pytest.mark.parametrize("scenario", ["servo", "mach-random"])
def test_zero_correction_is_lqg_action_for_action(scenario):
    """With a policy output of exactly 0 the residual controller's actions are LQG's, bitwise.

    As the evaluator runs a learned controller: built once, then a fresh env per episode.
    """
    res = ResidualController(_Zero(), make_env(scenario), scale=1.0)
    env_a, env_b = make_env(scenario), make_env(scenario)  # not the env it was built on
    lqg = LQG(env_a)
    saturated, machs = 0, set()
    for seed in (11, 12):
        oa, ia = env_a.reset(seed=seed)
        ob, ib = env_b.reset(seed=seed)
        machs.add(ia["mach"])
        lqg.reset(seed, ia)
        res.reset(seed, ib)
        done = False
        while not done:
            a, b = lqg.act(oa), res.act(ob)
            assert a.dtype == b.dtype == np.float32
            np.testing.assert_array_equal(a, b)
            saturated += int(abs(float(a[0])) == 1.0)
            oa, _, ta, ua, _ = env_a.step(a)
            ob, _, tb, ub, _ = env_b.step(b)
            np.testing.assert_array_equal(oa, ob)
            done = ta or ua
            assert done == (tb or ub)
    if scenario == "servo":
        assert saturated > 0  # the command saturates: the clip is part of what is compared
    else:
        assert len(machs) == 2  # two plants: each episode gets its own gains


def _single_actions(scenario, policy, seed, steps, scale):
    """The actions of the single-env controller on one env, episodes back to back."""
    env = make_env(scenario, duration=DURATION)
    ctrl = ResidualController(policy, env, scale)
    obs, info = env.reset(seed=seed)
    ctrl.reset(seed, info)
    out = []
    for _ in range(steps):
        a = ctrl.act(obs)
        out.append(ctrl.lqg.last_action)  # the float64 action the estimator committed
        assert a[0] == np.float32(out[-1])
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            obs, info = env.reset()  # the same generator stream as the vector env's autoreset
            ctrl.reset(None, info)
    return np.array(out)


@pytest.mark.parametrize("scenario", ["servo", "mach-random"])
def test_batched_wrapper_equals_the_single_env_controller(scenario):
    """Across autoresets, and per env grid point (mach-random), the two give the same actions."""
    n, seed, steps, scale = 3, 40, 75, 0.7
    base = make_sb3_vec_env(
        n,
        seed,
        scenario,
        scenario_set=scenario_set_of(ENV_ID),
        dtype="float64",
        duration=DURATION,
    )
    venv = residual_env(base, "ppo+lqg", scale)
    assert isinstance(venv, ResidualLQGVecEnv) and residual_env(base, "ppo") is base
    n_obs = base.observation_space.shape[0]
    assert venv.observation_space.shape == (n_obs + len(RESIDUAL_INPUTS),)
    policy = _Fixed(n_obs + len(RESIDUAL_INPUTS))
    z = venv.reset()
    sent, ended = [], 0
    for _ in range(steps):
        venv.step_async(policy.rows(z)[:, None])
        sent.append(venv.lqg.action.copy())
        z, _, dones, infos = venv.step_wait()
        for i in np.flatnonzero(dones):
            assert infos[i]["terminal_observation"].shape == z.shape[1:]
            ended += 1
    assert ended >= 2 * n  # two autoresets per env
    sent = np.array(sent)
    if scenario == "mach-random":
        assert len(np.unique(venv.lqg.group)) > 1  # envs at different grid points
    for i in range(n):
        single = _single_actions(scenario, policy, seed + i, steps, scale)
        np.testing.assert_allclose(sent[:, i], single, rtol=0, atol=1e-9)
    assert np.ptp(sent) > 0.1  # a correction that moves the action: the comparison means something


@pytest.fixture(scope="module")
def tiny_residual_run(tmp_path_factory):
    """A ppo+lqg run of a few dozen steps on ``servo`` (scale 0.5) and its exported policy."""
    from agents.learned.export import export_policy
    from agents.learned.train import train

    root = tmp_path_factory.mktemp("residual")
    cfg = root / "ppo+lqg.yaml"
    cfg.write_text(
        f"{ENV_ID}:\n  n_envs: 2\n  n_timesteps: 64\n  n_steps: 32\n  batch_size: 32\n"
        "  n_epochs: 1\n  residual_scale: 0.5\n"
        '  policy_kwargs: "dict(net_arch=[16, 16], log_std_init=-2.0)"\n'
    )
    run = train(
        "ppo+lqg",
        "servo",
        seed=3,
        timesteps=64,
        out=root / "run",
        config=cfg,
        eval_episodes=1,
        eval_freq=64,
        checkpoint_freq=64,
        progress_bar=False,
    )
    return run, export_policy(run, root / "policy")


def _zero_output(ctrl):
    """Zero the last layer of the controller's policy network: its output is exactly 0."""
    pol = ctrl.policy
    if hasattr(pol, "model"):  # SB3Policy
        import torch

        with torch.no_grad():
            pol.model.policy.action_net.weight.zero_()
            pol.model.policy.action_net.bias.zero_()
    else:  # ExportedPolicy
        w, b = pol.layers[-1]
        pol.layers[-1] = (np.zeros_like(w), np.zeros_like(b))


def test_trained_run_and_export_load_as_the_residual_controller(tiny_residual_run):
    """Run folder and exported policy: same corrections; zeroed output: LQG exactly."""
    import json

    from agents.learned.exported import ExportedPolicy
    from agents.learned.policy import SB3Policy
    from agents.registry import make_controller

    run, exported = tiny_residual_run
    meta = json.loads((exported / "policy.json").read_text())
    assert meta["residual"] == {"controller": "lqg", "scale": 0.5, "inputs": list(RESIDUAL_INPUTS)}
    assert meta["observation"]["shape"] == [7] and len(meta["normalize"]["mean"]) == 9
    env = make_env("servo")
    a = make_controller("ppo+lqg", env, str(run), scenario="servo")
    b = make_controller("ppo+lqg", env, str(exported), scenario="servo")
    assert isinstance(a, ResidualController) and isinstance(a.policy, SB3Policy)
    assert isinstance(b.policy, ExportedPolicy) and a.scale == b.scale == 0.5
    assert float(a.policy.act(np.ones(9, np.float32))[0]) != 0.0  # a correction to compare
    obs, info = env.reset(seed=21)
    a.reset(21, info)
    b.reset(21, info)
    for _ in range(60):
        act_a, act_b = a.act(obs), b.act(obs)
        np.testing.assert_allclose(act_a, act_b, rtol=0, atol=1e-5)
        obs, *_ = env.step(act_a)
    for model in (run, exported):
        env_a, env_b = make_env("servo"), make_env("servo")
        lqg, ctrl = LQG(env_a), make_controller("ppo+lqg", env_b, str(model), scenario="servo")
        _zero_output(ctrl)
        oa, ia = env_a.reset(seed=22)
        ob, ib = env_b.reset(seed=22)
        lqg.reset(22, ia)
        ctrl.reset(22, ib)
        for _ in range(200):
            x, y = lqg.act(oa), ctrl.act(ob)
            np.testing.assert_array_equal(x, y)
            oa, *_ = env_a.step(x)
            ob, *_ = env_b.step(y)


def test_a_plain_ppo_model_is_not_a_residual_one(tiny_residual_run, tiny_runs):
    from agents.registry import make_controller
    from wing_env.report.io import ArtefactError

    env = make_env("gust")
    with pytest.raises(ArtefactError, match="trained with algo = 'ppo', not 'ppo\\+lqg'"):
        make_controller("ppo+lqg", env, str(tiny_runs["ppo"]), scenario="gust")
    run, _ = tiny_residual_run
    with pytest.raises(ArtefactError, match="trained with algo = 'ppo\\+lqg', not 'ppo'"):
        make_controller("ppo", make_env("servo"), str(run), scenario="servo")


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda m: m.pop("residual"), "residual: ppo\\+lqg needs"),
        (lambda m: m["residual"].update(scale=3.0), "residual.scale = 3.0: allowed"),
        (lambda m: m["residual"].update(inputs=["lqg_command"]), "residual.inputs = "),
        (lambda m: m.update(algo="ppo", output="clip"), "residual: ppo is not a residual"),
    ],
)
def test_exported_residual_block_is_checked(tiny_residual_run, tmp_path, edit, message):
    import json
    import shutil

    from agents.learned.exported import ExportedPolicy
    from wing_env.report.io import ArtefactError

    _, exported = tiny_residual_run
    folder = tmp_path / "policy"
    shutil.copytree(exported, folder)
    meta = json.loads((folder / "policy.json").read_text())
    edit(meta)
    (folder / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(ArtefactError, match=message):
        ExportedPolicy(folder)
