"""Train to a plateau, not to a clock: the stopping criterion and its callback.

A run with a :class:`Plateau` trains up to its ``timesteps`` (the cap) and stops earlier at
the first callback evaluation where its learning curve has plateaued:

    at an evaluation at step t >= ``min_timesteps``, let B(s) be the best mean evaluation
    return of the evaluations at steps <= s. The curve has plateaued when the last quarter of
    the run so far improved the best return by less than ``fraction`` of the open-loop -> LQR
    gap on the same evaluation episodes:  B(t) - B(3t/4) < fraction * (R_LQR - R_open).

The gap is measured by the caller on the evaluation callback's episodes (the training layer
does not run controllers: ``agents.evaluate.reference_gap``). The verdict (plateaued or capped,
at which step, the improvement and the threshold) is written to ``convergence.json`` in the run
folder when the run ends, and the benchmark copies it into ``results.json``.

    >>> p = Plateau(fraction=0.02, min_timesteps=100, gap=50.0)
    >>> plateau_verdict(p, [50, 100, 150, 200], [-90.0, -60.0, -59.5, -59.4]).plateaued
    True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

__all__ = [
    "CONVERGENCE_FILE",
    "Plateau",
    "PlateauVerdict",
    "StopOnPlateau",
    "convergence_record",
    "plateau_verdict",
    "read_convergence",
]

#: The run folder's record of how its training ended.
CONVERGENCE_FILE = "convergence.json"
#: The tail of the run judged by the criterion (the last quarter).
WINDOW = 0.25


@dataclass(frozen=True)
class Plateau:
    """The plateau criterion of one run.

    Attributes
    ----------
    fraction : float
        Largest improvement of the best evaluation return over the last quarter of the run,
        as a fraction of ``gap``, that counts as a plateau (0 < fraction < 1).
    min_timesteps : int
        No stop before this many env steps (the run's minimum budget) [env steps].
    gap : float
        R_LQR - R_open: mean evaluation return of LQR minus the open loop's on the evaluation
        callback's episodes [-].
    """

    fraction: float
    min_timesteps: int
    gap: float

    def __post_init__(self) -> None:
        if not 0.0 < self.fraction < 1.0:
            raise ValueError(f"plateau fraction = {self.fraction}: must be in (0, 1)")
        if self.min_timesteps < 1:
            raise ValueError(f"plateau min_timesteps = {self.min_timesteps}: must be >= 1")
        if not math.isfinite(self.gap):
            raise ValueError(f"plateau gap = {self.gap}: must be finite")

    @property
    def threshold(self) -> float:
        """``fraction * gap`` (0 when LQR is no better than the open loop) [-]."""
        return self.fraction * max(self.gap, 0.0)

    def record(self) -> dict[str, Any]:
        """The settings as recorded in ``run.json`` (the gap rounded to 1e-9)."""
        out = asdict(self)
        out["gap"] = round(self.gap, 9)
        return out


@dataclass(frozen=True)
class PlateauVerdict:
    """The criterion at one evaluation.

    Attributes
    ----------
    plateaued : bool
        The criterion holds (and ``steps >= min_timesteps``).
    steps : int
        Env steps of the evaluation.
    improvement : float or None
        B(t) - B(3t/4) [-]; None when no evaluation lies at or before 3t/4.
    threshold : float
        ``fraction * gap`` [-].
    best_return : float
        B(t) [-].
    """

    plateaued: bool
    steps: int
    improvement: float | None
    threshold: float
    best_return: float


def plateau_verdict(
    plateau: Plateau, timesteps: Sequence[int], mean_returns: Sequence[float]
) -> PlateauVerdict:
    """The criterion at the last of the evaluations ``(timesteps, mean_returns)`` (in order)."""
    if not timesteps or len(timesteps) != len(mean_returns):
        raise ValueError("plateau_verdict: one mean return per evaluation, at least one")
    t = int(timesteps[-1])
    best = max(mean_returns)
    earlier = [r for s, r in zip(timesteps, mean_returns, strict=True) if s <= (1 - WINDOW) * t]
    improvement = None if not earlier else float(best - max(earlier))
    ok = t >= plateau.min_timesteps and improvement is not None
    ok = ok and improvement < plateau.threshold
    return PlateauVerdict(bool(ok), t, improvement, plateau.threshold, float(best))


class StopOnPlateau(BaseCallback):
    """``callback_after_eval`` of the evaluation callback: stop training at a plateau.

    Parameters
    ----------
    plateau : Plateau
        The criterion.
    """

    def __init__(self, plateau: Plateau) -> None:
        super().__init__(verbose=0)
        self.plateau = plateau
        self.verdict: PlateauVerdict | None = None

    def _on_step(self) -> bool:
        parent = self.parent
        steps = list(parent.evaluations_timesteps)
        means = [sum(r) / len(r) for r in parent.evaluations_results]
        self.verdict = plateau_verdict(self.plateau, steps, means)
        return not self.verdict.plateaued


def convergence_record(
    plateau: Plateau | None, verdict: PlateauVerdict | None, steps: int, cap: int
) -> dict[str, Any]:
    """``convergence.json``: how the run ended (plateaued, capped, or a fixed budget)."""
    if plateau is None:
        return {"criterion": None, "stopped": "budget", "steps": steps, "cap": cap}
    stopped = "plateau" if verdict is not None and verdict.plateaued else "cap"
    return {
        "criterion": "B(t) - B(3t/4) < fraction * (R_LQR - R_open), t >= min_timesteps",
        **plateau.record(),
        "threshold": plateau.threshold,
        "stopped": stopped,
        "steps": steps,
        "cap": cap,
        "improvement": None if verdict is None else verdict.improvement,
        "best_eval_return": None if verdict is None else verdict.best_return,
    }


def read_convergence(folder: str | Path) -> dict[str, Any] | None:
    """A run folder's ``convergence.json`` (None when absent: a run from before the record).

    Raises
    ------
    wing_env.report.io.ArtefactError
        Not a JSON object, or one without a known ``stopped`` (one line).
    """
    from wing_env.report.io import ArtefactError, read_json

    path = Path(folder) / CONVERGENCE_FILE
    if not path.exists() and not path.is_symlink():
        return None
    data = read_json(path, "convergence record")
    if not isinstance(data, dict) or data.get("stopped") not in ("plateau", "cap", "budget"):
        raise ArtefactError(
            f"convergence record {path}: corrupt (no known 'stopped'); use --restart"
        )
    return data
