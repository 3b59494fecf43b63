"""Validation of the agents' hyperparameter YAML (rl-zoo3 format), on the one config core.

A file ``configs/agents/<algo>.yaml`` holds one block per env id; the block of
``wing_env/GustAlleviation-v1`` is read with the strict YAML reader of
:mod:`wing_env.config_core` (duplicate keys, aliases and deep nesting are errors) and validated
by the algorithm's block class below: unknown keys are errors that list the allowed ones,
numbers are strict (``true`` is not a count, ``"2.5"`` is not a number, ``.inf`` is rejected),
counts are integers, and every value has a range. ``n_timesteps`` may be written as a float
(``3e5``) but must be a whole number; YAML tags are refused like everywhere (rl-zoo3's
``!!float 3e5`` is written ``3e5``: a plain decimal is already a float). ``frame_stack``
(rl-zoo3's key, 1 to 16, default 1: none) stacks the last K observations as the policy's input
(:func:`agents.learned.train.train` wraps SB3's ``VecFrameStack`` around ``VecNormalize``);
SAC and TD3 take it only with ``normalize: false`` (their replay buffer stores VecNormalize's
unnormalised single frame, stable-baselines3 issue #693).
``policy_kwargs`` is rl-zoo3's ``"dict(...)"`` string, parsed without ``eval`` and validated
the same way.

Errors are :class:`wing_env.config.ConfigError` (a ``ValueError``): one line naming the file,
the key, the value and the allowed range.
"""

from __future__ import annotations

import ast
from collections.abc import Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator

from agents.registry import ALGO_SPECS, ENV_ID, load_attribute
from wing_env.config_core import (
    Block,
    ConfigError,
    read_yaml_mapping,
    short_path,
    short_repr,
    validate_block,
)
from wing_env.resources import config_file

__all__ = [
    "ENV_ID",
    "MAX_FRAME_STACK",
    "MAX_NETWORK_PARAMETERS",
    "PPOHyperparameters",
    "PPOResidualHyperparameters",
    "PolicyKwargs",
    "RESIDUAL_INPUTS",
    "RESIDUAL_SCALE",
    "SACHyperparameters",
    "TD3Hyperparameters",
    "check_network_size",
    "load_hyperparameters",
    "network_parameters",
    "parse_policy_kwargs",
]


#: Default ``residual_scale`` of a residual controller (``ppo+lqg``): the policy's output in
#: [-1, 1] times it is added to the LQG command (1: the correction spans the whole action range).
RESIDUAL_SCALE = 1.0

#: What a residual controller appends to the env's observation, in order (each in [-1, 1]): the
#: LQG command of this step and the action sent at the previous step (0 at an episode start).
RESIDUAL_INPUTS = ("lqg_command", "last_action")

#: Most observations ``frame_stack`` may stack [frames].
MAX_FRAME_STACK = 16

#: Largest ``policy_kwargs`` string parsed [characters].
MAX_POLICY_KWARGS_LENGTH = 2000

Width = Annotated[int, Field(ge=1, le=4096)]

#: Most parameters (weights and biases) one network of a policy may have: the actor, each critic,
#: the value net [-]. About as many multiply-adds per env step and network; 4e6 float32
#: parameters are 16 MB (SB3's defaults have 5e3 to 1.3e5; [1024, 1024] has 1.1e6). Checked from
#: the declared architecture (an agent YAML, a model's ``policy_kwargs``, ``policy.json``) before
#: anything is built.
MAX_NETWORK_PARAMETERS = 4_000_000

#: Most hidden layers of a network [-].
MAX_LAYERS = 64


def _mlp(sizes: Sequence[int]) -> int:
    """Weights and biases of ``Linear`` layers ``sizes[0] -> sizes[1] -> ... -> sizes[-1]``."""
    return sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:]))


