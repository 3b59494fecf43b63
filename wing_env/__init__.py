"""wing-env: gust-load alleviation on composite wings in supersonic flight.

Public API: the configuration (:class:`WingConfig`, :func:`load_config`), the model pipeline
(:func:`build_plant` and its stages) and the Gymnasium environment registrations.
"""

from wing_env.config import ConfigError, WingConfig, load_config
from wing_env.pipeline import (
    build_beam,
    build_continuous,
    build_plant,
    build_section,
    flutter,
    static_divergence,
)

__all__ = [
    "ENV_ID",
    "ConfigError",
    "WingConfig",
    "build_beam",
    "build_continuous",
    "build_plant",
    "build_section",
    "flutter",
    "load_config",
    "static_divergence",
]

__version__ = "0.1.0"

# --- environment registrations (the only ones) ---------------------------------------------
import gymnasium  # noqa: E402

#: The current env id (every command, config and doc uses it).
ENV_ID = "wing_env/GustAlleviation-v1"

# v1: the failure penalty is a constant (a whole episode at the limit deflection, Markov in
# the state); episodes last the scenario's duration / dt steps (the env truncates itself).
gymnasium.register(
    id=ENV_ID,
    entry_point="wing_env.envs.gust_alleviation:GustAlleviationEnv",
    vector_entry_point="wing_env.envs.vector:GustAlleviationVectorEnv",
)
# v0, kept so that published v0 numbers reproduce: the same class, with the v0 penalty (the
# remaining steps at the limit deflection) and the v0 time limit of 500 steps.
gymnasium.register(
    id="wing_env/GustAlleviation-v0",
    entry_point="wing_env.envs.gust_alleviation:GustAlleviationEnv",
    vector_entry_point="wing_env.envs.vector:GustAlleviationVectorEnv",
    max_episode_steps=500,
    kwargs={"penalty_mode": "remaining"},
)
