"""Export a training run's deterministic policy as plain arrays (``policy.npz`` + ``policy.json``).

The format, and how the exported policy acts, is described in :mod:`agents.learned.exported`.
Which torch modules form each algorithm's deterministic actor, and its output rule, are facts of
the algorithm table :data:`agents.registry.ALGO_SPECS` (``actor``, ``actor_ends_in_tanh``,
``output``).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.envs import recorded_env_id
from agents.learned.exported import ACTIVATIONS, FORMAT, POLICY_FILES, VERSION, sha256_hex
from agents.learned.run_folder import read_run_settings
from agents.learned.signature import box_of, observation_signature
from agents.registry import ALGOS, algo_spec
from wing_env.report.io import (
    ArtefactError,
    OutputError,
    prepare_output_folder,
    write_output_folder,
)

__all__ = ["export_policy"]


def _torch_activation(module, where: str) -> str:
    import torch.nn as nn

    kinds = {nn.Tanh: "tanh", nn.ReLU: "relu", nn.ELU: "elu", nn.LeakyReLU: "leaky_relu"}
    name = kinds.get(type(module))
    if name is None:
        raise ArtefactError(
            f"{where}: activation {type(module).__name__} cannot be exported (allowed "
            f"{', '.join(sorted(ACTIVATIONS))})"
        )
    if name == "elu" and module.alpha != 1.0:
        raise ArtefactError(f"{where}: ELU alpha = {module.alpha}: only 1.0 can be exported")
    if name == "leaky_relu" and module.negative_slope != 0.01:
        raise ArtefactError(
            f"{where}: LeakyReLU negative_slope = {module.negative_slope}: only 0.01 exports"
        )
    return name


def _layers(modules, where: str) -> tuple[list[Any], list[str]]:
    """The Linear layers and the activations after them, from torch modules in order."""
    import torch.nn as nn

    linears, acts = [], []
    for m in modules:
        if isinstance(m, nn.Linear):
            if len(acts) < len(linears):
                raise ArtefactError(f"{where}: two Linear layers without an activation between")
            linears.append(m)
        elif isinstance(m, nn.Sequential):
            sub_l, sub_a = _layers(list(m), where)
            if len(acts) < len(linears) and sub_l:
                raise ArtefactError(f"{where}: two Linear layers without an activation between")
            linears += sub_l
            acts += sub_a
        else:
            if len(acts) != len(linears) - 1:
                raise ArtefactError(f"{where}: activation {type(m).__name__} not after a layer")
            acts.append(_torch_activation(m, where))
    return linears, acts


def _attribute(obj: Any, path: str) -> Any:
    """``obj.a.b`` for the dotted ``path`` ``"a.b"``."""
    for name in path.split("."):
        obj = getattr(obj, name)
    return obj


def _actor_layers(model, algo: str, where: str) -> tuple[list[Any], str]:
    """Linear layers of the deterministic actor and the hidden activation name."""
    import torch.nn as nn
    from stable_baselines3.common.torch_layers import FlattenExtractor

    policy = model.policy
    extractor = getattr(policy, "actor", policy).features_extractor
    if not isinstance(extractor, FlattenExtractor):
        raise ArtefactError(
            f"{where}: features extractor {type(extractor).__name__}: only the MLP policy's "
            "FlattenExtractor can be exported"
        )
    if getattr(policy, "use_sde", False) or getattr(getattr(policy, "actor", None), "use_sde", 0):
        raise ArtefactError(f"{where}: use_sde = True cannot be exported")
    spec = algo_spec(algo)
    if spec.output == "clip" and getattr(policy, "squash_output", False):
        raise ArtefactError(f"{where}: squash_output = True cannot be exported")
    modules = [_attribute(policy, path) for path in spec.actor]
    if spec.actor_ends_in_tanh:  # the last Tanh is the output rule, not a layer
        last = list(modules.pop())
        if not last or not isinstance(last[-1], nn.Tanh):
            raise ArtefactError(f"{where}: {algo.upper()} actor does not end in Tanh")
        modules += last[:-1]
    linears, acts = _layers(modules, where)
    if not linears or len(acts) != len(linears) - 1:
        raise ArtefactError(f"{where}: actor is not Linear (activation Linear)* layers")
    if len(set(acts)) > 1:
        raise ArtefactError(f"{where}: hidden activations {sorted(set(acts))}: expected one kind")
    return linears, (acts[0] if acts else "tanh")


def export_policy(
    run_folder: str | Path,
    dest_folder: str | Path,
    *,
    algo: str | None = None,
    scenario: str | None = None,
    trust_pickle: bool = False,
) -> Path:
    """Export a training run's final policy as ``policy.npz`` + ``policy.json`` (module notes).

    Parameters
    ----------
    run_folder : str or Path
        Training run folder (``model.zip``, ``vecnormalize.json``, ``run.json``).
    dest_folder : str or Path
        Output folder: absent, empty or written by wing-env (its manifest); a user's files are
        never replaced.
    algo : {"ppo", "sac", "td3"}, optional
        Default: ``run.json``'s ``algo`` (an explicit value must agree with it).
    scenario : str, optional
        Default: ``run.json``'s ``scenario`` (needed when the run has no ``run.json``).
    trust_pickle : bool
        Allow an older run's pickled files (see :class:`agents.learned.policy.SB3Policy`).

    Returns
    -------
    Path
        The destination folder.
    """
    run = Path(run_folder)
    target = _policy_target(dest_folder)
    settings = read_run_settings(run) or {}
    where = f"run folder {run}"
    algo = algo if algo is not None else settings.get("algo")
    if algo not in ALGOS:
        raise ArtefactError(f"{where}: algo = {algo!r}: allowed {', '.join(ALGOS)}")
    scenario = scenario if scenario is not None else settings.get("scenario")
    if scenario is None:
        raise ArtefactError(f"{where}: no run.json names its scenario; pass scenario")
    env_id = recorded_env_id(settings)  # the env id the run trained on
    pol, obs_sig, act_box, scenario_name = _load_run(run, algo, scenario, trust_pickle, env_id)
    linears, activation = _actor_layers(pol.model, algo, where)
    residual = _residual_block(run, algo)
    n_in = obs_sig["shape"][0] + (len(residual["inputs"]) if residual else 0)
    if linears[0].in_features != pol.frame_stack * n_in:  # pragma: no cover
        raise ArtefactError(
            f"{where}: the actor takes {linears[0].in_features} inputs, not frame_stack "
            f"{pol.frame_stack} x {n_in} observations"
        )
    npz = _weights_npz(linears)
    training = {"num_timesteps": int(pol.model.num_timesteps)}
    for key in ("settings_sha256", "seed", "timesteps"):
        if key in settings:
            training[key] = settings[key]
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "algo": algo,
        "env_id": env_id,
        "scenario": str(scenario),
        "scenario_name": scenario_name,
        "observation": obs_sig,
        "action": act_box,
        "net_arch": [int(lin.out_features) for lin in linears[:-1]],
        "activation": activation,
        "output": algo_spec(algo).output,
        "normalize": _normalize_block(pol.filter),
        **({"frame_stack": pol.frame_stack} if pol.frame_stack > 1 else {}),
        **({"residual": residual} if residual else {}),
        "training": training,
        "policy_sha256": sha256_hex(npz),
    }
    text = json.dumps(meta, indent=1, allow_nan=False) + "\n"

    def build(tmp: Path) -> None:
        (tmp / "policy.npz").write_bytes(npz)
        (tmp / "policy.json").write_text(text, encoding="utf-8")

    return write_output_folder(target, build, kind="policy")


def _policy_target(dest_folder: str | Path):
    """The checked output folder: absent, empty or an exported policy wing-env wrote."""
    target = prepare_output_folder(
        dest_folder, option="dest_folder", kind="policy", offers_overwrite=False
    )
    other = sorted(set(target.owned) - set(POLICY_FILES))
    if other:  # a run or report folder: replacing its contents would delete the user's work
        raise OutputError(
            f"dest_folder = {target.shown}: a wing-env folder holding {', '.join(other[:3])}, "
            "not an exported policy; choose another folder"
        )
    return target


def _residual_block(run: Path, algo: str) -> dict[str, Any] | None:
    """``policy.json``'s ``residual``: the corrected controller, scale and appended inputs.

    None for a policy whose action is the action (:attr:`agents.registry.AlgoSpec.residual`).
    """
    on = algo_spec(algo).residual
    if on is None:
        return None
    from agents.learned.hyperparams import RESIDUAL_INPUTS
    from agents.learned.load import residual_scale

    return {"controller": on, "scale": residual_scale(run), "inputs": list(RESIDUAL_INPUTS)}


def _load_run(run: Path, algo: str, scenario: str, trust_pickle: bool, env_id: str):
    """The run's SB3 policy on its scenario's env: (policy, observation, action, scenario name).

    The observation is the env's; a residual controller's network sees it augmented
    (:func:`agents.learned.residual.residual_space`).
    """
    from agents.envs import make_env
    from agents.learned.policy import SB3Policy

    env = make_env(scenario, env_id)
    extra = {}
    if algo_spec(algo).residual is not None:
        from agents.learned.residual import residual_space

        extra["observation_space"] = residual_space(env.observation_space)
    try:
        pol = SB3Policy(
            run, algo=algo, env=env, trust_pickle=trust_pickle, scenario=scenario, **extra
        )
        return (
            pol,
            observation_signature(env),
            box_of(env.action_space),
            str(env.unwrapped.scenario.name),
        )
    finally:
        env.close()


def _weights_npz(linears) -> bytes:
    """``policy.npz``: the layers' float32 weights and biases ``w0, b0, ...`` (no pickle)."""
    arrays: dict[str, np.ndarray] = {}
    for i, lin in enumerate(linears):
        arrays[f"w{i}"] = lin.weight.detach().cpu().numpy().astype(np.float32)
        arrays[f"b{i}"] = lin.bias.detach().cpu().numpy().astype(np.float32)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _normalize_block(f) -> dict[str, Any] | None:
    """``policy.json``'s ``normalize``: VecNormalize's observation statistics (None: none)."""
    if f.mean is None:
        return None
    return {
        "mean": np.asarray(f.mean, dtype=np.float64).tolist(),
        "var": np.asarray(f.var, dtype=np.float64).tolist(),
        "clip_obs": float(f.clip_obs),
        "epsilon": float(f.epsilon),
    }
