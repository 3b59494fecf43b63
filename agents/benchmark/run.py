"""The gust-alleviation benchmark run: controllers x scenarios x episodes x training runs -> report.

``reports/<name>/`` gets ``report.md``, a self-contained ``report.html``, PNG plots and
``results.json``, written atomically. ``results.json`` holds

- ``episodes``: one record per (scenario, controller, train_seed, episode_seed) with the
  metrics of :mod:`agents.evaluate` (``train_seed`` is null for model-based controllers);
- ``results``: long-format rows {scenario, controller, metric, mean, ci_low, ci_high, n};
- ``statistics``: per scenario, the clairvoyant failures (count, share), IQM of efficacy,
  P(X > lqr) and P(X > mpc), paired differences, performance profiles (:mod:`agents.stats`);
- ``learning_curves``: eval return vs steps of every training run (its ``eval/evaluations.npz``);
- ``metadata``: package version, sha256 of the resolved scenario / wing / agent configs, the
  seed ranges and the seeds drawn, the training runs and whether any was resumed.

The evaluated episodes are cached beside the report, in ``<out_root>/<name>.episodes/``
(:func:`episode_cache_folder`), a wing-env folder of kind ``episode-cache`` whose manifest lists
each cache file before it is written; a benchmark holds its lock while it runs, so two
benchmarks of one name cannot mix their files. Every output is checked before any work.

Seeds come from the disjoint ranges of :mod:`agents.seeds` and are checked before anything
runs. The pieces are in their own modules: presets and targets
(:mod:`agents.benchmark.presets`), the training and evaluation tasks
(:mod:`agents.benchmark.tasks`), provenance (:mod:`agents.benchmark.provenance`), statistics
(:mod:`agents.benchmark.summary`), the report, a pure function of ``results.json``
(:mod:`agents.benchmark.report`, so ``wing-env report-docs`` regenerates the results section
of ``docs/benchmark.md`` from a committed file) and its figures
(:mod:`agents.benchmark.figures`). This module runs them in order (:func:`run_benchmark`).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents import registry, seeds
from agents.benchmark.presets import FULL, PRESETS, QUICK
from agents.benchmark.provenance import config_hash, file_sha256, learning_curve, versions
from agents.benchmark.report import AGGREGATE_FIGURE, render_report
from agents.benchmark.summary import rl_targets, summarize
from agents.benchmark.tasks import (
    CachedChunk,
    TrainTask,
    publish_policy,
    run_cached_chunk,
    run_complete,
    run_train_task,
)
from agents.evaluate import HISTORY_KEYS, EpisodeChunk, aggregate
from agents.executor import LocalExecutor, make_executor
from wing_env.config_core import ConfigError

__all__ = ["REPORT_FIGURES", "episode_cache_folder", "report_files", "run_benchmark"]

log = logging.getLogger(__name__)


def _scenario_config(name: str, env_id: str):
    from agents.envs import scenario_set_of
    from wing_env.envs.scenario import load_scenario

    return load_scenario(name, scenario_set=scenario_set_of(env_id))


def _mach_varies(cfg) -> bool:
    m = getattr(cfg, "mach", None)
    return m is not None and float(m.high) > float(m.low)


def _eval_freq(timesteps: int | None, hp: dict[str, Any], evals: int) -> int | None:
    """About ``evals`` callback evaluations per training run (None: the trainer's default).

    An on-policy run collects at least one full rollout (n_steps x n_envs) even when asked
    for fewer steps, so the frequency is a share of the larger of the two.
    """
    if timesteps is None:
        return None
    rollout = int(hp.get("n_steps", 0)) * int(hp["n_envs"])
    return max(1, max(int(timesteps), rollout) // evals)


def _resolve(requested, preset, available, what: str) -> tuple[list[str], list[str]]:
    """Requested names must all be available; preset names that are not are reported."""
    if requested is not None:
        missing = [n for n in requested if not available(n)]
        if missing:
            raise ValueError(f"{what} = {', '.join(missing)}: not available in this build")
        return list(requested), []
    return [n for n in preset if available(n)], [n for n in preset if not available(n)]


def run_benchmark(
    name: str = "benchmark",
    *,
    quick: bool = False,
    scenarios: tuple[str, ...] | None = None,
    episodes: int | None = None,
    controllers: tuple[str, ...] | None = None,
    timesteps: int | None = None,
    train_seeds: int | None = None,
    seed: int = 0,
    backend: str = "local",
    workers: int | None = None,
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
        The :data:`QUICK` preset (a small run of about two minutes on 2 cores) instead of
        :data:`FULL`.
    scenarios, episodes, controllers, timesteps, train_seeds : optional
        Overrides of the preset. Requested controllers / scenarios must exist; preset ones
        missing from this build are skipped and listed in the report. Open loop and the
        clairvoyant always run; ``lqr-fixed`` runs only where the Mach number varies.
    seed : int
        Offset of every seed: episode i is ``EPISODE_SEEDS.start + seed + i``, training run j
        ``TRAIN_SEED_STRIDE * j + seed`` (:mod:`agents.seeds`).
    backend, workers : str, int
        Executor (``local`` processes or ``ray``) and its size (default: the preset's;
        ``--name standard`` uses one process per core, the others one).
    out_root : str or Path
        Parent of the report folder.
    runs_root : str or Path, optional
        Where training runs go (default ``runs/<name>``); existing wing-env runs are
        resumed/reused.
    overwrite : bool
        Allow writing the report into a user's existing non-empty folder (files are added,
        never replaced; see :mod:`wing_env.report.io`).

    Every output (the report folder, its figures and published policies, each training run
    folder, the episode cache :func:`episode_cache_folder`) is checked before any work starts:
    a wing-env folder of another kind is refused whatever ``overwrite`` says, and a user's file
    with one of the report's names is a clash. ``name`` must be one plain path component.
    """
    command = _command_line(
        name,
        quick,
        scenarios=scenarios,
        controllers=controllers,
        episodes=episodes,
        timesteps=timesteps,
        train_seeds=train_seeds,
        seed=seed or None,
        backend=None if backend == "local" else backend,
        workers=workers,
    )
    from wing_env.report.io import check_distinct_outputs, check_name, prepare_output_folder

    check_name(name, "--name")
    target = prepare_output_folder(
        Path(out_root) / name, overwrite=overwrite, option="--name", kind="report"
    )
    preset = QUICK if quick else PRESETS.get(name, FULL)
    plan = _plan(preset, scenarios, controllers, episodes, train_seeds, timesteps, seed)
    runs_root = Path(runs_root or Path("runs") / name)
    train_tasks = _train_tasks(plan, runs_root, quick, target)
    check_distinct_outputs({"--name": target.path, "runs folder": runs_root})
    with _episode_cache(episode_cache_folder(out_root, name), plan) as cache:
        if workers is None:
            workers = preset.get("workers", 1)
        executor = make_executor(backend, workers) if backend != "local" else LocalExecutor(workers)
        runs, complete, restarted = _train(executor, train_tasks)
        eps = _evaluate(executor, plan, runs, cache)
        histories = _take_histories(eps)
        results = _results(
            plan,
            train_tasks,
            complete,
            restarted,
            eps,
            name=name,
            command=command,
            quick=quick,
            backend=backend,
        )
        report = _write_report(target, results, histories, command, name)
        for t in train_tasks:  # the evaluated policies, beside results.json
            publish_policy(
                runs[(t.algo, t.scenario, t.seed)], target.path / "policies" / Path(t.out).name
            )
    return report


#: Figure kinds of :func:`agents.benchmark.report.render_report` (``<kind>_<scenario>.png``).
REPORT_FIGURES = ("paired", "profile", "learning", "metrics", "history")


def report_files(scenarios: Sequence[str]) -> list[str]:
    """The names a benchmark report may write into its folder (checked before any work)."""
    figs = [f"{kind}_{sc}.png" for sc in scenarios for kind in REPORT_FIGURES]
    return ["report.md", "report.html", "results.json", AGGREGATE_FIGURE, *figs]


def episode_cache_folder(out_root: str | Path, name: str) -> Path:
    """Where a benchmark keeps its evaluated episodes: ``<out_root>/<name>.episodes/``.

    A wing-env folder of kind ``episode-cache`` (manifest, lock): a killed benchmark reruns
    only the chunks it had not finished. Beside the report, so ``--out`` decides where it goes.
    """
    return Path(out_root) / f"{name}.episodes"


def _cache_name(scenario: str, controller: str, train_seed: int | None) -> str:
    tag = "model-based" if train_seed is None else f"seed{train_seed}"
    return f"{scenario}-{controller}-{tag}.json"


@contextlib.contextmanager
def _episode_cache(path: Path, plan: _Plan) -> Iterator[Path]:
    """Check and create the episode cache, hold its lock, list its files; yields the folder.

    A symlink, a user's folder, a wing-env folder of another kind or a user's file with a cache
    file's name is a one-line error before any work. One benchmark of a name runs at a time
    (the lock). A cache folder this call created and left empty (the benchmark failed before
    evaluating) is removed again.
    """
    from wing_env.report.io import folder_lock, own_files, prepare_owned_folder

    names = [
        _cache_name(sc, c, ts)
        for sc in plan.scenarios
        for c in plan.per_scenario[sc]
        for ts in plan.seeds_of(c)
    ]
    created = not os.path.lexists(path)
    cache = prepare_owned_folder(path, names, "episode-cache", "episode cache")
    try:
        with folder_lock(cache.path, cache.option, cache.shown):
            own_files(cache, names)  # re-checked under the lock
            yield cache.path
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                os.rmdir(cache.path)  # only if empty: no cached episode is removed
        raise


def _command_line(name: str, quick: bool, **flags: Any) -> str:
    """The ``wing-env benchmark`` command that gives these settings (None: not given)."""
    words = ["wing-env benchmark", *(["--quick"] if quick else []), f"--name {name}"]
    words += [
        f"--{flag.replace('_', '-')} {','.join(v) if isinstance(v, tuple) else v}"
        for flag, v in flags.items()
        if v is not None
    ]
    return " ".join(words)


@dataclass(frozen=True)
class _Plan:
    """What a benchmark runs, resolved from its preset and overrides (checked)."""

    preset: dict[str, Any]
    scenarios: list[str]
    missing_scenarios: list[str]
    missing_controllers: list[str]
    per_scenario: dict[str, list[str]]
    learned: list[str]
    hps: dict[str, dict[str, Any]]
    episodes: int
    timesteps: int | None
    seed: int
    episode_seeds: list[int]
    train_seeds: list[int]
    configs: dict[str, Any]
    env_id: str
    seeds_per_algo: dict[str, int]  # training seeds of each learned controller (a prefix)

    def seeds_of(self, controller: str) -> list[int | None]:
        """The training seeds of a controller's runs ([None]: a model-based controller)."""
        if not registry.get(controller).learned:
            return [None]
        return self.train_seeds[: self.seeds_per_algo.get(controller, len(self.train_seeds))]


def _plan(preset, scenarios, controllers, episodes, train_seeds, timesteps, seed) -> _Plan:
    """Resolve the preset and the overrides; every seed checked against its range."""
    from agents.envs import scenario_set_of
    from agents.learned.hyperparams import load_hyperparameters
    from wing_env.envs.scenario import scenario_names

    env_id = preset.get("env_id", registry.ENV_ID)  # STANDARD_V1: v1, as results/standard-v1/ ran
    shipped = set(scenario_names(scenario_set_of(env_id)))
    scenarios, missing_sc = _resolve(
        scenarios, preset["scenarios"], shipped.__contains__, "scenario"
    )
    if controllers is not None:
        for c in controllers:
            registry.get(c)
    ctrl, missing_c = _resolve(
        controllers, preset["controllers"], registry.is_available, "controller"
    )
    names = list(dict.fromkeys(["openloop", *ctrl, "clairvoyant"]))
    episodes = int(preset["episodes"] if episodes is None else episodes)
    n_train = int(preset["train_seeds"] if train_seeds is None else train_seeds)
    # the standard run: more seeds for PPO (a run costs a minute); --train-seeds sets them all
    per_algo = dict(preset.get("train_seeds_per_algo", {})) if train_seeds is None else {}
    if episodes < 1:
        raise ConfigError(f"episodes = {episodes}: must be >= 1")
    if n_train < 1:
        raise ConfigError(f"train_seeds = {n_train}: must be >= 1")
    if not 0 <= seed < seeds.TRAIN_SEED_STRIDE:
        raise ConfigError(f"seed = {seed}: must be in [0, {seeds.TRAIN_SEED_STRIDE})")
    if timesteps is None:
        timesteps = preset["timesteps"]
    cfgs = {sc: _scenario_config(sc, env_id) for sc in scenarios}
    per_sc = {
        sc: [
            c
            for c in names
            if (not registry.get(c).mach_varying_only or _mach_varies(cfgs[sc]))
            and sc in _scenarios_of(preset, c, scenarios)
        ]
        for sc in scenarios
    }
    learned = [c for c in names if registry.get(c).learned]
    hps = {a: load_hyperparameters(a, env_id=env_id) for a in learned}
    if preset["n_envs"]:
        for hp in hps.values():
            hp["n_envs"] = preset["n_envs"]
    ep_seeds = [seeds.EPISODE_SEEDS.start + seed + i for i in range(episodes)]
    per_algo = {a: int(per_algo.get(a, n_train)) for a in learned}
    n_most = max([n_train, *per_algo.values()])
    tr_seeds = [seeds.TRAIN_SEED_STRIDE * j + seed for j in range(n_most)]
    _check_seeds(learned, hps, ep_seeds, tr_seeds)
    return _Plan(
        preset,
        scenarios,
        missing_sc,
        missing_c,
        per_sc,
        learned,
        hps,
        episodes,
        timesteps,
        seed,
        ep_seeds,
        tr_seeds,
        cfgs,
        env_id,
        per_algo,
    )


def _scenarios_of(preset: dict[str, Any], controller: str, scenarios: list[str]) -> list[str]:
    """The scenarios a controller runs on: a learned one only where the preset trains it.

    ``learned_scenarios`` (QUICK: PPO on ``gust`` only) limits every learned controller,
    ``controller_scenarios`` one by name (the residual ``ppo+lqg`` on the actuator-limited
    scenarios it is for).
    """
    if not registry.get(controller).learned:
        return scenarios
    only = preset.get("controller_scenarios", {}).get(controller)
    only = only or preset.get("learned_scenarios") or scenarios
    return [sc for sc in scenarios if sc in only]


def _check_seeds(learned, hps, ep_seeds, tr_seeds) -> None:
    """Every seed in its own range; at most one stride of sub-envs per training run."""
    env_seeds = [s + i for s in tr_seeds for a in learned for i in range(hps[a]["n_envs"])]
    seeds.check_seeds(
        {
            seeds.TRAIN_SEEDS.name: env_seeds,
            seeds.EVAL_CALLBACK_SEEDS.name: [seeds.EVAL_SEED],
            seeds.EPISODE_SEEDS.name: ep_seeds,
        }
    )
    for a in learned:
        if hps[a]["n_envs"] > seeds.TRAIN_SEED_STRIDE:
            raise ValueError(f"n_envs = {hps[a]['n_envs']}: must be <= {seeds.TRAIN_SEED_STRIDE}")


def _train_tasks(plan: _Plan, runs_root: Path, quick: bool, target) -> list[TrainTask]:
    """One training task per (algorithm, scenario, training seed); their folders checked.

    Also checked here, before any work: each published copy's folder in the report ``target``
    (``policies/<run>``, kind ``policy``) and that no user's file in ``target`` has one of the
    report's names (``--overwrite`` adds files, never replaces a user's).
    """
    from agents.learned.run_folder import prepare_run_folder
    from wing_env.report.io import check_no_clash, prepare_output_folder

    preset, hps = plan.preset, plan.hps
    # to a plateau: the cap is cap_factor[algo] x the config's budget (the run may stop earlier)
    factor = preset.get("cap_factor", {}) if plan.timesteps is None else {}
    budget = {
        a: int(
            hps[a]["n_timesteps"] * int(factor.get(a, 1))
            if plan.timesteps is None
            else plan.timesteps
        )
        for a in plan.learned
    }
    tasks = [
        TrainTask(
            algo,
            sc,
            ts,
            budget[algo],
            str(runs_root / f"{algo}-{sc}-seed{ts}"),
            preset["eval_episodes"],
            _eval_freq(budget[algo], hps[algo], 2 if quick else preset.get("evaluations", 5)),
            preset["n_envs"],
            plan.env_id,
            preset.get("plateau_fraction"),
        )
        for algo in plan.learned
        for sc in plan.scenarios
        if algo in plan.per_scenario[sc]
        for ts in plan.seeds_of(algo)
    ]
    for t in tasks:
        prepare_run_folder(t.out, option="runs folder")
        prepare_output_folder(  # the published copy, beside results.json
            target.path / "policies" / Path(t.out).name, option="policy folder", kind="policy"
        )
    check_no_clash(target, report_files(plan.scenarios))
    return tasks


def _train(executor, tasks: list[TrainTask]):
    """Train (or reuse) every policy: (policy folder per run, finished before, retrained)."""
    complete = {t.out: run_complete(Path(t.out), t.timesteps) for t in tasks}
    restarted = {t.out: not complete[t.out] and Path(t.out).exists() for t in tasks}
    log.info("training %d policies (%d already done)", len(tasks), sum(complete.values()))
    policies = executor.map(
        run_train_task,
        tasks,
        progress="training" if tasks else None,
        weights=[
            0.0
            if complete[t.out]
            else t.timesteps * registry.algo_spec(t.algo).train_cost_s_per_step
            for t in tasks
        ],
    )
    runs = {(t.algo, t.scenario, t.seed): p for t, p in zip(tasks, policies)}
    return runs, complete, restarted


def _evaluate(executor, plan: _Plan, runs, cache_dir: Path) -> list[dict[str, Any]]:
    """Every controller's episodes on every scenario (cached per chunk), in task order."""
    version = versions()["wing-env"]
    ep_seeds = plan.episode_seeds

    def chunk(sc: str, c: str, ts: int | None, keep: bool) -> CachedChunk:
        model = runs[(c, sc, ts)] if ts is not None else None
        ident = {
            "scenario": config_hash(plan.configs[sc].model_dump(mode="json")),
            "controller": c,
            "seeds": ep_seeds,
            "keep": keep,
            "version": version,
            "policy": file_sha256(Path(model) / "policy.npz") if model else None,
        }
        return CachedChunk(
            EpisodeChunk(
                sc,
                c,
                tuple(ep_seeds),
                model,
                ts,
                env_kwargs=(("env_id", plan.env_id),),
                keep_first_history=keep,
            ),
            str(cache_dir / _cache_name(sc, c, ts)),
            config_hash(ident),
        )

    # the first episode of each controller (first training run) keeps its time histories
    chunks = [
        chunk(sc, c, ts, keep=j == 0)
        for sc in plan.scenarios
        for c in plan.per_scenario[sc]
        for j, ts in enumerate(plan.seeds_of(c))
    ]
    log.info("evaluating %d episodes", len(chunks) * len(ep_seeds))
    parts = executor.map(
        run_cached_chunk,
        chunks,
        progress="evaluation",
        weights=[registry.get(c.chunk.controller).eval_cost for c in chunks],
    )
    return [e for part in parts for e in part]


def _take_histories(eps: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Remove the kept time histories from the records (they are not in results.json)."""
    histories = []
    for e in eps:
        if "time" in e:
            histories.append({k: e[k] for k in ("scenario", "controller", "episode_seed")})
            histories[-1].update({k: e.pop(k) for k in HISTORY_KEYS})
    return histories


def _results(plan: _Plan, train_tasks, complete, restarted, eps, **run: Any) -> dict[str, Any]:
    """The content of ``results.json`` (adds the paired metrics to ``eps`` in place)."""
    rows = aggregate(eps)
    statistics = summarize(
        eps, plan.per_scenario, n_resamples=plan.preset["resamples"], seed=plan.seed
    )
    curves = []
    for t in train_tasks:
        lc = learning_curve(Path(t.out))
        if lc is not None:
            curves.append(
                {"scenario": t.scenario, "controller": t.algo, "train_seed": t.seed, **lc}
            )
    from wing_env.config import WingConfig

    wing = WingConfig().model_dump(mode="json")
    scen_json = {sc: plan.configs[sc].model_dump(mode="json") for sc in plan.scenarios}
    metadata = _metadata(plan, train_tasks, complete, restarted, wing, scen_json)
    return {
        "name": run["name"],
        "command": run["command"],
        "quick": run["quick"],
        "seed": plan.seed,
        "episodes_per_scenario": plan.episodes,
        "training_timesteps": plan.timesteps,
        "backend": run["backend"],
        "metadata": metadata,
        "scenarios": scen_json,
        "wing": wing,
        "agents": {a: {k: repr(v) for k, v in plan.hps[a].items()} for a in plan.learned},
        "packages": versions(),
        "statistics": statistics,
        "targets": rl_targets(statistics),
        "learning_curves": curves,
        "results": rows,
        "episodes": eps,
    }


def _metadata(plan: _Plan, train_tasks, complete, restarted, wing, scen_json) -> dict[str, Any]:
    """Provenance: versions, config hashes, seed ranges and seeds, the training runs."""
    return {
        "package_version": versions()["wing-env"],
        "env_id": plan.env_id,
        "config_sha256": {
            "scenarios": {sc: config_hash(v) for sc, v in scen_json.items()},
            "wing": config_hash(wing),
            "agents": {a: config_hash(plan.hps[a]) for a in plan.learned},
        },
        "seed_ranges": {
            r.name: [r.start, r.stop]
            for r in (seeds.TRAIN_SEEDS, seeds.EVAL_CALLBACK_SEEDS, seeds.EPISODE_SEEDS)
        },
        "seeds": {
            "episodes": plan.episode_seeds,
            "training": plan.train_seeds,
            # only where the algorithms differ: earlier results keep their records
            **(
                {"training_per_algo": plan.seeds_per_algo}
                if len(set(plan.seeds_per_algo.values())) > 1
                else {}
            ),
            "evaluation_callback": seeds.EVAL_SEED,
        },
        "training_runs": [
            {
                "algo": t.algo,
                "scenario": t.scenario,
                "train_seed": t.seed,
                "timesteps": t.timesteps,
                "folder": Path(t.out).name,
                "policy": f"policies/{Path(t.out).name}",
                "reused": complete[t.out],
                "retrained_after_interruption": restarted[t.out],
                "resumed": complete[t.out] or restarted[t.out],
                **_convergence(t),
            }
            for t in train_tasks
        ],
        "any_training_resumed": any(complete.values()) or any(restarted.values()),
        "controllers": {sc: plan.per_scenario[sc] for sc in plan.scenarios},
        "unavailable_controllers": plan.missing_controllers,
        "unavailable_scenarios": plan.missing_scenarios,
    }


def _convergence(task) -> dict[str, Any]:
    """``{"convergence": ...}``: how a run to a plateau ended (its ``convergence.json``)."""
    if task.plateau_fraction is None:
        return {}  # a fixed budget: the records of such runs stay as they were
    from agents.learned.plateau import read_convergence

    return {"convergence": read_convergence(Path(task.out))}


def _write_report(target, results, histories, command: str, name: str) -> Path:
    """``report.md``, ``report.html``, the figures and ``results.json``, atomically."""
    from wing_env.report.document import write_report_folder
    from wing_env.report.io import atomic_write_text

    def build(folder: Path):
        doc = render_report(results, folder, histories=histories)
        doc.heading("Reproduce")
        doc.paragraph(
            f"`{command}`; the docs section: `wing-env report-docs reports/{name}/results.json`."
        )
        atomic_write_text(
            folder / "results.json", json.dumps(results, indent=1, default=float) + "\n"
        )
        return doc

    return write_report_folder(target, build)