def network_parameters(algo: str, net_arch: Any, n_obs: int, n_act: int) -> dict[str, int]:
    """Parameters of each network SB3's ``MlpPolicy`` builds for ``net_arch``.

    Parameters
    ----------
    algo : {"ppo", "sac", "td3"}
        Algorithm.
    net_arch : list of int, dict of lists, or None
        SB3's ``net_arch`` (a list: the same hidden sizes for every network; a dict: ``pi`` and
        ``vf`` (PPO) or ``qf`` (SAC, TD3)); None: the algorithm's
        :attr:`agents.registry.AlgoSpec.default_net_arch`. Must be checked
        (positive ints) by the caller.
    n_obs, n_act : int
        Observation and action sizes [-].

    Returns
    -------
    dict
        ``{"policy": ..., "value": ...}`` (PPO; the policy net with its action head and
        ``log_std``) or ``{"actor": ..., "critic": ...}`` (SAC, TD3; one critic: SB3 builds
        ``n_critics`` of them, and target copies) [parameters].
    """
    spec = ALGO_SPECS[algo]
    arch = spec.default_net_arch if net_arch is None else net_arch
    critic_key, names = (
        ("vf", ("policy", "value")) if spec.on_policy else ("qf", ("actor", "critic"))
    )
    if isinstance(arch, dict):
        pi = list(arch.get("pi", ()))
        other = list(arch.get(critic_key, ()))
    else:
        pi = other = list(arch)
    actor = _mlp([n_obs, *pi]) + spec.action_heads * _mlp([pi[-1] if pi else n_obs, n_act])
    actor += n_act * spec.log_std_parameters
    critic_inputs = n_obs if spec.on_policy else n_obs + n_act  # a value net or a Q net
    return {names[0]: actor, names[1]: _mlp([critic_inputs, *other, 1])}


def _widths(v: Any) -> bool:
    return (
        isinstance(v, (list, tuple))
        and len(v) <= MAX_LAYERS
        and all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in v)
    )


def check_network_size(
    algo: str,
    net_arch: Any,
    n_obs: int,
    n_act: int,
    where: str,
    *,
    error: type[ConfigError] = ConfigError,
    at_least: bool = False,
) -> dict[str, int]:
    """Refuse (one line) a ``net_arch`` whose largest network exceeds the parameter bound.

    ``at_least``: the sizes are lower bounds (an agent YAML, before the env's sizes are known:
    ``n_obs = n_act = 1``), said so in the message.

    Returns
    -------
    dict
        :func:`network_parameters`.

    Raises
    ------
    ConfigError
        (or ``error``) naming ``net_arch``, the network, its parameter count and
        :data:`MAX_NETWORK_PARAMETERS`; or a ``net_arch`` that is not positive integer sizes
        (at most :data:`MAX_LAYERS` per network).
    """
    shown = short_repr(net_arch)
    ok = net_arch is None or _widths(net_arch)
    if isinstance(net_arch, dict):
        ok = all(isinstance(k, str) and _widths(v) for k, v in net_arch.items())
    if not ok:
        raise error(
            f"{where}: net_arch = {shown}: expected at most {MAX_LAYERS} positive integer sizes "
            "(or a dict of them)"
        )
    counts = network_parameters(algo, net_arch, n_obs, n_act)
    name, n = max(counts.items(), key=lambda kv: kv[1])
    if n > MAX_NETWORK_PARAMETERS:
        raise error(
            f"{where}: net_arch = {shown}: its {name} network has {'at least ' * at_least}"
            f"{n:,} parameters (about as many multiply-adds per env step); allowed at most "
            f"{MAX_NETWORK_PARAMETERS:,}"
        )
    return counts


