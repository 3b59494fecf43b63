"""Training callbacks of :func:`agents.sb3.train`, at module level so they can be tested.

- :class:`AtomicCheckpoint`: model + VecNormalize about every ``ckpt_steps`` env steps, written
  atomically; on-policy runs save at rollout boundaries, so a resumed run walks the same grid.
- :class:`SeededEval`: SB3's EvalCallback re-seeded with the same evaluation-callback seed
  (:data:`agents.registry.EVAL_SEED`) at every evaluation, so the learning curve compares the
  policy on the same episodes throughout.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from agents.registry import EVAL_CALLBACK_SEEDS, EVAL_SEED

__all__ = ["AtomicCheckpoint", "SeededEval"]


class AtomicCheckpoint(BaseCallback):
    """Checkpoint ``model_<steps>_steps.zip`` + ``vecnormalize_<steps>_steps.pkl`` atomically.

    Parameters
    ----------
    folder : str or Path
        The run's ``checkpoints/`` folder.
    ckpt_steps : int
        Env steps between checkpoints (>= 1).
    on_policy : bool
        Save at rollout starts (after an update) instead of at any step.
    save : callable
        ``save(model, folder, suffix)`` writing both files (:func:`agents.sb3._save_run`).
    start_steps : int
        ``num_timesteps`` of the model when training (re)starts.
    """

    def __init__(
        self,
        folder: str | Path,
        ckpt_steps: int,
        on_policy: bool,
        save: Callable[[Any, Path, str], None],
        start_steps: int = 0,
    ) -> None:
        super().__init__(verbose=0)
        if ckpt_steps < 1:
            raise ValueError(f"checkpoint_freq = {ckpt_steps}: must be >= 1")
        self.folder = Path(folder)
        self.ckpt_steps = int(ckpt_steps)
        self.on_policy = bool(on_policy)
        self.save = save
        self.last = int(start_steps)

    def _save(self, force: bool = False) -> None:
        steps = self.model.num_timesteps
        if steps > self.last and (force or steps - self.last >= self.ckpt_steps):
            self.save(self.model, self.folder, f"_{steps}_steps")
            self.last = steps

    def _on_rollout_start(self) -> None:
        if self.on_policy:
            self._save()

    def _on_training_end(self) -> None:
        self._save(force=True)

    def _on_step(self) -> bool:
        if not self.on_policy:
            self._save()
        return True


class SeededEval(EvalCallback):
    """EvalCallback that evaluates on the same seeded episodes every time.

    Parameters
    ----------
    *args, **kwargs
        Those of ``stable_baselines3.common.callbacks.EvalCallback``.
    eval_seed : int
        Seed of the evaluation env at every evaluation; must lie in the evaluation-callback
        range (:data:`agents.registry.EVAL_CALLBACK_SEEDS`).
    """

    def __init__(self, *args: Any, eval_seed: int = EVAL_SEED, **kwargs: Any) -> None:
        if eval_seed not in EVAL_CALLBACK_SEEDS:
            raise ValueError(
                f"eval_seed = {eval_seed}: must be in [{EVAL_CALLBACK_SEEDS.start}, "
                f"{EVAL_CALLBACK_SEEDS.stop})"
            )
        super().__init__(*args, **kwargs)
        self.eval_seed = int(eval_seed)

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.eval_seed)
        return super()._on_step()
