"""Tiny trained runs shared by the export and evaluate-refusal tests (trained once per session)."""

from pathlib import Path

import pytest

from agents.registry import ENV_ID

# small nets, few steps, a few gradient updates: seconds per run on one core
_TINY = {
    "ppo": {
        "n_steps": 64,
        "batch_size": 32,
        "n_epochs": 1,
        "policy_kwargs": '"dict(net_arch=[16, 16], log_std_init=-1.0)"',
    },
    "sac": {
        "learning_starts": 32,
        "batch_size": 32,
        "buffer_size": 1000,
        "policy_kwargs": '"dict(net_arch=[16, 16])"',
    },
    "td3": {
        "learning_starts": 32,
        "batch_size": 32,
        "buffer_size": 1000,
        "noise_type": "normal",
        "noise_std": 0.1,
        "policy_kwargs": '"dict(net_arch=[16, 16])"',
    },
}
TINY_STEPS = {"ppo": 64, "sac": 64, "td3": 64}


def _config(algo: str, folder: Path) -> Path:
    lines = [f"{ENV_ID}:", "  n_envs: 1", "  n_timesteps: 64", "  policy: MlpPolicy"]
    lines += ["  normalize: true"]
    lines += [f"  {k}: {v}" for k, v in _TINY[algo].items()]
    path = folder / f"{algo}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="session")
def tiny_runs(tmp_path_factory) -> dict[str, Path]:
    """algo -> a run folder trained for a few dozen steps on ``gust`` (seed 3)."""
    from agents.sb3 import train

    root = tmp_path_factory.mktemp("tiny-runs")
    runs = {}
    for algo, steps in TINY_STEPS.items():
        runs[algo] = train(
            algo,
            "gust",
            seed=3,
            timesteps=steps,
            out=root / algo,
            config=_config(algo, root),
            eval_episodes=1,
            eval_freq=steps,
            checkpoint_freq=steps,
            progress_bar=False,
        )
    return runs


@pytest.fixture(scope="session")
def tiny_policies(tiny_runs, tmp_path_factory) -> dict[str, Path]:
    """algo -> the exported policy folder of :func:`tiny_runs`."""
    from agents.policy_export import export_policy

    root = tmp_path_factory.mktemp("tiny-policies")
    return {algo: export_policy(run, root / algo) for algo, run in tiny_runs.items()}
