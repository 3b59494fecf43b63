"""The hyperparameter search: seeds in the tuning range, YAML the loader accepts."""

from __future__ import annotations

import pytest

pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from agents import seeds  # noqa: E402
from agents.learned.hyperparams import load_hyperparameters  # noqa: E402
from agents.tune import objective_seeds, render_agent_yaml, run_study, sample, trial_seed  # noqa: E402
from wing_env.config_core import ConfigError  # noqa: E402


def test_tuning_seeds_are_disjoint_from_the_benchmark_ranges():
    drawn = [trial_seed(n) + i for n in range(50) for i in range(8)] + objective_seeds(20)
    seeds.check_seeds({seeds.TUNING_SEEDS.name: drawn})
    for r in (seeds.TRAIN_SEEDS, seeds.EVAL_CALLBACK_SEEDS, seeds.EPISODE_SEEDS):
        assert not r.overlaps(seeds.TUNING_SEEDS)
        assert not any(s in r for s in drawn)
    assert set(objective_seeds(20)).isdisjoint(
        trial_seed(n) + i for n in range(50) for i in range(8)
    )


def test_too_many_trials_is_an_error():
    with pytest.raises(ConfigError, match="trial number"):
        trial_seed(10**6)


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_sampled_blocks_render_to_yaml_the_loader_accepts(algo, tmp_path):
    import optuna

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    trial = study.ask()
    hp = sample(algo, trial)
    path = tmp_path / f"{algo}.yaml"
    path.write_text(render_agent_yaml(algo, hp, 12345, ["test"]), encoding="utf-8")
    loaded = load_hyperparameters(algo, path)
    assert loaded["n_timesteps"] == 12345
    assert loaded["learning_rate"] == pytest.approx(hp["learning_rate"])
    assert loaded["n_envs"] == hp["n_envs"]


def test_a_tiny_study_records_every_trial_with_tuning_seeds():
    study = run_study("td3", "gust", trials=2, timesteps=600, episodes=2)
    assert len(study["trials"]) == 2
    assert study["best"]["mean_return"] == max(t["mean_return"] for t in study["trials"])
    for t in study["trials"]:
        assert t["train_seed"] in seeds.TUNING_SEEDS
    assert all(s in seeds.TUNING_SEEDS for s in study["objective"]["episode_seeds"])


def test_one_search_space_per_algorithm_td3_explores_by_action_noise():
    import optuna

    from agents.registry import ALGOS
    from agents.tune import BATCHED_SEARCH_SPACES, SEARCH_SPACES

    assert tuple(BATCHED_SEARCH_SPACES) == ALGOS  # the v2 search: every algorithm
    assert tuple(SEARCH_SPACES) == ("ppo", "sac", "td3")  # the v1 search
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    def trial():
        return optuna.create_study(sampler=optuna.samplers.RandomSampler(0)).ask()

    blocks = {a: sample(a, trial()) for a in ALGOS}
    assert blocks["td3"]["noise_type"] == "normal" and blocks["td3"]["noise_std"] > 0
    assert "noise_type" not in blocks["sac"] and "noise_type" not in blocks["ppo"]
    assert blocks["ppo+lqg"]["residual_scale"] in (0.25, 0.5, 1.0)
    assert blocks["ppo"]["n_envs"] >= 128 and sample("ppo", trial(), "v1")["n_envs"] == 8


def test_writing_one_env_ids_block_keeps_the_others():
    from wing_env import ENV_ID_V1, ENV_ID_V2

    existing = (
        "# PPO hyperparameters in rl-zoo3's format (one block per env id).\n"
        "# tuned on v1\n"
        f"{ENV_ID_V1}:\n  n_envs: 8\n  # a comment inside\n  gamma: 0.99\n"
        "# the v2 block\n"
        f"{ENV_ID_V2}:\n  n_envs: 4\n  gamma: 0.9\n"
    )
    hp = {"n_envs": 2, "gamma": 0.95}
    text = render_agent_yaml("ppo", hp, 1000, ["retuned"], env_id=ENV_ID_V2, existing=existing)
    v1_part = existing.split("# the v2 block")[0]
    assert text.startswith(v1_part)  # v1's block and its comments, byte for byte
    assert f"{ENV_ID_V2}:\n  n_envs: 2\n  n_timesteps: 1000.0\n  gamma: 0.95\n" in text
    assert "gamma: 0.9\n" not in text and text.count(f"{ENV_ID_V2}:") == 1
    # a new env id is appended; the file's blocks stay
    only_v1 = v1_part
    text2 = render_agent_yaml("ppo", hp, 1000, ["new"], env_id=ENV_ID_V2, existing=only_v1)
    assert text2.startswith(only_v1) and text2.rstrip().endswith("gamma: 0.95")
