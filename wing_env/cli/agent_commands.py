"""``wing-env`` commands of the controllers: train, export-policy, evaluate, benchmark, docs.

Each command is a handler ``cmd_<name>(args) -> exit status`` beside ``add_<name>(sub)``, which
adds its parser; :data:`COMMANDS` lists the ``add_*`` functions in the order of ``--help``.
The controller packages (``agents``) are imported when a parser or a command needs them.
"""

from __future__ import annotations

import argparse
import os

from wing_env.cli.options import (
    MAX_SEED,
    SEED,
    Subparsers,
    UserError,
    add_overwrite_option,
    add_trust_option,
    check_model,
    check_scenarios,
    name_list,
    number,
    output_folder,
    print_json,
    report_name,
    workers,
)


def cmd_train(args: argparse.Namespace) -> int:
    """Train (or resume) an SB3 policy."""
    from agents.learned.hyperparams import load_hyperparameters
    from agents.learned.run_folder import prepare_run_folder
    from agents.learned.train import train

    check_scenarios([args.scenario])
    hp = load_hyperparameters(args.algo, args.agent_config)  # a ConfigError before any folder
    out = args.out or f"runs/{args.algo}-{args.scenario}"
    prepare_run_folder(out, option="--out", trust_pickle=args.trust_pickle)
    plateau = _plateau(args, int(args.timesteps or hp["n_timesteps"]))
    path = train(
        args.algo,
        args.scenario,
        args.seed,
        args.timesteps,
        out,
        config=args.agent_config,
        n_envs=args.n_envs,
        checkpoint_freq=args.checkpoint_freq,
        progress_bar=not args.no_progress,
        trust_pickle=args.trust_pickle,
        restart=args.restart,
        eval_episodes=TRAIN_EVAL_EPISODES,
        plateau=plateau,
    )
    print(f"model written to {path}/model.zip")
    return 0


#: Episodes of each callback evaluation of ``wing-env train`` (and of its plateau's gap).
TRAIN_EVAL_EPISODES = 5


def _plateau(args: argparse.Namespace, cap: int):
    """``--until-plateau F``: the plateau criterion of a run of ``cap`` env steps (or None)."""
    if args.until_plateau is None:
        if args.min_timesteps is not None:
            raise UserError("--min-timesteps: only with --until-plateau")
        return None
    from agents.evaluate import plateau_for

    return plateau_for(
        args.scenario,
        args.until_plateau,
        cap,
        TRAIN_EVAL_EPISODES,
        min_timesteps=args.min_timesteps,
    )


def add_train(sub: Subparsers) -> None:
    """Add ``wing-env train`` and its options to ``sub``."""
    from agents.registry import ALGOS

    p = sub.add_parser("train", help="train an SB3 policy (PPO, SAC, TD3) on a scenario")
    p.add_argument("--algo", choices=list(ALGOS), default="ppo", help="algorithm")
    p.add_argument(
        "--scenario",
        default="gust",
        help="env scenario (of wing_env.ENV_ID, v2: configs/scenarios/v2)",
    )
    p.add_argument("--seed", type=SEED, default=0, help=f"training seed (0 to {MAX_SEED})")
    p.add_argument(
        "--timesteps",
        type=number("int", 1, 10**12),
        help="total env steps (default: the agent config)",
    )
    p.add_argument(
        "--out",
        type=output_folder,
        help="run folder (default runs/<algo>-<scenario>); resumed if present with the same "
        "settings (see --restart)",
    )
    p.add_argument("--agent-config", metavar="FILE", help="rl-zoo3 style hyperparameter YAML")
    p.add_argument(
        "--n-envs",
        type=number("int", 1, 1024),
        help="parallel envs (default: the agent config)",
    )
    p.add_argument(
        "--checkpoint-freq",
        type=number("int", 1, 10**12),
        help="env steps between checkpoints",
    )
    p.add_argument(
        "--until-plateau",
        type=number("float", 0, 1, lo_open=True, hi_open=True),
        metavar="F",
        help="stop before --timesteps (the cap) once the last quarter of training improved the "
        "best evaluation return by less than F of the open-loop -> LQR gap (e.g. 0.02); "
        "written to convergence.json",
    )
    p.add_argument(
        "--min-timesteps",
        type=number("int", 1, 10**12),
        help="with --until-plateau: no stop before this many env steps (default a quarter of "
        "the cap)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--restart",
        action="store_true",
        help="start afresh in --out (removes only the files wing-env wrote there) instead of "
        "resuming; needed when the settings differ from the recorded run",
    )
    add_trust_option(p)
    p.set_defaults(func=cmd_train)


