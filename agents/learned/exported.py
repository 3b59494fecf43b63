"""Trained SB3 policies exported as plain arrays: load without unpickling, act deterministically.

A committed policy is a folder (written through :mod:`wing_env.report.io`: atomic files and the
manifest :data:`wing_env.report.io.MARKER`) with two files:

``policy.npz``
    ``np.savez`` of float32 arrays only (loaded with ``allow_pickle=False``): ``w0, b0, ...,
    w{L}, b{L}``, the weights and biases of the deterministic actor in layer order, ``w_i`` of
    shape ``(out, in)`` (torch's ``nn.Linear`` layout). Only what the deterministic action needs:

    ======  =====================================================  =====================
    algo    layers                                                 output rule
    ======  =====================================================  =====================
    ppo     ``mlp_extractor.policy_net`` then ``action_net``        ``clip``: the mean
    sac     ``actor.latent_pi`` then ``actor.mu``                   ``tanh``: tanh(mu)
    td3     ``actor.mu`` (its last Tanh is the output rule)         ``tanh``
    ======  =====================================================  =====================

``policy.json``
    ``format`` (``"wing-env-policy"``), ``version`` (1), ``algo``, ``env_id``
    (the run's: v1 or v2), ``scenario`` (as trained: a name or a YAML path) and
    ``scenario_name``; ``observation``: ``shape``, ``dtype``, ``low``/``high`` (the bounds of the
    scenario's observation space), ``names``, ``obs_mode`` and ``settings`` (the scenario's
    ``observation`` block less ``noise_std``: ``events``, ``mach``, ``bound``); ``action``:
    ``shape``, ``dtype``, ``low``, ``high``; ``net_arch`` (hidden sizes), ``activation``
    (hidden layers: one of :data:`ACTIVATIONS`), ``output`` (``clip`` or ``tanh``),
    ``normalize`` (null, or VecNormalize's observation ``mean``, ``var``, ``clip_obs``,
    ``epsilon``); ``frame_stack`` (K, only when K > 1: absent means 1, so files of policies
    without a history are unchanged); ``residual`` (only for a residual controller such as
    ``ppo+lqg``, :mod:`agents.learned.residual`: ``controller`` ``"lqg"``, ``scale`` and
    ``inputs``, the entries appended to the observation before step 1, whose ``normalize``
    statistics then cover them too); ``training`` (``settings_sha256``, ``seed``,
    ``timesteps`` from ``run.json`` where present, and the model's ``num_timesteps``);
    ``policy_sha256`` (SHA-256 of ``policy.npz``).

The action of an observation ``o`` (float32, shape ``observation.shape``, the scenario's single
observation):

1. ``z = clip((o - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)`` in float64 (as SB3's
   ``VecNormalize``), then rounded to float32 (as SB3 feeds its policy); no-op without
   ``normalize``;
   with ``frame_stack`` K > 1 the input is ``h = [z_{t-K+1}, ..., z_t]`` (K x n values, oldest
   first), the frames before the episode's first observation zero (SB3's ``VecFrameStack``
   around ``VecNormalize``; :meth:`ExportedPolicy.reset` clears the history);
2. ``h = act(w_i h + b_i)`` for each hidden layer, then ``y = w_L h + b_L``, in float64 with
   each dot product an elementwise product summed by numpy (no BLAS: one thread, a summation
   order that does not depend on threads or BLAS kernels);
3. ``clip``: ``a = y``; ``tanh``: ``a = low + (tanh(y) + 1) (high - low) / 2`` (SB3's
   ``unscale_action``); finally ``a`` is rounded to float32 and clipped to ``[-1, 1]``.

SB3's ``model.predict(z, deterministic=True)`` agrees to about 1e-6 (float32 torch arithmetic);
:class:`ExportedPolicy` is bitwise repeatable (same numpy build and CPU), so the benchmark
evaluating learned controllers through it and ``wing-env evaluate`` on the committed folder give
identical rows.

Every file that is missing, corrupt, truncated, tampered with (SHA-256 mismatch), inconsistent
(shapes against ``net_arch`` and the spaces, dtypes, missing or extra arrays) or holds a pickled
object raises :class:`wing_env.report.io.ArtefactError` (one line). A policy trained for another
algorithm, or on an observation space that differs from the evaluated env's, is refused the
same way (:func:`agents.learned.signature.check_observation`). The export itself is
:func:`agents.learned.export.export_policy`.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned.frames import STATS_MAX, ObservationFilter, check_norm_constants
from agents.learned.hyperparams import MAX_FRAME_STACK, MAX_NETWORK_PARAMETERS, RESIDUAL_INPUTS
from agents.learned.signature import box_of, check_observation, check_scenario, scenario_of
from agents.registry import ALGOS, algo_spec
from wing_env import ENV_IDS
from wing_env.report.io import ArtefactError, NpzArchive, read_input_bytes, read_json

__all__ = [
    "ACTIVATIONS",
    "FORMAT",
    "POLICY_FILES",
    "VERSION",
    "ExportedPolicy",
    "is_exported_policy",
    "sha256_hex",
]

FORMAT = "wing-env-policy"
VERSION = 1
POLICY_FILES = ("policy.json", "policy.npz")
_MAX_NPZ = 64 << 20  # bytes of policy.npz
_MAX_WIDTH = 4096  # units of one layer
_MAX_LAYERS = 16

ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0.0, x, np.expm1(np.minimum(x, 0.0))),
    "leaky_relu": lambda x: np.where(x > 0.0, x, 0.01 * x),
}


def sha256_hex(data: bytes) -> str:
    """SHA-256 (hex) of bytes (``policy_sha256``)."""
    return hashlib.sha256(data).hexdigest()


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def is_exported_policy(folder: str | Path) -> bool:
    """True when ``folder`` is a folder holding ``policy.json`` (an exported policy).

    The one test of "exported policy or training run?" (the loader, the evaluator's training
    seed and the benchmark's finished-run check all ask it).
    """
    p = Path(folder)
    return p.is_dir() and os.path.lexists(p / "policy.json")


def _need(data: dict[str, Any], key: str, kind, where: str) -> Any:
    v = data.get(key)
    ok = isinstance(v, kind) and not (kind is not bool and isinstance(v, bool))
    if not ok:
        names = kind.__name__ if isinstance(kind, type) else "/".join(k.__name__ for k in kind)
        raise ArtefactError(f"{where}: {key} = {_short(v)}: expected {names}")
    return v


def _numbers(
    v: Any, n: int, where: str, key: str, *, positive: bool = False, bound: float | None = None
) -> np.ndarray:
    if not isinstance(v, list) or len(v) != n:
        raise ArtefactError(f"{where}: {key}: expected a list of {n} numbers")
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise ArtefactError(f"{where}: {key}: expected numbers")
    arr = np.asarray(v, dtype=np.float64)
    if not np.all(np.isfinite(arr)) or (positive and np.any(arr < 0)):
        raise ArtefactError(f"{where}: {key}: must be finite{' and >= 0' if positive else ''}")
    if bound is not None and np.any(np.abs(arr) > bound):
        raise ArtefactError(
            f"{where}: {key}: up to {float(np.max(np.abs(arr))):.4g}: allowed |values| <= {bound:g}"
        )
    return arr


def _checkbox_of(box: Any, where: str, key: str) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    if not isinstance(box, dict):
        raise ArtefactError(f"{where}: {key}: expected an object")
    shape = box.get("shape")
    if (
        not isinstance(shape, list)
        or len(shape) != 1
        or not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= 4096 for n in shape)
    ):
        raise ArtefactError(f"{where}: {key}.shape = {_short(shape)}: expected [n], 1 <= n <= 4096")
    if box.get("dtype") != "float32":
        raise ArtefactError(f"{where}: {key}.dtype = {box.get('dtype')!r}: allowed 'float32'")
    n = shape[0]
    low = _numbers(box.get("low"), n, where, f"{key}.low")
    high = _numbers(box.get("high"), n, where, f"{key}.high")
    if np.any(low > high):
        raise ArtefactError(f"{where}: {key}: low > high")
    return (n,), low, high


def _read_meta(path: Path) -> dict[str, Any]:
    where = f"policy {path}"
    data = read_json(path, "policy")
    if not isinstance(data, dict):
        raise ArtefactError(f"{where}: corrupt (expected a JSON object)")
    if data.get("format") != FORMAT:
        raise ArtefactError(f"{where}: format = {_short(data.get('format'))}: allowed {FORMAT!r}")
    if data.get("version") != VERSION:
        raise ArtefactError(f"{where}: version = {_short(data.get('version'))}: allowed {VERSION}")
    algo = _need(data, "algo", str, where)
    if algo not in ALGOS:
        raise ArtefactError(f"{where}: algo = {algo!r}: allowed {', '.join(ALGOS)}")
    if data.get("env_id") not in ENV_IDS[1:]:
        raise ArtefactError(
            f"{where}: env_id = {_short(data.get('env_id'))}: allowed {', '.join(ENV_IDS[1:])}"
        )
    _need(data, "scenario", str, where)
    _need(data, "scenario_name", str, where)
    obs = _need(data, "observation", dict, where)
    (n_obs,), _, _ = _checkbox_of(obs, where, "observation")
    names = obs.get("names")
    if not isinstance(names, list) or not all(isinstance(s, str) for s in names):
        raise ArtefactError(f"{where}: observation.names: expected a list of strings")
    if not isinstance(obs.get("obs_mode"), str) or not isinstance(obs.get("settings"), dict):
        raise ArtefactError(f"{where}: observation: needs obs_mode (string) and settings (object)")
    (n_act,), _, _ = _checkbox_of(_need(data, "action", dict, where), where, "action")
    arch = _need(data, "net_arch", list, where)
    if len(arch) >= _MAX_LAYERS or not all(
        isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= _MAX_WIDTH for n in arch
    ):
        raise ArtefactError(
            f"{where}: net_arch = {_short(arch)}: expected < {_MAX_LAYERS} sizes in "
            f"[1, {_MAX_WIDTH}]"
        )
    act = _need(data, "activation", str, where)
    if act not in ACTIVATIONS:
        raise ArtefactError(
            f"{where}: activation = {act!r}: allowed {', '.join(sorted(ACTIVATIONS))}"
        )
    output = algo_spec(algo).output
    if data.get("output") != output:
        raise ArtefactError(
            f"{where}: output = {_short(data.get('output'))}: {algo} needs {output!r}"
        )
    n_obs += _residual_inputs(data, algo, where)  # the network's input: observation + these
    data["_n_in"] = n_obs
    norm = data.get("normalize")
    if norm is not None:
        if not isinstance(norm, dict):
            raise ArtefactError(f"{where}: normalize: expected null or an object")
        data["_mean"] = _numbers(norm.get("mean"), n_obs, where, "normalize.mean", bound=STATS_MAX)
        data["_var"] = _numbers(
            norm.get("var"), n_obs, where, "normalize.var", positive=True, bound=STATS_MAX**2
        )
        check_norm_constants(norm, where, ("clip_obs", "epsilon"), prefix="normalize.")
    k = data.get("frame_stack", 1)
    if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_FRAME_STACK:
        raise ArtefactError(
            f"{where}: frame_stack = {_short(k)}: allowed integers 1 to {MAX_FRAME_STACK}"
        )
    data["_frame_stack"] = k
    if not isinstance(data.get("training", {}), dict):
        raise ArtefactError(f"{where}: training: expected an object")
    sha = data.get("policy_sha256")
    if not isinstance(sha, str) or len(sha) != 64 or any(c not in "0123456789abcdef" for c in sha):
        raise ArtefactError(f"{where}: policy_sha256 = {_short(sha)}: expected 64 hex digits")
    data["_sizes"] = sizes = [k * n_obs, *arch, n_act]
    n_params = sum(a * b + b for a, b in zip(sizes[:-1], sizes[1:]))
    if n_params > MAX_NETWORK_PARAMETERS:  # checked before policy.npz is read
        raise ArtefactError(
            f"{where}: net_arch = {_short(arch)}: {n_params:,} parameters for {sizes[0]} inputs "
            f"(about as many multiply-adds per step); allowed at most {MAX_NETWORK_PARAMETERS:,}"
        )
    return data


def _residual_inputs(data: dict[str, Any], algo: str, where: str) -> int:
    """Inputs a residual controller's network takes beyond the observation (0: none).

    ``residual`` (``{"controller", "scale", "inputs"}``, :mod:`agents.learned.residual`) is
    required exactly for the algorithms of :attr:`agents.registry.AlgoSpec.residual`.
    """
    on = algo_spec(algo).residual
    block = data.get("residual")
    if on is None:
        if block is not None:
            raise ArtefactError(f"{where}: residual: {algo} is not a residual controller")
        return 0
    if not isinstance(block, dict) or block.get("controller") != on:
        raise ArtefactError(f"{where}: residual: {algo} needs {{'controller': {on!r}, ...}}")
    scale = block.get("scale")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 < scale <= 2:
        raise ArtefactError(f"{where}: residual.scale = {_short(scale)}: allowed (0, 2]")
    if block.get("inputs") != list(RESIDUAL_INPUTS):
        raise ArtefactError(
            f"{where}: residual.inputs = {_short(block.get('inputs'))}: allowed "
            f"{list(RESIDUAL_INPUTS)}"
        )
    return len(RESIDUAL_INPUTS)


def _read_arrays(path: Path, meta: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    where = f"policy weights {path}"
    raw = read_input_bytes(path, "policy weights", _MAX_NPZ, follow=False)
    if sha256_hex(raw) != meta["policy_sha256"]:
        raise ArtefactError(f"{where}: SHA-256 differs from policy.json's policy_sha256 (altered?)")
    sizes = meta["_sizes"]
    n_layers = len(sizes) - 1
    shapes = {}
    for i in range(n_layers):
        shapes[f"w{i}"] = (sizes[i + 1], sizes[i])
        shapes[f"b{i}"] = (sizes[i + 1],)
    expected_bytes = 4 * sum(int(np.prod(s)) for s in shapes.values())
    limit = expected_bytes + (64 << 10)  # plus the npy headers (and room to name extra arrays)
    arrays: dict[str, np.ndarray] = {}
    with NpzArchive(raw, where, limit=limit, max_members=len(shapes) + 16) as npz:
        keys = set(npz.headers)
        if keys != set(shapes):
            missing, extra = sorted(set(shapes) - keys), sorted(keys - set(shapes))
            raise ArtefactError(
                f"{where}: arrays missing {missing or 'none'}, unexpected {extra or 'none'} "
                f"(net_arch {meta['net_arch']})"
            )
        for key in shapes:  # the declared dtype and shape (layer order), before reading any
            h, shape = npz.headers[key], shapes[key]
            if h.dtype != np.float32 or h.shape != shape:
                raise ArtefactError(
                    f"{where}: {key}: {h.dtype} {h.shape}, expected float32 {shape} "
                    f"(net_arch {meta['net_arch']}, spaces {sizes[0]} -> {sizes[-1]})"
                )
        for key in sorted(shapes):
            arrays[key] = npz.read(key)
    layers = []
    for i in range(n_layers):
        w, b = arrays[f"w{i}"], arrays[f"b{i}"]
        for key, arr in ((f"w{i}", w), (f"b{i}", b)):
            if not np.all(np.isfinite(arr)):
                raise ArtefactError(f"{where}: {key}: non-finite values")
        layers.append((w.astype(np.float64), b.astype(np.float64)))
    return layers


class ExportedPolicy:
    """An exported policy folder (``policy.json`` + ``policy.npz``) as a deterministic controller.

    Parameters
    ----------
    folder : str or Path
        The folder written by :func:`export_policy`.
    algo : {"ppo", "sac", "td3"}, optional
        The controller it is evaluated as; a policy of another algorithm is refused.
    env : gymnasium.Env, optional
        The env it will run on (its observation signature must equal the policy's); default:
        a fresh env of the policy's scenario.
    scenario : str, optional
        The evaluated scenario as named by the user (default: the env's scenario name). A
        policy trained on another scenario is refused unless ``allow_other_scenario``.
    allow_other_scenario : bool
        Run on another scenario when the observation spaces match exactly.
    trust_pickle : bool
        Accepted for the registry's uniform call; nothing here is ever unpickled.
    observation_space : gymnasium.spaces.Box, optional
        The network's input when it is not the env's observation (a residual controller's:
        :func:`agents.learned.residual.residual_space`); its shape must be the policy's input.

    Notes
    -----
    A policy with ``frame_stack`` K > 1 keeps the last K normalised observations (module notes);
    :meth:`reset` zero-fills them and :meth:`act` must be called once per env step.
    """

    needs_state = False

    def __init__(
        self,
        folder: str | Path,
        algo: str | None = None,
        *,
        env: Any = None,
        scenario: str | None = None,
        allow_other_scenario: bool = False,
        trust_pickle: bool = False,
        observation_space: Any = None,
    ) -> None:
        folder = Path(folder)
        meta = _read_meta(folder / "policy.json")
        where = f"policy {folder}"
        if algo is not None and meta["algo"] != algo:
            raise ArtefactError(f"{where}: trained with algo = {meta['algo']!r}, not {algo!r}")
        self.layers = _read_arrays(folder / "policy.npz", meta)
        if env is None:
            from agents.envs import make_env

            env = make_env(meta["scenario"], meta["env_id"])  # the env id it was trained on
            scenario = meta["scenario"]
        shown = scenario_of(env, scenario)
        check_scenario(meta["scenario"], meta["scenario_name"], shown, where, allow_other_scenario)
        check_observation(meta["observation"], env, where, shown)
        if box_of(env.action_space) != {**meta["action"]}:
            raise ArtefactError(f"{where}: trained for another action space than the env's")
        self.meta = meta
        self.name = meta["algo"]
        self._act = ACTIVATIONS[meta["activation"]]
        self._tanh = meta["output"] == "tanh"
        self._low = np.asarray(meta["action"]["low"], dtype=np.float32)
        self._high = np.asarray(meta["action"]["high"], dtype=np.float32)
        norm = meta["normalize"]
        self._shape = (int(meta["_n_in"]),)  # the observation (+ a residual's inputs)
        if observation_space is not None and tuple(observation_space.shape) != self._shape:
            raise ArtefactError(
                f"{where}: takes inputs of shape {self._shape}, not "
                f"{tuple(observation_space.shape)}"
            )
        self.frame_stack = int(meta["_frame_stack"])
        self.filter = ObservationFilter(
            self._shape[0],
            self.frame_stack,
            *(
                (meta["_mean"], meta["_var"], float(norm["clip_obs"]), float(norm["epsilon"]))
                if norm is not None
                else ()
            ),
        )

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Start an episode: the frame history (``frame_stack`` > 1) is zero-filled."""
        self.filter.reset()

    def observe_state(self, x: np.ndarray) -> None:
        """Not used."""

    def _normalised(self, obs: np.ndarray) -> np.ndarray:
        """Step 1 of the module notes on a batch ``(n, n_obs)``: float32 ``z``."""
        o = np.asarray(obs, dtype=np.float32)
        if o.ndim != 2 or o.shape[1:] != self._shape:
            raise ValueError(f"obs shape {o.shape}: expected (n, {self._shape[0]})")
        return self.filter.normalise(o.astype(np.float64))

    def actions(self, obs: np.ndarray) -> np.ndarray:
        """Deterministic actions of a batch ``(n, n_obs)`` of observations -> ``(n, n_act)``.

        Only for policies without a frame history (``frame_stack`` 1): each row is acted on
        alone. A policy with ``frame_stack`` > 1 acts one step at a time (:meth:`act`).
        """
        if self.frame_stack != 1:
            raise ValueError(
                f"frame_stack = {self.frame_stack}: a policy with a frame history acts one "
                "step at a time (act)"
            )
        return self._forward(self._normalised(obs))

    def _forward(self, z: np.ndarray) -> np.ndarray:
        """Steps 2-3 of the module notes on a batch of float32 network inputs."""
        h = z.astype(np.float64)
        last = len(self.layers) - 1
        for i, (w, b) in enumerate(self.layers):
            # elementwise products summed by numpy: no BLAS, no thread-dependent order
            h = (h[:, None, :] * w[None, :, :]).sum(axis=2) + b
            if i < last:
                h = self._act(h)
        if self._tanh:
            a = np.tanh(h).astype(np.float32)
            a = self._low + (np.float32(0.5) * (a + np.float32(1.0)) * (self._high - self._low))
        else:
            a = h.astype(np.float32)
        return np.clip(a.astype(np.float32), -1.0, 1.0)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Observation -> deterministic action, shape (1,), float32, in [-1, 1].

        With ``frame_stack`` > 1, call it once per env step, after :meth:`reset`.
        """
        o = np.asarray(obs, dtype=np.float32).reshape(1, -1)
        if self.frame_stack == 1:
            return self.actions(o)[0]
        return self._forward(self.filter.push(self._normalised(o)[0])[None, :])[0]
