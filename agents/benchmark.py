"""The gust-alleviation benchmark: controllers x scenarios x seeds -> report folder.

``reports/<name>/`` gets ``report.md``, a self-contained ``report.html``, PNG plots and
``results.json`` (resolved configs, package versions, long-format ``results`` rows
{scenario, controller, metric, mean, ci_low, ci_high, n}, and the per-episode metrics), written
atomically. Training runs and episodes are independent tasks on an executor (local processes or
Ray): the same seeds give the same numbers on either.
"""

from __future__ import annotations

import importlib.metadata
import json
import logging
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import EpisodeTask, aggregate, run_task
from agents.executor import LocalExecutor, make_executor

__all__ = ["TrainTask", "run_benchmark"]

log = logging.getLogger(__name__)

MODEL_BASED = ("openloop", "lqr", "lqg", "clairvoyant")
QUICK = {"scenarios": ("gust", "saturated", "mach-random"), "episodes": 8, "timesteps": 49152}
FULL = {
    "scenarios": ("gust", "saturated", "mach-random", "boom", "turbulence", "mixed"),
    "episodes": 40,
    "timesteps": None,  # the agent config's n_timesteps
}
PLOT_METRICS = (
    ("return", "return [-]"),
    ("peak_tip_deflection_m", "peak tip deflection [m]"),
    ("rms_tip_deflection_m", "RMS tip deflection [m]"),
    ("peak_tip_twist_rad", "peak tip twist [rad]"),
    ("peak_root_bending_moment_nm", "peak root bending moment [N m]"),
    ("efficacy", "efficacy (J_open - J)/(J_open - J_clairvoyant)"),
)
TABLE_METRICS = (
    "return",
    "peak_tip_deflection_m",
    "reduction_peak_tip_deflection_pct",
    "peak_tip_twist_rad",
    "peak_root_bending_moment_nm",
    "rms_control",
    "efficacy",
    "failure",
)


@dataclass(frozen=True)
class TrainTask:
    """Train one SB3 policy (an independent task)."""

    algo: str
    scenario: str
    seed: int
    timesteps: int | None
    out: str


def run_train_task(task: TrainTask) -> str:
    """Execute a training task in this process (one torch thread)."""
    import torch

    from agents.sb3 import train

    torch.set_num_threads(1)
    train(task.algo, task.scenario, task.seed, task.timesteps, task.out, progress_bar=False)
    return task.out


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("wing-env", "numpy", "scipy", "gymnasium", "stable-baselines3", "torch", "control"):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _resolved_scenarios(names) -> dict[str, Any]:
    from wing_env.envs.scenario import load_scenario

    return {n: load_scenario(n).model_dump(mode="json") for n in names}


