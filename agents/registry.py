"""The one registry: controllers, learning algorithms and the env id, named once each.

Controllers are named here once, with their kind (``model-based``: designed from the env's own
plant, deterministic, one "run"; ``learned``: trained by an algorithm, one run per training
seed) and a factory given as a lazy import path (``module:attribute``), so registering a
controller does not import it (nor torch / SB3) until it is built. Beside them, every fact that
differs between the learning algorithms is in one table (:data:`ALGO_SPECS`): the SB3 class,
on- or off-policy, the hyperparameter block, the deterministic actor's layers, the exported
output rule, the tensorboard prefix, the policy classes' module and the training cost.

This module is pure dispatch: it imports nothing of ``agents`` (``base`` and ``seeds`` at most)
and resolves every factory by its dotted path when it is built. The seed ranges are in
:mod:`agents.seeds`.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass, replace
from typing import Any

from wing_env import ENV_ID
from wing_env.config_core import ConfigError
from wing_env.threads import single_threaded

__all__ = [
    "ALGOS",
    "ALGO_SPECS",
    "CONTROLLERS",
    "ENV_ID",
    "LEARNED",
    "AlgoSpec",
    "ControllerSpec",
    "algo_class",
    "algo_spec",
    "get",
    "is_available",
    "load_attribute",
    "make_controller",
]


@dataclass(frozen=True)
class ControllerSpec:
    """A registered controller.

    Attributes
    ----------
    name : str
        Its name on the command line and in ``results.json``.
    kind : {"model-based", "learned"}
        Model-based controllers are built from the env (``factory(env)``); learned ones load
        a trained run folder or exported policy (``factory(model, algo=name, env=...)``).
    factory : str
        Lazy import path ``module:attribute``.
    description : str
        One line for the docs.
    mach_varying_only : bool
        Only meaningful where the Mach number varies per episode (``lqr-fixed``).
    eval_cost : float
        Relative cost of evaluating one episode (only a progress bar's ETA uses it).
    """

    name: str
    kind: str
    factory: str
    description: str
    mach_varying_only: bool = False
    eval_cost: float = 1.0

    @property
    def learned(self) -> bool:
        """True for controllers trained by an algorithm."""
        return self.kind == "learned"


@dataclass(frozen=True)
class AlgoSpec:
    """Every fact that differs between the learning algorithms (one row per algorithm).

    Attributes
    ----------
    name : str
        The learned controller's name (``ppo``).
    sb3_class : str
        Lazy import path of the SB3 algorithm class.
    on_policy : bool
        On-policy (rollout buffer; a rollout is ``n_steps`` per env) or off-policy (replay
        buffer, saved with each checkpoint; a rollout is ``train_freq`` steps per env).
    hyperparameters : str
        Lazy import path of the block class validating ``configs/agents/<name>.yaml``.
    actor : tuple of str
        Attribute paths (from the SB3 policy) of the deterministic actor's modules, in order.
    actor_ends_in_tanh : bool
        The last actor module ends in a Tanh that is the output rule (TD3), not a layer.
    output : {"clip", "tanh"}
        Output rule of the exported policy: the clipped mean, or tanh rescaled to the bounds.
    tensorboard_prefix : str
        SB3's tensorboard run folder name ``<prefix>_<n>``.
    policy_modules : tuple of str
        Modules of the policy classes a ``model.zip`` of this algorithm records.
    train_cost_s_per_step : float
        Rough training cost [s per env step on one core] (only a progress bar's ETA uses it).
    default_net_arch : tuple of int
        SB3's ``MlpPolicy`` hidden sizes when ``net_arch`` is not given.
    action_heads : int
        ``Linear`` heads from the actor's last hidden layer to the action size (SAC: mean and
        log std; else 1).
    log_std_parameters : bool
        The policy holds a state-independent log std per action (PPO's ``log_std``).
    residual : str or None
        The model-based controller whose command the policy corrects (``lqg``: a residual
        controller, trained and evaluated through :mod:`agents.learned.residual`); None: the
        policy's action is the action.
    """

    name: str
    sb3_class: str
    on_policy: bool
    hyperparameters: str
    actor: tuple[str, ...]
    actor_ends_in_tanh: bool
    output: str
    tensorboard_prefix: str
    policy_modules: tuple[str, ...]
    train_cost_s_per_step: float
    default_net_arch: tuple[int, ...] = (64, 64)
    action_heads: int = 1
    log_std_parameters: bool = False
    residual: str | None = None


_HP = "agents.learned.hyperparams"
_LOAD = "agents.learned.load:load_policy"

ALGO_SPECS: dict[str, AlgoSpec] = {
    a.name: a
    for a in (
        AlgoSpec(
            "ppo",
            "stable_baselines3:PPO",
            True,
            f"{_HP}:PPOHyperparameters",
            ("mlp_extractor.policy_net", "action_net"),
            False,
            "clip",
            "PPO",
            # ActorCriticPolicy (A2C shares it, but is not registered here)
            ("stable_baselines3.common.policies", "stable_baselines3.ppo.policies"),
            1 / 1500,
            default_net_arch=(64, 64),
            log_std_parameters=True,
        ),
        AlgoSpec(
            "sac",
            "stable_baselines3:SAC",
            False,
            f"{_HP}:SACHyperparameters",
            ("actor.latent_pi", "actor.mu"),
            False,
            "tanh",
            "SAC",
            ("stable_baselines3.sac.policies",),
            1 / 350,
            default_net_arch=(256, 256),
            action_heads=2,
        ),
        AlgoSpec(
            "td3",
            "stable_baselines3:TD3",
            False,
            f"{_HP}:TD3Hyperparameters",
            ("actor.mu",),
            True,
            "tanh",
            "TD3",
            ("stable_baselines3.td3.policies",),
            1 / 500,
            default_net_arch=(400, 300),
        ),
    )
}


def _residual(base: AlgoSpec, hyperparameters: str, on: str = "lqg") -> AlgoSpec:
    """The residual controller ``<algo>+<on>``: ``base``'s learner correcting ``on``'s command.

    The SB3 class, networks, files and output rule are ``base``'s; only the name, the
    hyperparameter block (``base``'s keys plus ``residual_scale``) and :attr:`AlgoSpec.residual`
    differ. ``sac+lqg`` / ``td3+lqg`` are one more line each (and their block and config file).
    """
    return replace(base, name=f"{base.name}+{on}", hyperparameters=hyperparameters, residual=on)


ALGO_SPECS.update(
    {s.name: s for s in (_residual(ALGO_SPECS["ppo"], f"{_HP}:PPOResidualHyperparameters"),)}
)

_RESIDUAL_LOAD = "agents.learned.residual:load_residual"

_SPECS = (
    ControllerSpec("openloop", "model-based", "agents.base:open_loop", "zero action"),
    ControllerSpec(
        "lqr", "model-based", "agents.control.lqr:LQR", "full-state LQR per episode plant"
    ),
    ControllerSpec(
        "lqr-fixed",
        "model-based",
        "agents.control.lqr:LQRFixed",
        "full-state LQR designed once at the nominal Mach",
        mach_varying_only=True,
    ),
    ControllerSpec("lqg", "model-based", "agents.control.lqr:LQG", "LQR gain on a Kalman estimate"),
    ControllerSpec(
        "mpc",
        "model-based",
        "agents.control.mpc:MPC",
        "causal constrained linear MPC",
        eval_cost=3.0,
    ),
    ControllerSpec(
        "mpc-lqg",
        "model-based",
        "agents.control.mpc:MPCLQG",
        "MPC on the Kalman estimate",
        eval_cost=3.0,
    ),
    ControllerSpec(
        "mpc-preview", "model-based", "agents.control.mpc:MPCPreview", "MPC with the previewed gust"
    ),
    ControllerSpec(
        "clairvoyant",
        "model-based",
        "agents.control.clairvoyant:Clairvoyant",
        "optimal actions knowing the whole episode (the bound)",
        eval_cost=5.0,
    ),
    *(
        ControllerSpec(a.name, "learned", _LOAD, f"SB3 {a.name.upper()}")
        if a.residual is None
        else ControllerSpec(
            a.name,
            "learned",
            _RESIDUAL_LOAD,
            f"SB3 {a.name.split('+')[0].upper()} correction added to the {a.residual.upper()} "
            "command",
            eval_cost=1.2,
        )
        for a in ALGO_SPECS.values()
    ),
)
CONTROLLERS: dict[str, ControllerSpec] = {s.name: s for s in _SPECS}
LEARNED = tuple(s.name for s in _SPECS if s.learned)
ALGOS = LEARNED  # the learning algorithms (one learned controller each)


def get(name: str) -> ControllerSpec:
    """The spec of a controller; ValueError naming the allowed ones otherwise."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ConfigError(f"controller = {name!r}: allowed {', '.join(CONTROLLERS)}") from None


def algo_spec(algo: str) -> AlgoSpec:
    """The row of :data:`ALGO_SPECS`; ConfigError naming the allowed algorithms otherwise."""
    spec = ALGO_SPECS.get(algo) if isinstance(algo, str) else None
    if spec is None:
        raise ConfigError(f"algo = {algo!r}: allowed {', '.join(ALGOS)}")
    return spec


def load_attribute(path: str) -> Any:
    """The object a lazy import path ``module:attribute`` names (imports the module)."""
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


def is_available(name: str) -> bool:
    """True when the controller's module exists and defines its factory (nothing is built)."""
    module, _, attr = get(name).factory.partition(":")
    try:
        if importlib.util.find_spec(module) is None:
            return False
    except ModuleNotFoundError:
        return False
    try:
        return hasattr(importlib.import_module(module), attr)
    except ImportError:
        return False


def algo_class(algo: str):
    """The SB3 algorithm class of a learned controller (imports stable_baselines3)."""
    return load_attribute(algo_spec(algo).sb3_class)


@single_threaded
def make_controller(
    name: str,
    env: Any,
    model: str | None = None,
    *,
    trust_pickle: bool = False,
    scenario: str | None = None,
    allow_other_scenario: bool = False,
):
    """Build a controller by name.

    Parameters
    ----------
    name : str
        A registered name (:data:`CONTROLLERS`).
    env : gymnasium.Env
        The env it will run on (model-based controllers read its plant).
    model : str, optional
        A learned controller's trained run folder (``model.zip`` and ``vecnormalize.json``:
        :class:`agents.learned.policy.SB3Policy`) or exported policy folder (``policy.json``
        and ``policy.npz``: :class:`agents.learned.exported.ExportedPolicy`); which one is
        decided by :func:`agents.learned.load.load_policy`.
    trust_pickle : bool
        Allow an older run's pickled files (see :class:`agents.learned.policy.SB3Policy`).
    scenario : str, optional
        The evaluated scenario as the user named it (learned controllers refuse a model
        trained on another one unless ``allow_other_scenario``).
    allow_other_scenario : bool
        Let a learned controller run on another scenario whose observation space matches
        its training scenario's exactly.
    """
    spec = get(name)
    if spec.learned:
        if model is None:
            raise ConfigError(f"controller = {name}: needs --model (a trained run folder)")
        return load_attribute(spec.factory)(
            model,
            algo=name,
            env=env,
            trust_pickle=trust_pickle,
            scenario=scenario,
            allow_other_scenario=allow_other_scenario,
        )
    if not is_available(name):
        raise ValueError(f"controller = {name}: {spec.factory} is not available in this build")
    return load_attribute(spec.factory)(env)
