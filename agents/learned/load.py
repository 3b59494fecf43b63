"""A learned controller from a folder: an exported policy or a training run (decided here only).

:func:`load_policy` is the registry's factory of every learned controller
(:data:`agents.registry.CONTROLLERS`): a folder holding ``policy.json``
(:func:`agents.learned.exported.is_exported_policy`) loads as
:class:`agents.learned.exported.ExportedPolicy`, anything else as a training run
(:class:`agents.learned.policy.SB3Policy`, which imports torch and SB3).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agents.learned.exported import is_exported_policy
from wing_env.report.io import ArtefactError, read_json

__all__ = ["load_policy", "residual_scale", "training_seed"]


def load_policy(
    model: str | Path,
    algo: str,
    *,
    env: Any = None,
    trust_pickle: bool = False,
    scenario: str | None = None,
    allow_other_scenario: bool = False,
    observation_space: Any = None,
):
    """The controller of a trained model folder (exported policy or training run).

    Parameters
    ----------
    model : str or Path
        Exported policy folder (``policy.json``, ``policy.npz``), training run folder
        (``model.zip``, ``vecnormalize.json``, ``run.json``) or a ``model.zip`` path.
    algo : {"ppo", "sac", "td3"}
        The algorithm it is evaluated as (a model of another one is refused).
    env, trust_pickle, scenario, allow_other_scenario, observation_space
        As :class:`agents.learned.policy.SB3Policy` (an exported policy never unpickles).
    """
    extra = {} if observation_space is None else {"observation_space": observation_space}
    if is_exported_policy(model):
        from agents.learned.exported import ExportedPolicy

        cls = ExportedPolicy
    else:
        from agents.learned.policy import SB3Policy

        cls = SB3Policy
    return cls(
        model,
        algo=algo,
        env=env,
        trust_pickle=trust_pickle,
        scenario=scenario,
        allow_other_scenario=allow_other_scenario,
        **extra,
    )


def residual_scale(model: str | Path) -> float:
    """The ``residual_scale`` a residual controller's model records (its config's key).

    From ``policy.json``'s ``residual`` block (an exported policy) or ``run.json``'s
    hyperparameters (a training run; absent: the default
    :data:`agents.learned.hyperparams.RESIDUAL_SCALE`).

    Raises
    ------
    wing_env.report.io.ArtefactError
        No readable record, or a scale that is not a number in (0, 2].
    """
    from agents.learned.hyperparams import RESIDUAL_SCALE

    exported, data = _model_record(model)
    if not isinstance(data, dict):
        raise ArtefactError(f"model {model}: its record is not a JSON object")
    if exported:
        block = data.get("residual")
        scale = block.get("scale") if isinstance(block, dict) else None
    else:
        hp = data.get("hyperparameters")
        scale = hp.get("residual_scale", RESIDUAL_SCALE) if isinstance(hp, dict) else None
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 < scale <= 2:
        raise ArtefactError(f"model {model}: residual_scale = {scale!r}: allowed (0, 2]")
    return float(scale)


def training_seed(model: str | Path | None) -> int | None:
    """The training seed a model folder records (``policy.json`` or ``run.json``; else None)."""
    if model is None:
        return None
    try:
        exported, data = _model_record(model)
        return int(data["training"]["seed"] if exported else data["seed"])
    except (ArtefactError, KeyError, TypeError, ValueError):
        return None


def _model_record(model: str | Path) -> tuple[bool, Any]:
    """(exported?, the record): ``policy.json`` of an exported policy, else ``run.json``."""
    path = Path(model)
    folder = path.parent if path.suffix == ".zip" else path
    if is_exported_policy(folder):
        return True, read_json(folder / "policy.json", "policy")
    return False, read_json(folder / "run.json", "run settings")


def model_env_id(model: str | Path | None) -> str | None:
    """The env id a model folder records (``policy.json`` or ``run.json``; v1 before v2).

    None without a model or when its record cannot be read (the loader then reports it).
    """
    if model is None:
        return None
    from agents.envs import recorded_env_id

    try:
        _, data = _model_record(model)
    except ArtefactError:
        return None
    return recorded_env_id(data) if isinstance(data, dict) else None
