"""One evaluator for every controller: seeded episodes -> per-episode records -> CIs.

Every controller sees the same event schedules: episode i of a scenario is ``env.reset(seed=
seed + i)``, whichever controller runs it. A record is keyed by ``scenario, controller,
train_seed`` (None for model-based controllers) and ``episode_seed``. Episodes are
independent tasks dispatched by an executor (``agents.executor``) in chunks
(:class:`EpisodeChunk`, :func:`run_chunk`: the one episode loop of the package), so the same
seeds give the same numbers on any backend.

Metrics per episode (SI): ``return``, ``peak_tip_deflection_m``, ``rms_tip_deflection_m``,
``peak_tip_twist_rad``, ``rms_tip_twist_rad``, ``peak_root_bending_moment_nm``,
``peak_root_torque_nm``, ``rms_control`` (RMS applied control moment [N m/m]),
``peak_control_nm`` [N m/m], ``failure`` (0/1); paired with the open loop on the same seed:
``reduction_peak_tip_deflection_pct`` = 100 (1 - peak/peak_open) and ``efficacy`` =
(J_open - J)/(J_open - J_clairvoyant), J = -return (NaN on episodes where the clairvoyant
optimum itself fails: failure is then unavoidable and the truncated return is not the quadratic
cost the optimum minimises).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.base import Controller
from agents.envs import make_env
from agents.registry import get, make_controller
from agents.stats import bootstrap_ci
from wing_env.config_core import ConfigError, short_repr

__all__ = [
    "HISTORY_KEYS",
    "RECORD_KEYS",
    "EpisodeChunk",
    "aggregate",
    "episode_returns",
    "evaluate",
    "plateau_for",
    "reference_gap",
    "run_chunk",
    "run_episode",
]

#: The keys that name an episode record, first in every record.
RECORD_KEYS = ("scenario", "controller", "train_seed", "episode_seed")
EPISODE_METRICS = (
    "return",
    "peak_tip_deflection_m",
    "rms_tip_deflection_m",
    "peak_tip_twist_rad",
    "rms_tip_twist_rad",
    "peak_root_bending_moment_nm",
    "peak_root_torque_nm",
    "rms_control",
    "peak_control_nm",
    "failure",
)


def run_episode(
    env: Any,
    controller: Controller,
    seed: int,
    *,
    on_step: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Run one seeded episode; return its metrics and time histories.

    Parameters
    ----------
    env : gymnasium.Env
        The env (reset here with ``seed``).
    controller : Controller
        Reset here with ``seed`` and the reset ``info``.
    seed : int
        The episode seed.
    on_step : callable, optional
        Called with each step's ``info`` (a diagnostic's view of the steps; the loop and its
        record do not change).

    Returns
    -------
    dict
        The metrics of :data:`EPISODE_METRICS` plus ``episode_seed``, ``steps`` and arrays
        ``time``, ``tip_deflection``, ``tip_twist``, ``control_moment``.
    """
    obs, info = env.reset(seed=seed)
    controller.reset(seed, info)
    base = env.unwrapped
    keys = ("tip_deflection", "tip_twist", "root_bending_moment", "root_torque", "control_moment")
    hist: dict[str, list[float]] = {k: [info[k]] for k in keys}
    times = [info["time"]]
    total = 0.0
    failure = 0
    while True:
        if controller.needs_state:
            controller.observe_state(base.state)
        obs, reward, terminated, truncated, info = env.step(controller.act(obs))
        if on_step is not None:
            on_step(info)
        total += reward
        for k in keys:
            hist[k].append(info[k])
        times.append(info["time"])
        if terminated or truncated:
            failure = int(info.get("failure") is not None)
            break
    arr = {k: np.asarray(v) for k, v in hist.items()}
    u = arr["control_moment"][:-1] if len(times) > 1 else arr["control_moment"]
    return {
        "episode_seed": int(seed),
        "steps": len(times) - 1,
        "return": float(total),
        "peak_tip_deflection_m": float(np.max(np.abs(arr["tip_deflection"]))),
        "rms_tip_deflection_m": float(np.sqrt(np.mean(arr["tip_deflection"] ** 2))),
        "peak_tip_twist_rad": float(np.max(np.abs(arr["tip_twist"]))),
        "rms_tip_twist_rad": float(np.sqrt(np.mean(arr["tip_twist"] ** 2))),
        "peak_root_bending_moment_nm": float(np.max(np.abs(arr["root_bending_moment"]))),
        "peak_root_torque_nm": float(np.max(np.abs(arr["root_torque"]))),
        "rms_control": float(np.sqrt(np.mean(u**2))),
        "peak_control_nm": float(np.max(np.abs(u))),
        "failure": failure,
        "time": np.asarray(times),
        "tip_deflection": arr["tip_deflection"],
        "tip_twist": arr["tip_twist"],
        "control_moment": arr["control_moment"],
    }