def cmd_export_policy(args: argparse.Namespace) -> int:
    """Export a training run's policy as plain arrays + JSON (loads without unpickling)."""
    from agents.learned.export import export_policy
    from wing_env.report.io import OutputError, prepare_output_folder

    check_run_folder_model(args.model)
    # before loading anything; export-policy has no --overwrite to suggest
    prepare_output_folder(args.out, option="--out", kind="policy", offers_overwrite=False)
    try:
        path = export_policy(args.model, args.out, algo=args.algo, trust_pickle=args.trust_pickle)
    except OutputError as exc:
        raise OutputError(str(exc).replace("dest_folder = ", "--out = ", 1)) from None
    print(f"policy written to {path}/policy.npz and {path}/policy.json")
    return 0


def check_run_folder_model(model: str) -> None:
    """``export-policy --model``: a run folder (model.zip and run.json), nothing else.

    ``evaluate`` takes a bare model ``.zip`` or an exported policy too; exporting either once
    said ``algo = None`` or asked for a ``scenario`` the command has no option for.
    """
    from pathlib import Path

    from wing_env.config_core import short_repr

    path = Path(model)
    if not (path.is_dir() and (path / "model.zip").is_file() and (path / "run.json").is_file()):
        raise UserError(
            f"--model = {short_repr(model)}: expected a trained run folder with model.zip and "
            "run.json (wing-env train --out); export-policy exports a run folder, not a model "
            ".zip file or an exported policy"
        )