def run_benchmark(
    name: str = "benchmark",
    *,
    quick: bool = False,
    scenarios: tuple[str, ...] | None = None,
    episodes: int | None = None,
    controllers: tuple[str, ...] = ("openloop", "lqr", "lqg", "clairvoyant", "ppo"),
    timesteps: int | None = None,
    seed: int = 0,
    backend: str = "local",
    workers: int | None = 1,
    out_root: str | Path = "reports",
    runs_root: str | Path | None = None,
    overwrite: bool = False,
) -> Path:
    """Run the benchmark and write ``<out_root>/<name>/``; returns the report.md path.

    Parameters
    ----------
    name : str
        Report folder name.
    quick : bool
        Three scenarios, 8 seeds, short PPO runs (<= 5 min on 2 cores).
    scenarios, episodes, timesteps : optional
        Overrides of the quick / full settings.
    controllers : tuple of str
        Among openloop, lqr, lqg, clairvoyant, ppo, sac, td3 (open loop and clairvoyant are
        always run: the reductions and the efficacy are relative to them).
    seed : int
        First evaluation seed (episode i: seed + i) and the training seed.
    backend, workers : str, int
        Executor (``local`` processes or ``ray``) and its size.
    out_root : str or Path
        Parent of the report folder.
    runs_root : str or Path, optional
        Where training runs go (default ``runs/<name>``); existing wing-env runs are
        resumed/reused.
    overwrite : bool
        Allow writing the report into a user's existing non-empty folder (files are added,
        never replaced; see :mod:`wing_env.report.io`).

    Every output (the report folder, each training run folder) is checked before any work
    starts; ``name`` must be one plain path component.
    """
    from agents.sb3_artefacts import prepare_run_folder
    from wing_env.config import WingConfig
    from wing_env.report.document import Document, write_report_folder
    from wing_env.report.io import atomic_write_text, check_name, prepare_output_folder
    from wing_env.report.plots import plot_benchmark_bars, plot_benchmark_histories

    check_name(name, "--name")
    target = prepare_output_folder(Path(out_root) / name, overwrite=overwrite, option="--name")
    preset = QUICK if quick else FULL
    scenarios = tuple(scenarios or preset["scenarios"])
    episodes = int(episodes or preset["episodes"])
    if timesteps is None:
        timesteps = preset["timesteps"]
    names = list(dict.fromkeys(["openloop", *controllers, "clairvoyant"]))
    learned = [c for c in names if c not in MODEL_BASED]
    runs_root = Path(runs_root or Path("runs") / name)

    train_tasks = [
        TrainTask(algo, sc, seed, timesteps, str(runs_root / f"{algo}-{sc}"))
        for algo in learned
        for sc in scenarios
    ]
    for t in train_tasks:
        prepare_run_folder(t.out, option="runs folder")
    executor = make_executor(backend, workers) if backend != "local" else LocalExecutor(workers)
    log.info("training %d policies", len(train_tasks))
    executor.map(run_train_task, train_tasks)
    models = {(t.algo, t.scenario): t.out for t in train_tasks}

    tasks = [
        EpisodeTask(sc, c, seed + i, models.get((c, sc)))
        for sc in scenarios
        for c in names
        for i in range(episodes)
    ]
    log.info("evaluating %d episodes", len(tasks))
    eps = executor.map(run_task, tasks)
    rows = aggregate(eps)
    hist_tasks = [
        EpisodeTask(sc, c, seed, models.get((c, sc)), keep_history=True)
        for sc in scenarios
        for c in names
    ]
    histories = executor.map(run_task, hist_tasks)

    results = {
        "name": name,
        "quick": quick,
        "seed": seed,
        "episodes_per_scenario": episodes,
        "training_timesteps": timesteps,
        "backend": backend,
        "controllers": names,
        "scenarios": _resolved_scenarios(scenarios),
        "wing": WingConfig().model_dump(mode="json"),
        "packages": _versions(),
        "results": rows,
        "episodes": [{k: v for k, v in e.items()} for e in eps],
    }

    def build(folder: Path) -> Document:
        doc = Document(f"Gust-alleviation benchmark: {name}")
        doc.paragraph(
            f"{len(scenarios)} scenarios x {len(names)} controllers x {episodes} seeded episodes "
            f"(seeds {seed}..{seed + episodes - 1}, the same event schedules for every "
            "controller). Mean and 95 % bootstrap CI over the episodes. Reductions and the "
            "efficacy (J_open - J)/(J_open - J_clairvoyant) are paired per seed with the open "
            "loop and the clairvoyant optimum (the best any controller can do with the same "
            "actuator bounds). Learned policies: "
            + (", ".join(f"{a} ({timesteps or 'config'} steps)" for a in learned) or "none")
            + "."
        )
        for sc in scenarios:
            doc.heading(f"Scenario `{sc}`")
            head = ["controller", *TABLE_METRICS]
            table = []
            for c in names:
                cells = [c]
                for m in TABLE_METRICS:
                    r = next(
                        (
                            r
                            for r in rows
                            if r["scenario"] == sc and r["controller"] == c and r["metric"] == m
                        ),
                        None,
                    )
                    if r is None or not np.isfinite(r["mean"]):
                        cells.append("–")
                    else:
                        cells.append(f"{r['mean']:.4g} [{r['ci_low']:.3g}, {r['ci_high']:.3g}]")
                table.append(cells)
            doc.table(head, table)
            hist = [h for h in histories if h["scenario"] == sc]
            f1 = f"history_{sc}.png"
            plot_benchmark_histories(hist, folder / f1, f"{sc}: seed {seed}, every controller")
            doc.figure(f1, f"Tip deflection, tip twist and control moment, {sc}, seed {seed}")
            f2 = f"metrics_{sc}.png"
            plot_benchmark_bars(rows, sc, names, PLOT_METRICS, folder / f2)
            doc.figure(f2, f"Metrics with 95 % CIs, {sc}")
        doc.heading("Reproduce")
        doc.paragraph(
            f"`wing-env benchmark --name {name}{' --quick' if quick else ''}` "
            f"(backend {backend}); resolved scenarios, wing and package versions are in "
            "`results.json`."
        )
        atomic_write_text(folder / "results.json", json.dumps(results, indent=2, default=float))
        return doc

    return write_report_folder(target, build)
