"""The benchmark's independent tasks: training runs (exported afterwards) and cached chunks.

Each task runs in a worker process of an executor (:mod:`agents.executor`): a
:class:`TrainTask` trains one SB3 policy and exports it; a :class:`CachedChunk` evaluates one
controller's episodes (:func:`agents.evaluate.run_chunk`) unless its cache holds them.
:func:`publish_policy` copies an evaluated policy beside ``results.json``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.evaluate import EpisodeChunk, run_chunk
from wing_env.report.io import (
    ArtefactError,
    atomic_write_text,
    prepare_output_folder,
    read_input_bytes,
    read_json,
    write_output_folder,
)

__all__ = [
    "CachedChunk",
    "TrainTask",
    "publish_policy",
    "run_cached_chunk",
    "run_complete",
    "run_train_task",
    "task_plateau",
]


@dataclass(frozen=True)
class TrainTask:
    """Train one SB3 policy (an independent task) and export its deterministic policy.

    ``timesteps`` is the resolved budget [env steps]. The exported policy
    (:mod:`agents.learned.exported`) goes to ``<out>/policy``; the benchmark evaluates that file,
    so ``wing-env evaluate`` on the published copy reproduces the benchmark's records.
    """

    algo: str
    scenario: str
    seed: int
    timesteps: int
    out: str
    eval_episodes: int = 5
    eval_freq: int | None = None
    n_envs: int | None = None
    env_id: str | None = None
    plateau_fraction: float | None = None  # train to a plateau (agents.learned.plateau), capped
    min_timesteps: int | None = None  # no plateau stop before (default: a quarter of the cap)


def run_complete(out: Path, timesteps: int) -> bool:
    """True when a run folder holds a finished run of ``timesteps`` and its exported policy.

    Finished: its last checkpoint is at ``timesteps``, or its ``convergence.json`` says it
    stopped at its plateau at its last checkpoint. Only readable ``run.json`` and
    ``convergence.json`` count (:func:`agents.learned.run_folder.read_run_settings`); a corrupt
    one makes the run unfinished, so it is trained again.
    """
    from agents.learned.exported import is_exported_policy
    from agents.learned.plateau import read_convergence
    from agents.learned.run_folder import latest_checkpoint, read_run_settings

    try:
        settings = read_run_settings(out)
        ended = read_convergence(out) if out.is_dir() else None
    except ArtefactError:
        return False
    last = latest_checkpoint(out)
    if last is None or settings is None or settings.get("timesteps") != timesteps:
        return False
    at_plateau = ended is not None and ended["stopped"] == "plateau" and ended["steps"] == last[0]
    return (
        (out / "model.zip").is_file()
        and is_exported_policy(out / "policy")
        and (last[0] >= timesteps or at_plateau)
    )


def task_plateau(task: TrainTask):
    """The task's :class:`agents.learned.plateau.Plateau` (None: a fixed budget)."""
    if task.plateau_fraction is None:
        return None
    from agents.evaluate import plateau_for

    return plateau_for(
        task.scenario,
        task.plateau_fraction,
        task.timesteps,
        task.eval_episodes,
        min_timesteps=task.min_timesteps,
        env_id=task.env_id,
    )


def run_train_task(task: TrainTask) -> str:
    """Execute a training task in this process (one torch thread); returns the policy folder.

    A finished run is reused (after :func:`agents.learned.train.train` has checked that its recorded
    settings are this task's: another agent config is a one-line error). An unfinished one
    (a benchmark killed mid-training) is trained again from its first step rather than
    resumed from a checkpoint, so a resumed benchmark gives the same final results as an
    uninterrupted one (training is seeded and single-threaded, hence deterministic on one
    machine).
    """
    import torch

    from agents.learned.export import export_policy
    from agents.learned.train import train

    out = Path(task.out)
    done = run_complete(out, task.timesteps)
    torch.set_num_threads(1)
    # a finished run goes through train() too: it refuses one recorded with other settings
    # (a changed agent config) and otherwise only loads its final checkpoint
    train(
        task.algo,
        task.scenario,
        task.seed,
        task.timesteps,
        out,
        eval_episodes=task.eval_episodes,
        eval_freq=task.eval_freq,
        n_envs=task.n_envs,
        progress_bar=False,
        restart=not done and out.exists(),
        env_id=task.env_id,
        plateau=task_plateau(task),
    )
    if not done:
        export_policy(out, out / "policy")
    return str(out / "policy")


@dataclass(frozen=True)
class CachedChunk:
    """An episode chunk whose records are kept in a JSON file (keyed by ``key``).

    A killed benchmark does not evaluate a chunk again whose cache holds its key.
    """

    chunk: EpisodeChunk
    cache: str
    key: str


def run_cached_chunk(task: CachedChunk) -> list[dict[str, Any]]:
    """The chunk's records from its cache when the key matches, else evaluated and cached."""
    try:
        data = read_json(task.cache, "episode cache", allow_nan=True)
        if isinstance(data, dict) and data.get("key") == task.key:
            return data["records"]
    except (ArtefactError, KeyError):
        pass
    records = run_chunk(task.chunk)
    atomic_write_text(task.cache, json.dumps({"key": task.key, "records": records}, default=float))
    return records


def publish_policy(src: str | Path, dest: str | Path) -> Path:
    """Copy an exported policy folder (the bytes the benchmark evaluated) to ``dest``.

    ``dest`` follows the output rules of :mod:`wing_env.report.io` (absent, empty or an
    exported policy wing-env wrote); the copy is checked by loading it.
    """
    from agents.learned.exported import POLICY_FILES, ExportedPolicy

    src = Path(src)
    data = {  # one bounded read each: the copied bytes are the read ones
        name: read_input_bytes(src / name, "policy file", 64 << 20, follow=False)
        for name in POLICY_FILES
    }
    target = prepare_output_folder(
        dest, option="policy folder", kind="policy", offers_overwrite=False
    )

    def build(tmp: Path) -> None:
        for name, blob in data.items():
            (tmp / name).write_bytes(blob)

    folder = write_output_folder(target, build, kind="policy")
    ExportedPolicy(folder)  # the published copy loads (sha256, shapes)
    return folder