def add_export_policy(sub: Subparsers) -> None:
    """Add ``wing-env export-policy`` and its options to ``sub``."""
    from agents.registry import ALGOS

    p = sub.add_parser(
        "export-policy",
        help="write a trained run's policy as policy.npz + policy.json (for committing)",
    )
    p.add_argument("--model", required=True, help="trained run folder (wing-env train --out)")
    p.add_argument("--out", required=True, type=output_folder, help="policy folder to write")
    p.add_argument(
        "--algo", choices=list(ALGOS), help="algorithm (default: the run's run.json; must agree)"
    )
    add_trust_option(p)
    p.set_defaults(func=cmd_export_policy)


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate controllers on seeded episodes of a scenario."""
    from agents.evaluate import evaluate
    from agents.executor import make_executor
    from agents.registry import CONTROLLERS, LEARNED

    names = name_list(args.controller, "--controller", CONTROLLERS)
    models = {n: args.model for n in names if n in LEARNED}
    if models and args.model is None:
        raise UserError(
            f"--controller = {','.join(models)}: a learned controller needs --model "
            "(a trained run folder)"
        )
    if models:
        check_model(args.model)
    if args.seed + args.episodes > MAX_SEED:
        raise UserError(f"--seed + --episodes = {args.seed + args.episodes}: allowed <= {MAX_SEED}")
    env_id = None
    if models:
        from agents.learned.load import model_env_id

        env_id = model_env_id(args.model)  # a trained policy runs on the env id it recorded
    check_scenarios([args.scenario], env_id)
    if models:
        from agents.envs import make_env
        from agents.registry import make_controller

        env = make_env(args.scenario, env_id)  # check the model files once, before any episode
        try:
            for algo in models:
                make_controller(
                    algo,
                    env,
                    args.model,
                    trust_pickle=args.trust_pickle,
                    scenario=args.scenario,
                    allow_other_scenario=args.allow_other_scenario,
                )
        finally:
            env.close()
    res = evaluate(
        names,
        args.scenario,
        args.episodes,
        args.seed,
        models=models,
        executor=make_executor(args.backend, args.workers),
        trust_pickle=args.trust_pickle,
        allow_other_scenario=args.allow_other_scenario,
    )
    if args.json:
        print_json(res)
        return 0
    keys = ("return", "peak_tip_deflection_m", "reduction_peak_tip_deflection_pct", "efficacy")
    print(f"{'controller':12s} " + " ".join(f"{k:>36s}" for k in keys))
    by = {(r["controller"], r["metric"]): r for r in res["results"]}
    for c in dict.fromkeys(r["controller"] for r in res["results"]):
        cells = []
        for k in keys:
            r = by[(c, k)]
            cells.append(f"{r['mean']:>12.4g} [{r['ci_low']:>9.3g},{r['ci_high']:>9.3g}]")
        print(f"{c:12s} " + " ".join(cells))
    return 0


def add_evaluate(sub: Subparsers) -> None:
    """Add ``wing-env evaluate`` and its options to ``sub``."""
    from agents.registry import CONTROLLERS

    p = sub.add_parser("evaluate", help="evaluate controllers on seeded episodes")
    p.add_argument(
        "--controller",
        default="lqr",
        help="comma-separated: " + ", ".join(CONTROLLERS),
    )
    p.add_argument("--model", help="trained run folder or exported policy folder for ppo/sac/td3")
    p.add_argument(
        "--scenario",
        default="gust",
        help="env scenario (of v2, or of the env id a --model recorded)",
    )
    p.add_argument(
        "--allow-other-scenario",
        action="store_true",
        help="evaluate a model trained on another scenario (only where the observation spaces "
        "match exactly)",
    )
    p.add_argument(
        "--episodes",
        type=number("int", 1, 100_000),
        default=10,
        help="episodes (seeds seed..seed+N-1)",
    )
    p.add_argument("--seed", type=SEED, default=0, help=f"first episode seed (0 to {MAX_SEED})")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument(
        "--workers", type=workers, default=1, help="worker processes (at most 4 per CPU)"
    )
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    add_trust_option(p)
    p.set_defaults(func=cmd_evaluate)


def quick_workers(quick: bool) -> int:
    """Default ``--workers`` of ``wing-env benchmark``: 2 for ``--quick`` (1 on a 1-CPU machine).

    Results are in task order and every task seeds its own episodes and training runs
    (one BLAS / torch thread each), so the worker count changes the wall time, not the numbers.
    """
    return min(2, os.cpu_count() or 1) if quick else 1


def cmd_benchmark(args: argparse.Namespace) -> int:
    """Controllers x scenarios x seeds -> reports/<name>/."""
    from agents.benchmark.run import run_benchmark
    from agents.registry import CONTROLLERS

    scen = tuple(s.strip() for s in (args.scenarios or "").split(",") if s.strip()) or None
    if args.scenarios is not None and scen is None:
        raise UserError(f"--scenarios = {args.scenarios!r}: expected at least one scenario")
    from agents.benchmark.presets import PRESETS

    check_scenarios(scen or (), PRESETS.get(args.name or "", {}).get("env_id"))
    ctrl = None
    if args.controllers is not None:
        ctrl = tuple(name_list(args.controllers, "--controllers", CONTROLLERS))
    path = run_benchmark(
        args.name or ("quick" if args.quick else "benchmark"),
        quick=args.quick,
        scenarios=scen,
        episodes=args.episodes,
        controllers=ctrl,
        timesteps=args.timesteps,
        train_seeds=args.train_seeds,
        seed=args.seed,
        backend=args.backend,
        workers=args.workers if args.workers is not None or not args.quick else quick_workers(True),
        out_root=args.out,
        overwrite=args.overwrite,
    )
    print(f"report written to {path}")
    return 0


def add_benchmark(sub: Subparsers) -> None:
    """Add ``wing-env benchmark`` and its options to ``sub``."""
    from agents.registry import CONTROLLERS

    p = sub.add_parser("benchmark", help="controllers x scenarios x seeds -> report")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small run: 4 episodes per scenario, PPO trained on gust from 2 seeds (~2 min)",
    )
    p.add_argument(
        "--name",
        type=report_name,
        help="report name (reports/<name>/); 'standard' selects the standard preset (v2), "
        "'standard-v1' the earlier v1 run's (results/standard-v1/)",
    )
    p.add_argument("--out", default="reports", help="parent folder of the report")
    p.add_argument(
        "--scenarios",
        help="comma-separated scenarios (default: preset; v2 set, --name standard-v1: v1)",
    )
    p.add_argument(
        "--controllers",
        help="comma-separated controllers (default: the preset's; allowed "
        + ", ".join(CONTROLLERS)
        + ")",
    )
    p.add_argument(
        "--episodes",
        type=number("int", 1, 100_000),
        help="episodes per scenario (default: preset)",
    )
    p.add_argument(
        "--timesteps",
        type=number("int", 1, 10**12),
        help="training steps per policy (default: preset)",
    )
    p.add_argument("--seed", type=SEED, default=0, help=f"first seed (0 to {MAX_SEED})")
    p.add_argument(
        "--train-seeds",
        type=number("int", 1, 1000),
        help="training runs per learned controller (default: preset)",
    )
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument(
        "--workers",
        type=workers,
        help="worker processes (default: the preset's: --quick min(2, CPU count), --name "
        "standard(-v1) one per core, otherwise 1; the numbers do not depend on it)",
    )
    add_overwrite_option(p)
    p.set_defaults(func=cmd_benchmark)


def cmd_report_docs(args: argparse.Namespace) -> int:
    """Regenerate the results section of docs/benchmark.md from a results.json."""
    from agents.benchmark.report import write_docs_results

    try:
        path = write_docs_results(args.results, args.doc, ablations=args.ablations)
    except ValueError as exc:  # an unreadable results file or ablation record: one line
        raise UserError(str(exc)) from None
    print(f"results section written to {path}")
    return 0


def add_report_docs(sub: Subparsers) -> None:
    """Add ``wing-env report-docs`` and its options to ``sub``."""
    p = sub.add_parser(
        "report-docs", help="regenerate the results section of docs/benchmark.md from results.json"
    )
    p.add_argument("results", help="a benchmark's results.json")
    p.add_argument("--doc", default="docs/benchmark.md", help="Markdown file to update")
    p.add_argument(
        "--ablations",
        nargs="*",
        default=[],
        metavar="JSON",
        help="ablation records (scripts/ablate_agent.py) rendered after the results",
    )
    p.set_defaults(func=cmd_report_docs)


#: The controller commands' ``add_*`` functions, in the order ``wing-env --help`` lists them.
COMMANDS = (add_train, add_export_policy, add_evaluate, add_benchmark, add_report_docs)