@dataclass(frozen=True)
class EpisodeChunk:
    """One controller (one training run) on a list of seeded episodes of a scenario.

    The unit of work of every evaluation (:func:`evaluate`, the benchmark, tuning and
    ablations). A learned controller is loaded once per chunk; a model-based one is built
    afresh with each episode's env (it reads that env's plant). ``train_seed`` names the
    training run of a learned controller (``model`` is its folder); None for model-based
    controllers. With ``keep_first_history`` the first episode's record keeps its time
    histories (as lists).
    """

    scenario: str
    controller: str
    seeds: tuple[int, ...]
    model: str | None = None
    train_seed: int | None = None
    env_kwargs: tuple[tuple[str, Any], ...] = ()
    keep_first_history: bool = False
    trust_pickle: bool = False
    allow_other_scenario: bool = False


HISTORY_KEYS = ("time", "tip_deflection", "tip_twist", "control_moment")


def _record(chunk: EpisodeChunk, out: dict[str, Any], keep_history: bool) -> dict[str, Any]:
    """The record of one episode: its keys first, then the metrics (histories if kept)."""
    if keep_history:
        out.update({k: np.asarray(out[k], dtype=float).tolist() for k in HISTORY_KEYS})
    else:
        for k in HISTORY_KEYS:
            out.pop(k)
    key = (chunk.scenario, chunk.controller, chunk.train_seed, out.pop("episode_seed"))
    head = dict(zip(RECORD_KEYS, key))
    return {**head, **out}


def run_chunk(chunk: EpisodeChunk) -> list[dict[str, Any]]:
    """Execute a chunk in this process: its per-episode records in seed order.

    Every episode gets a fresh env (``make_env(scenario, **env_kwargs)``), closed afterwards.
    """
    learned = get(chunk.controller).learned
    ctrl = None
    records = []
    for i, seed in enumerate(chunk.seeds):
        env = make_env(chunk.scenario, **dict(chunk.env_kwargs))
        try:
            if ctrl is None or not learned:
                ctrl = make_controller(
                    chunk.controller,
                    env,
                    chunk.model,
                    trust_pickle=chunk.trust_pickle,
                    scenario=chunk.scenario,
                    allow_other_scenario=chunk.allow_other_scenario,
                )
            out = run_episode(env, ctrl, seed)
        finally:
            env.close()
        records.append(_record(chunk, out, chunk.keep_first_history and i == 0))
    return records


def episode_returns(
    controller: str, scenario: str, seeds: Sequence[int], model: str | None = None
) -> list[float]:
    """The return of each seeded episode (one chunk), e.g. a tuning objective's."""
    chunk = EpisodeChunk(scenario, controller, tuple(int(s) for s in seeds), model)
    return [float(r["return"]) for r in run_chunk(chunk)]


def reference_gap(scenario: str, episodes: int, env_id: str | None = None) -> float:
    """R_LQR - R_open on the evaluation callback's episodes: the plateau criterion's scale.

    The mean return of LQR minus the open loop's over the seeds ``EVAL_SEED + i``
    (``i < episodes``), the episodes a training run's evaluation callback plays
    (:mod:`agents.learned.plateau`) [-].
    """
    from agents.seeds import EVAL_SEED

    seeds = tuple(EVAL_SEED + i for i in range(episodes))
    kw = () if env_id is None else (("env_id", env_id),)
    returns = {
        c: [r["return"] for r in run_chunk(EpisodeChunk(scenario, c, seeds, None, None, kw))]
        for c in ("openloop", "lqr")
    }
    return float(np.mean(returns["lqr"])) - float(np.mean(returns["openloop"]))