class PolicyKwargs(Block):
    """The literal ``policy_kwargs`` of an SB3 ``MlpPolicy``."""

    net_arch: tuple[Width, ...] | dict[Literal["pi", "vf", "qf"], tuple[Width, ...]] | None = Field(
        None, description="hidden layer widths (or per network: pi, vf, qf)"
    )
    log_std_init: float = Field(0.0, ge=-20.0, le=5.0, description="initial log std (PPO)")
    ortho_init: bool = Field(True, description="orthogonal initialisation (PPO)")
    n_critics: int = Field(2, ge=1, le=10, description="critics (SAC, TD3)")
    share_features_extractor: bool = Field(False, description="share the features extractor")
    squash_output: bool = Field(False, description="tanh on the output (gSDE)")
    full_std: bool = Field(True, description="gSDE: one std per action and feature")
    use_expln: bool = Field(False, description="gSDE: expln instead of exp")

    @field_validator("net_arch", mode="before")
    @classmethod
    def _per_network_tuples(cls, value: Any) -> Any:
        """The per-network form (``{'pi': [...], 'vf': [...]}``): its lists as the sizes."""
        if isinstance(value, dict):
            return {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
        return value

    def as_kwargs(self) -> dict[str, Any]:
        """The keys given in the file, with lists where SB3 expects them."""
        out = self.model_dump(exclude_unset=True)
        arch = out.get("net_arch")
        if isinstance(arch, tuple):
            out["net_arch"] = list(arch)
        elif isinstance(arch, dict):
            out["net_arch"] = {k: list(v) for k, v in arch.items()}
        return out


class _Common(Block):
    n_envs: int = Field(ge=1, le=1024, description="parallel training envs [-]")
    n_timesteps: float = Field(ge=1, le=1e12, description="total env steps (a whole number) [-]")
    policy: Literal["MlpPolicy"] = Field("MlpPolicy", description="SB3 policy class")
    normalize: bool = Field(True, description="VecNormalize observations and rewards")
    policy_kwargs: PolicyKwargs | None = Field(None, description="'dict(...)' string")
    learning_rate: float = Field(3e-4, gt=0.0, le=1.0, description="optimizer step [-]")
    gamma: float = Field(0.99, ge=0.0, le=1.0, description="discount factor [-]")
    batch_size: int = Field(64, ge=2, le=1_000_000, description="minibatch size [-]")
    use_sde: bool = Field(False, description="generalized state-dependent exploration")
    sde_sample_freq: int = Field(-1, ge=-1, le=1_000_000, description="gSDE resampling [steps]")
    stats_window_size: int = Field(100, ge=1, le=1_000_000, description="episodes in the log mean")
    frame_stack: int = Field(
        1, ge=1, le=MAX_FRAME_STACK, description="observations stacked (1: none) [frames]"
    )

    @field_validator("n_timesteps")
    @classmethod
    def _whole(cls, value: float) -> int:
        if value != int(value):
            raise ValueError("must be a whole number of steps")
        return int(value)

    @field_validator("policy_kwargs", mode="before")
    @classmethod
    def _parse_kwargs(cls, value: Any) -> Any:
        if not isinstance(value, str):
            return value
        try:
            return parse_policy_kwargs(value)
        except ConfigError as exc:  # the message without its "policy_kwargs = ...: " prefix
            raise ValueError(str(exc).split(": ", 1)[-1]) from None


class PPOHyperparameters(_Common):
    """PPO's block (``stable_baselines3.PPO`` keyword arguments plus rl-zoo3's keys)."""

    n_steps: int = Field(2048, ge=2, le=1_000_000, description="rollout steps per env [-]")
    n_epochs: int = Field(10, ge=1, le=1000, description="epochs per update [-]")
    gae_lambda: float = Field(0.95, ge=0.0, le=1.0, description="GAE lambda [-]")
    clip_range: float = Field(0.2, gt=0.0, le=10.0, description="policy clip range [-]")
    clip_range_vf: float | None = Field(None, gt=0.0, le=1e6, description="value clip range")
    normalize_advantage: bool = Field(True, description="normalise the advantages")
    ent_coef: float = Field(0.0, ge=0.0, le=10.0, description="entropy coefficient [-]")
    vf_coef: float = Field(0.5, ge=0.0, le=10.0, description="value loss coefficient [-]")
    max_grad_norm: float = Field(0.5, gt=0.0, le=1e6, description="gradient clip norm [-]")
    target_kl: float | None = Field(None, gt=0.0, le=10.0, description="early-stop KL [-]")


class PPOResidualHyperparameters(PPOHyperparameters):
    """``ppo+lqg``'s block: PPO's keys plus the residual's (:mod:`agents.learned.residual`)."""

    residual_scale: float = Field(
        RESIDUAL_SCALE,
        gt=0.0,
        le=2.0,
        description="action = clip(u_lqg + residual_scale * a_policy, -1, 1) [-]",
    )


class _OffPolicy(_Common):
    buffer_size: int = Field(1_000_000, ge=1, le=10_000_000, description="replay size [-]")
    learning_starts: int = Field(100, ge=0, le=1_000_000_000, description="warm-up steps [-]")
    tau: float = Field(0.005, gt=0.0, le=1.0, description="target update rate [-]")
    train_freq: int = Field(1, ge=1, le=1_000_000, description="steps between updates [-]")
    gradient_steps: int = Field(1, ge=-1, le=100_000, description="updates per train [-]")
    optimize_memory_usage: bool = Field(False, description="memory-efficient replay buffer")
    n_steps: int = Field(1, ge=1, le=1000, description="n-step returns [-]")
    noise_type: Literal["normal"] | None = Field(None, description="action noise")
    noise_std: float = Field(0.1, gt=0.0, le=10.0, description="action noise std [-]")


class SACHyperparameters(_OffPolicy):
    """SAC's block."""

    ent_coef: Literal["auto"] | Annotated[float, Field(gt=0.0, le=10.0)] = Field(
        "auto", description="entropy coefficient, or 'auto'"
    )
    target_update_interval: int = Field(1, ge=1, le=1_000_000, description="[gradient steps]")
    target_entropy: Literal["auto"] | Annotated[float, Field(ge=-1e3, le=1e3)] = Field(
        "auto", description="target entropy, or 'auto'"
    )
    use_sde_at_warmup: bool = Field(False, description="gSDE during the warm-up")


class TD3Hyperparameters(_OffPolicy):
    """TD3's block."""

    policy_delay: int = Field(2, ge=1, le=1000, description="critic updates per actor update")
    target_policy_noise: float = Field(0.2, ge=0.0, le=10.0, description="smoothing noise [-]")
    target_noise_clip: float = Field(0.5, ge=0.0, le=10.0, description="its clip [-]")


def parse_policy_kwargs(text: str) -> dict[str, Any]:
    """Parse rl-zoo3's ``"dict(a=1, b=[64, 64])"`` (or ``"{...}"``) without ``eval``.

    Raises
    ------
    ConfigError
        Text that is too long, not a call of ``dict`` with literal keyword arguments, or a
        dict literal with non-literal values.
    """
    shown = f"policy_kwargs = {short_repr(text)}"
    if len(text) > MAX_POLICY_KWARGS_LENGTH:
        raise ConfigError(f"{shown}: longer than {MAX_POLICY_KWARGS_LENGTH} characters")
    try:
        node = ast.parse(text.strip(), mode="eval").body
        if isinstance(node, ast.Dict):
            value = ast.literal_eval(node)
        elif (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", None) == "dict"
            and not node.args
            and all(kw.arg is not None for kw in node.keywords)
        ):
            value = {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords}
        else:
            raise ConfigError(f"{shown}: expected dict(key=literal, ...)")
    except SyntaxError as exc:
        raise ConfigError(f"{shown}: not valid ({exc.msg})") from None
    except ConfigError:
        raise
    except (ValueError, TypeError, RecursionError, MemoryError):
        raise ConfigError(f"{shown}: only literal values are allowed") from None
    if not isinstance(value, dict):  # pragma: no cover - both branches build dicts
        raise ConfigError(f"{shown}: expected a mapping")
    return value


def load_hyperparameters(
    algo: str, path: str | Path | None = None, *, env_id: str | None = None
) -> dict[str, Any]:
    """The env id's block of an rl-zoo3 style YAML file, validated.

    Parameters
    ----------
    algo : {"ppo", "sac", "td3"}
        Algorithm (selects the allowed keys).
    path : str or Path, optional
        YAML file (default ``configs/agents/<algo>.yaml``).
    env_id : str, optional
        Whose block (default :data:`ENV_ID`); the file keeps one block per env id.

    Returns
    -------
    dict
        The keys given in the block: ``n_envs`` and ``n_timesteps`` (ints), ``policy``,
        ``normalize``, ``policy_kwargs`` (a dict) and the algorithm's keyword arguments.

    Raises
    ------
    ConfigError
        Unknown algorithm, unreadable file, bad YAML, a missing or non-mapping block, an unknown
        key (the message lists the allowed ones) or a value of the wrong type or range;
        ``frame_stack`` > 1 with ``normalize: true`` for SAC or TD3.
    """
    if algo not in ALGO_SPECS:
        raise ConfigError(f"algo = {short_repr(algo)}: allowed {', '.join(ALGO_SPECS)}")
    spec = ALGO_SPECS[algo]
    path = Path(path) if path else config_file("agents", algo)
    data = read_yaml_mapping(path, "agent config")
    where = f"agent config error in {short_path(path)}"
    env_id = ENV_ID if env_id is None else env_id
    if env_id not in data:
        raise ConfigError(f"{where}: needs a block for {env_id!r}")
    block = data[env_id]
    if not isinstance(block, dict):
        raise ConfigError(
            f"{where}: {env_id} = {short_repr(block)}: expected a mapping of hyperparameters"
        )
    model = load_attribute(spec.hyperparameters)
    hp = validate_block(model, block, what="agent config", source=str(path))
    if not spec.on_policy and hp.frame_stack > 1 and hp.normalize:
        # SB3's off-policy algorithms store VecNormalize.get_original_obs() (one frame) in the
        # replay buffer, which holds stacked frames: stable-baselines3 issue #693
        raise ConfigError(
            f"{where}: frame_stack = {hp.frame_stack} with normalize = true: {algo} cannot "
            "train on VecFrameStack(VecNormalize) (SB3 issue #693); allowed frame_stack 1, or "
            "normalize: false"
        )
    if hp.policy_kwargs is not None and hp.policy_kwargs.net_arch is not None:
        arch = hp.policy_kwargs.as_kwargs()["net_arch"]
        check_network_size(algo, arch, 1, 1, f"{where}: policy_kwargs", at_least=True)
    out = hp.model_dump(exclude_unset=True)
    out["n_envs"], out["n_timesteps"] = hp.n_envs, hp.n_timesteps
    if hp.policy_kwargs is not None:
        out["policy_kwargs"] = hp.policy_kwargs.as_kwargs()
    return out
