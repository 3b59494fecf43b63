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

gymnasium.register(
    id="wing_env/GustAlleviation-v0",
    entry_point="wing_env.envs.gust_alleviation:GustAlleviationEnv",
    vector_entry_point="wing_env.envs.vector:GustAlleviationVectorEnv",
    max_episode_steps=500,  # the default 0.5 s episode at dt = 1 ms
)
gymnasium.register(
    id="wing_env/GustAlleviation-v1",
    entry_point="wing_env.envs.gust_alleviation:GustAlleviationEnv",
    vector_entry_point="wing_env.envs.vector:GustAlleviationVectorEnv",
    max_episode_steps=500,  # the default 0.5 s episode at dt = 1 ms
)