def plateau_for(
    scenario: str,
    fraction: float,
    cap: int,
    episodes: int,
    *,
    min_timesteps: int | None = None,
    env_id: str | None = None,
):
    """The :class:`agents.learned.plateau.Plateau` of a run of ``cap`` env steps.

    No stop before ``min_timesteps`` (default a quarter of the cap); the gap is
    :func:`reference_gap` on the run's ``episodes`` callback episodes.
    """
    from agents.learned.plateau import Plateau

    floor = min_timesteps if min_timesteps is not None else max(1, int(cap) // 4)
    return Plateau(float(fraction), int(floor), reference_gap(scenario, episodes, env_id))


def _paired(episodes: list[dict[str, Any]]) -> None:
    """Add the open-loop-relative metrics in place (same scenario and seed)."""
    by_key = {
        (e["scenario"], e["controller"], e["episode_seed"]): e
        for e in episodes
        if not get(e["controller"]).learned
    }
    for e in episodes:
        ref = by_key.get((e["scenario"], "openloop", e["episode_seed"]))
        opt = by_key.get((e["scenario"], "clairvoyant", e["episode_seed"]))
        e["reduction_peak_tip_deflection_pct"] = (
            100.0 * (1.0 - e["peak_tip_deflection_m"] / ref["peak_tip_deflection_m"])
            if ref is not None and ref["peak_tip_deflection_m"] > 0
            else float("nan")
        )
        eff = float("nan")
        # Efficacy is defined where the clairvoyant optimum completes the episode: when even it
        # fails, the env's termination penalty makes the return non-quadratic and its optimum
        # of the quadratic cost no longer bounds the other controllers (docs/benchmark.md).
        if ref is not None and opt is not None and not opt["failure"]:
            gap = opt["return"] - ref["return"]  # J_open - J_clairvoyant
            if gap > 1e-12 * max(1.0, abs(ref["return"])):
                eff = (e["return"] - ref["return"]) / gap
        e["efficacy"] = eff


AGGREGATE_METRICS = (*EPISODE_METRICS, "reduction_peak_tip_deflection_pct", "efficacy")


def aggregate(episodes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Long-format rows {scenario, controller, metric, mean, ci_low, ci_high, n}.

    Adds the open-loop-relative metrics to the records in place. A learned controller's
    records of all its training runs are pooled (``n`` counts runs x episodes).
    """
    _paired(episodes)
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for e in episodes:
        groups.setdefault((e["scenario"], e["controller"]), []).append(e)
    rows = []
    for (scenario, controller), eps in groups.items():
        eps = sorted(eps, key=lambda e: (e["train_seed"] or 0, e["episode_seed"]))
        for metric in AGGREGATE_METRICS:
            vals = [float(e[metric]) for e in eps]
            mean, lo, hi = bootstrap_ci(vals)
            n = int(np.sum(np.isfinite(vals)))
            rows.append(
                {
                    "scenario": scenario,
                    "controller": controller,
                    "metric": metric,
                    "mean": mean,
                    "ci_low": lo,
                    "ci_high": hi,
                    "n": n,
                }
            )
    return rows


def evaluate(
    controllers: Sequence[str],
    scenario: str = "gust",
    episodes: int = 10,
    seed: int = 0,
    *,
    models: dict[str, str] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    executor: Any = None,
    trust_pickle: bool = False,
    allow_other_scenario: bool = False,
) -> dict[str, Any]:
    """Evaluate controllers on the same seeded episodes of one scenario.

    ``trust_pickle`` allows the learned policies' older pickled files
    (:class:`agents.learned.policy.SB3Policy`). A learned model (run folder or exported
    policy) trained on another scenario is refused unless ``allow_other_scenario`` and its
    observation space matches the scenario's exactly; one of another algorithm or observation
    space always is.

    The open loop and the clairvoyant optimum are always run too (the reductions and the
    efficacy are relative to them). The env is :data:`wing_env.ENV_ID`'s unless
    ``env_kwargs`` names an ``env_id``; with learned models it is the env id they recorded
    (all the same, else a one-line ConfigError), so a v1 policy is evaluated on v1.

    Returns
    -------
    dict
        ``episodes`` (per-episode metrics) and ``results`` (long-format aggregated rows).
    """
    from agents.executor import LocalExecutor
    from agents.learned.load import model_env_id, training_seed

    names = list(dict.fromkeys(["openloop", *controllers, "clairvoyant"]))
    for name in names:
        get(name)
    if episodes < 1:
        raise ConfigError(f"episodes = {episodes}: must be >= 1")
    models = models or {}
    env_kwargs = dict(env_kwargs or {})
    recorded = {m: model_env_id(m) for m in models.values()}
    ids = sorted({e for e in recorded.values() if e is not None})
    if len(ids) > 1:
        raise ConfigError(f"models = {short_repr(recorded)}: recorded different env ids {ids}")
    if ids and env_kwargs.setdefault("env_id", ids[0]) != ids[0]:
        raise ConfigError(
            f"env_id = {env_kwargs['env_id']!r}: the models were trained on {ids[0]!r}"
        )
    kw = tuple(sorted(env_kwargs.items()))
    executor = executor or LocalExecutor()
    seeds = [seed + i for i in range(episodes)]
    # contiguous blocks of episodes, about one per worker: records come back in task order
    parts = max(1, min(episodes, int(getattr(executor, "workers", 1) or 1)))
    bounds = [round(j * episodes / parts) for j in range(parts + 1)]
    blocks = [tuple(seeds[bounds[j] : bounds[j + 1]]) for j in range(parts)]
    chunks = [
        EpisodeChunk(
            scenario,
            name,
            block,
            models.get(name),
            training_seed(models.get(name)),
            kw,
            trust_pickle=trust_pickle,
            allow_other_scenario=allow_other_scenario,
        )
        for name in names
        for block in blocks
    ]
    done = executor.map(run_chunk, chunks, weights=[get(c.controller).eval_cost for c in chunks])
    eps = [e for part in done for e in part]
    return {"episodes": eps, "results": aggregate(eps)}
