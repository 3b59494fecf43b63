from types import SimpleNamespace

import pytest
from stable_baselines3.common.callbacks import EvalCallback

from agents.callbacks import AtomicCheckpoint, SeededEval
from agents.envs import make_env
from agents.registry import EVAL_SEED


def _drive(cb, steps, rollout_every=None):
    saved = []
    cb.save = lambda model, folder, suffix: saved.append(suffix)
    cb.model = SimpleNamespace(num_timesteps=cb.last)
    for t in range(cb.last + 1, steps + 1):
        cb.model.num_timesteps = t
        if rollout_every and t % rollout_every == 0:
            cb._on_rollout_start()
        cb._on_step()
    cb._on_training_end()
    return saved


def test_off_policy_checkpoints_every_ckpt_steps_and_at_the_end():
    cb = AtomicCheckpoint("ck", ckpt_steps=4, on_policy=False, save=None)
    assert _drive(cb, 10) == ["_4_steps", "_8_steps", "_10_steps"]


def test_on_policy_checkpoints_only_at_rollout_boundaries_and_resume_start():
    cb = AtomicCheckpoint("ck", ckpt_steps=4, on_policy=True, save=None)
    assert _drive(cb, 12, rollout_every=6) == ["_6_steps", "_12_steps"]
    resumed = AtomicCheckpoint("ck", ckpt_steps=4, on_policy=True, save=None, start_steps=12)
    assert _drive(resumed, 12) == []  # nothing new to save


def test_checkpoint_frequency_is_validated():
    with pytest.raises(ValueError, match="checkpoint_freq = 0"):
        AtomicCheckpoint("ck", ckpt_steps=0, on_policy=False, save=None)


def test_seeded_eval_reseeds_at_every_evaluation(monkeypatch):
    monkeypatch.setattr(EvalCallback, "_on_step", lambda self: True)
    cb = SeededEval(make_env("gust"), eval_freq=3, n_eval_episodes=1, warn=False)
    seeds = []
    cb.eval_env = SimpleNamespace(seed=seeds.append)
    for n in range(1, 8):
        cb.n_calls = n
        cb._on_step()
    assert seeds == [EVAL_SEED, EVAL_SEED]
    with pytest.raises(ValueError, match="eval_seed = 5"):
        SeededEval(make_env("gust"), eval_seed=5)
