"""The registered env for a scenario (one place; imported by the evaluator and the trainer)."""

from __future__ import annotations

from typing import Any

from agents.registry import ENV_ID
from wing_env.config_core import short_repr

__all__ = ["make_env", "recorded_env_id", "scenario_set_of"]


def recorded_env_id(record: dict[str, Any]) -> str:
    """The env id a run, policy or benchmark recorded (``env_id``; v1 before v2 existed)."""
    from wing_env import ENV_ID_V1

    return str(record.get("env_id") or ENV_ID_V1)


def scenario_set_of(env_id: str | None = None) -> str:
    """The scenario set an env id resolves names in (``v1`` or ``v2``; default id: ENV_ID)."""
    import gymnasium as gym

    import wing_env  # noqa: F401  (registration)

    return str(gym.spec(ENV_ID if env_id is None else env_id).kwargs.get("scenario_set", "v1"))


def make_env(scenario: str = "gust", env_id: str | None = None, **env_kwargs: Any):
    """The registered env (``gymnasium.make(env_id, scenario=...)``) for a scenario.

    Parameters
    ----------
    scenario : str
        Shipped scenario name (of the env id's scenario set) or YAML path.
    env_id : str, optional
        One of :data:`wing_env.ENV_IDS`; default :data:`ENV_ID` (the default env). A run, policy
        or benchmark records the env id it was made with and is loaded with it.
    **env_kwargs
        Further keyword arguments of the env (``overrides``, ``obs_mode``, ...).
    """
    import warnings

    import gymnasium as gym

    import wing_env  # (registration)

    env_id = ENV_ID if env_id is None else env_id
    if env_id not in wing_env.ENV_IDS[1:]:
        raise ValueError(
            f"env_id = {short_repr(env_id)}: allowed {', '.join(wing_env.ENV_IDS[1:])}"
        )
    with warnings.catch_warnings():
        # recorded v1 runs (results/standard-v1/) are made with v1 on purpose; gymnasium's notice
        # that a newer version (v2) is registered is not news here
        warnings.filterwarnings("ignore", message=r".*is out of date", category=DeprecationWarning)
        return gym.make(env_id, scenario=scenario, **env_kwargs)
