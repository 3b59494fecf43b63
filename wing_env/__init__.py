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
    "ENV_IDS",
    "ENV_ID_V1",
    "ENV_ID_V2",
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

#: The v2 id: the v2 scenario set (flight at altitude, design gusts, structural limits).
ENV_ID_V2 = "wing_env/GustAlleviation-v2"
#: The v1 id, kept bit for bit (its scenarios, results/standard-v1/ and its numbers).
ENV_ID_V1 = "wing_env/GustAlleviation-v1"
#: The default id of the CLI, the benchmark and the agents.
ENV_ID = ENV_ID_V2
#: Every registered id, oldest first.
ENV_IDS = ("wing_env/GustAlleviation-v0", ENV_ID_V1, ENV_ID_V2)

# v2: the same class on the v2 scenario set (configs/scenarios/v2: flight at altitude, design
# gusts, structural limits on root strain and tip twist, a preview sensor); v1's dynamics,
# reward and penalty otherwise.
gymnasium.register(
    id=ENV_ID_V2,
    entry_point="wing_env.envs.gust_alleviation:GustAlleviationEnv",
    vector_entry_point="wing_env.envs.vector:GustAlleviationVectorEnv",
    kwargs={"scenario_set": "v2"},
)
# v1: the failure penalty is a constant (a whole episode at the limit deflection, Markov in
# the state); episodes last the scenario's duration / dt steps (the env truncates itself).
gymnasium.register(
    id=ENV_ID_V1,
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
