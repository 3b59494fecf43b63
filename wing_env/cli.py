"""``wing-env`` command line: parses, calls the library, prints. No model logic here.

User errors (bad config, bad option) print one line ``wing-env: error: ...`` on stderr and exit
with status 2; ``--json`` prints machine-readable results on stdout.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Sequence
from typing import Any

from wing_env.config import ConfigError, WingConfig, load_config

__all__ = ["main"]

log = logging.getLogger("wing_env")


class UserError(Exception):
    """An error caused by the user's input: reported in one line, no traceback."""


def _config(args: argparse.Namespace) -> WingConfig:
    return load_config(args.config, args.set or [])


def _float_list(text: str, name: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{name} = {text!r}: expected comma-separated numbers") from None


def _print_json(payload: Any) -> None:
    def clean(obj: Any) -> Any:
        if isinstance(obj, float) and not math.isfinite(obj):
            return None
        if isinstance(obj, dict):
            return {k: clean(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [clean(v) for v in obj]
        return obj

    print(json.dumps(clean(payload), indent=2))


def _fmt(value: float | None, spec: str = ".4f") -> str:
    return "-" if value is None else format(value, spec)


# --------------------------------------------------------------------------- subcommands


def cmd_modes(args: argparse.Namespace) -> int:
    """Natural frequencies of the configured wing."""
    from wing_env.pipeline import build_beam

    cfg = _config(args)
    beam = build_beam(cfg)
    s = beam.section
    payload = {
        "frequencies_hz": [float(f) for f in beam.frequencies_hz],
        "model": beam.model,
        "n_shape": beam.n_shape,
        "n_modes": beam.n_modes,
        "section": {
            "a33": s.a33,
            "a37": s.a37,
            "a55": s.a55 if math.isfinite(s.a55) else None,
            "a56": s.a56,
            "a66": s.a66,
            "a77": s.a77,
            "mass_per_length": s.mass_per_length,
            "polar_inertia": s.polar_inertia,
        },
    }
    if args.json:
        _print_json(payload)
    else:
        print(f"{beam.model}, N = {beam.n_shape}, m = {beam.n_modes}")
        for k, f in enumerate(beam.frequencies_hz, 1):
            print(f"  mode {k}: {f:10.3f} Hz")
    return 0


def cmd_divergence(args: argparse.Namespace) -> int:
    """Static divergence (both roots) of the configured wing."""
    from wing_env.pipeline import static_divergence

    cfg = _config(args)
    res = static_divergence(cfg)
    payload = res.to_dict() | {
        "model": cfg.structure.model,
        "ply_angle_deg": cfg.wing.ply_angle_deg,
        "aspect_ratio": cfg.wing.aspect_ratio,
        "sweep_deg": cfg.wing.sweep_deg,
        "sweep_kinematics": cfg.aero.sweep_kinematics,
    }
    if args.json:
        _print_json(payload)
    else:
        print(f"status: {res.status}")
        print(f"divergence Mach (M_D)_n: {_fmt(res.divergence_mach)}")
        print(f"lower root:              {_fmt(res.lower_root_mach)}")
        print(f"dynamic pressure [Pa]:   {_fmt(res.divergence_dynamic_pressure_pa, '.6g')}")
    return 0


def cmd_divergence_table(args: argparse.Namespace) -> int:
    """A whole divergence table in one call (section once per ply angle, beam once per cell)."""
    from wing_env.report.tables import divergence_table

    cfg = _config(args)
    plies = _float_list(args.ply_angles, "--ply-angles")
    ars = _float_list(args.aspect_ratios, "--aspect-ratios")
    sweeps = _float_list(args.sweeps, "--sweeps")
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    rows = divergence_table(cfg, plies, ars, models, sweeps)
    if args.json:
        _print_json({"rows": rows})
    else:
        print(f"{'ply':>6} {'AR':>5} {'model':>7} {'sweep':>6} {'M_D':>8}  status")
        for r in rows:
            print(
                f"{r['ply_angle_deg']:6.1f} {r['aspect_ratio']:5.2f} {r['model']:>7} "
                f"{r['sweep_deg']:6.1f} {_fmt(r['divergence_mach']):>8}  {r['status']}"
            )
    return 0


def cmd_flutter(args: argparse.Namespace) -> int:
    """Flutter (and dynamic divergence) over a Mach or speed sweep."""
    from wing_env.pipeline import flutter, static_divergence

    cfg = _config(args)
    incompressible = cfg.aero.theory == "incompressible"
    if incompressible:
        lo, hi = args.speed_min, args.speed_max
        if not 0 < lo < hi:
            raise UserError(f"--speed-min/--speed-max = {lo}/{hi}: need 0 < min < max [m/s]")
    else:
        lo, hi = args.mach_min, args.mach_max
        floor = 1.0 if cfg.aero.theory == "piston" else 1.05
        if not floor <= lo < hi:
            raise UserError(f"--mach-min/--mach-max = {lo}/{hi}: need {floor} <= min < max")
    if not 2 <= args.points <= 20000:
        raise UserError(f"--points = {args.points}: allowed range [2, 20000]")
    res, a = flutter(cfg, lo, hi, args.points)
    if incompressible:
        v_f = res.flutter_value
        payload = {
            "flutter_mach": None if v_f is None else v_f / a,
            "flutter_speed_m_s": v_f,
            "divergence_speed_m_s": res.divergence_value,
        }
        div = static_divergence(cfg)
        payload["divergence_mach"] = div.divergence_mach
    else:
        m_f = res.flutter_value
        payload = {
            "flutter_mach": m_f,
            "flutter_speed_m_s": None if m_f is None else m_f * a,
            "divergence_mach": res.divergence_value,
        }
    payload["flutter_frequency_hz"] = res.flutter_frequency_hz
    payload["critical"] = res.critical
    payload["sweep"] = {"kind": res.kind, "min": lo, "max": hi, "points": args.points}
    if args.plot:
        from wing_env.report.plots import plot_root_locus

        plot_root_locus(res, args.plot)
    if args.json:
        _print_json(payload)
    else:
        for key in ("flutter_mach", "flutter_speed_m_s", "flutter_frequency_hz", "divergence_mach"):
            print(f"{key:24s} {_fmt(payload.get(key))}")
        print(f"{'critical':24s} {payload['critical']}")
    return 0


def cmd_response(args: argparse.Namespace) -> int:
    """Tip response to a sharp-edged gust or a sonic boom."""
    from wing_env.pipeline import event_response

    cfg = _config(args)
    res = event_response(cfg, args.event, args.duration_tau, args.dt_tau)
    series = ("tau", "w_tip_hat", "phi_tip", "theta_x_tip")
    if args.csv:
        from wing_env.report.io import write_csv

        write_csv(args.csv, {k: res[k] for k in series})
    if args.plot:
        from wing_env.report.plots import plot_response

        plot_response(res, args.plot)
    payload = {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in res.items()}
    if args.json:
        _print_json(payload)
    else:
        print(f"event: {args.event}, status: {res['status']}")
        if res["steady_state"]:
            print(
                "steady state: "
                + ", ".join(f"{k} = {v:.6g}" for k, v in res["steady_state"].items())
            )
        print("peak: " + ", ".join(f"{k} = {v:.6g}" for k, v in res["peak"].items()))
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Regenerate the paper-reproduction report."""
    from wing_env.report.reproduce import write_reproduction_report

    path = write_reproduction_report(args.out, quick=args.quick)
    print(f"report written to {path}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    """Train (or resume) an SB3 policy."""
    from agents.sb3 import train

    if args.timesteps is not None and args.timesteps < 1:
        raise UserError(f"--timesteps = {args.timesteps}: must be >= 1")
    out = args.out or f"runs/{args.algo}-{args.scenario}"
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
    )
    print(f"model written to {path}/model.zip")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate controllers on seeded episodes of a scenario."""
    from agents.evaluate import evaluate
    from agents.executor import make_executor
    from agents.registry import LEARNED

    names = [c.strip() for c in args.controller.split(",") if c.strip()]
    models = {n: args.model for n in names if n in LEARNED}
    res = evaluate(
        names,
        args.scenario,
        args.episodes,
        args.seed,
        models=models,
        executor=make_executor(args.backend, args.workers),
    )
    if args.json:
        _print_json(res)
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


def cmd_benchmark(args: argparse.Namespace) -> int:
    """Controllers x scenarios x seeds -> reports/<name>/."""
    from agents.benchmark import run_benchmark

    scen = tuple(s for s in (args.scenarios or "").split(",") if s) or None
    ctrl = tuple(c for c in (args.controllers or "").split(",") if c) or None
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
        workers=args.workers,
        out_root=args.out,
    )
    print(f"report written to {path}")
    return 0


def cmd_report_docs(args: argparse.Namespace) -> int:
    """Regenerate the results section of docs/benchmark.md from a results.json."""
    from agents.benchmark import write_docs_results

    path = write_docs_results(args.results, args.doc)
    print(f"results section written to {path}")
    return 0


def cmd_bench_speed(args: argparse.Namespace) -> int:
    """Speed of the batched env against the raw product, single envs and SyncVectorEnv."""
    from wing_env.envs import bench

    if args.num_envs < 1:
        raise UserError(f"--num-envs = {args.num_envs}: must be >= 1")
    if args.threads < 1:
        raise UserError(f"--threads = {args.threads}: must be >= 1")
    res = bench.run_speed_benchmark(num_envs=args.num_envs, threads=args.threads)
    if args.json:
        _print_json(res)
    else:
        print(bench.format_speed_report(res))
    return 0


# --------------------------------------------------------------------------- parser


def _add_config_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--config",
        metavar="FILE",
        help="wing YAML (default: the paper's wing, configs/wings/paper.yaml); SI units",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a config key, e.g. --set wing.aspect_ratio=7 (repeatable)",
    )
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from agents.registry import ALGOS, CONTROLLERS

    parser = argparse.ArgumentParser(
        prog="wing-env",
        description="Aeroelastic model of composite wings in supersonic flight (SI units).",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress to stderr")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("modes", help="natural frequencies [Hz]")
    _add_config_options(p)
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("divergence", help="static divergence normal Mach number (both roots)")
    _add_config_options(p)
    p.set_defaults(func=cmd_divergence)

    p = sub.add_parser("divergence-table", help="divergence Mach over ply angles x AR x models")
    _add_config_options(p)
    p.add_argument("--ply-angles", default="45,75", help="CAS ply angles [deg], comma-separated")
    p.add_argument("--aspect-ratios", default="5,6,7", help="aspect ratios L/b, comma-separated")
    p.add_argument("--models", default="WR+TS,WR+NTS,FW+TS", help="structural variants")
    p.add_argument("--sweeps", default="0", help="geometric sweep angles [deg], comma-separated")
    p.set_defaults(func=cmd_divergence_table)

    p = sub.add_parser("flutter", help="flutter Mach (speed), frequency and divergence")
    _add_config_options(p)
    p.add_argument("--mach-min", type=float, default=1.05, help="sweep start, normal Mach [-]")
    p.add_argument("--mach-max", type=float, default=10.0, help="sweep end, normal Mach [-]")
    p.add_argument(
        "--speed-min",
        type=float,
        default=20.0,
        help="sweep start for the incompressible theory [m/s]",
    )
    p.add_argument(
        "--speed-max",
        type=float,
        default=300.0,
        help="sweep end for the incompressible theory [m/s]",
    )
    p.add_argument("--points", type=int, default=200, help="sweep points before refinement")
    p.add_argument("--plot", metavar="FILE.png", help="write a root-locus / V-g plot")
    p.set_defaults(func=cmd_flutter)

    p = sub.add_parser("response", help="tip response to a sharp-edged gust or a sonic boom")
    _add_config_options(p)
    p.add_argument(
        "--event",
        choices=["gust", "boom"],
        required=True,
        help="gust: gust.velocity [m/s]; boom: boom.pressure_hat, tau_p, r",
    )
    p.add_argument(
        "--duration-tau", type=float, default=200.0, help="response length in tau = U_n t / b [-]"
    )
    p.add_argument("--dt-tau", type=float, default=0.05, help="sampling step in tau [-]")
    p.add_argument("--csv", metavar="FILE", help="write tau and the tip histories as CSV")
    p.add_argument("--plot", metavar="FILE.png", help="write a plot of the tip histories")
    p.set_defaults(func=cmd_response)

    p = sub.add_parser("bench-speed", help="env-steps/s of the vector env vs its ceiling")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument("--num-envs", type=int, default=4096, help="envs N of the vector env")
    p.add_argument("--threads", type=int, default=1, help="BLAS threads for every measurement")
    p.set_defaults(func=cmd_bench_speed)

    p = sub.add_parser("reproduce", help="paper-reproduction report (Markdown, HTML, plots)")
    p.add_argument("--out", default="reports/paper", help="output folder")
    p.add_argument("--quick", action="store_true", help="coarser grids (for CI)")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("train", help="train an SB3 policy (PPO, SAC, TD3) on a scenario")
    p.add_argument("--algo", choices=list(ALGOS), default="ppo", help="algorithm")
    p.add_argument("--scenario", default="gust", help="env scenario (configs/scenarios)")
    p.add_argument("--seed", type=int, default=0, help="training seed")
    p.add_argument("--timesteps", type=int, help="total env steps (default: the agent config)")
    p.add_argument("--out", help="run folder (default runs/<algo>-<scenario>); resumed if present")
    p.add_argument("--agent-config", metavar="FILE", help="rl-zoo3 style hyperparameter YAML")
    p.add_argument("--n-envs", type=int, help="parallel envs (default: the agent config)")
    p.add_argument("--checkpoint-freq", type=int, help="env steps between checkpoints")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("evaluate", help="evaluate controllers on seeded episodes")
    p.add_argument(
        "--controller",
        default="lqr",
        help="comma-separated: " + ", ".join(CONTROLLERS),
    )
    p.add_argument("--model", help="trained run folder for ppo/sac/td3")
    p.add_argument("--scenario", default="gust", help="env scenario")
    p.add_argument("--episodes", type=int, default=10, help="episodes (seeds seed..seed+N-1)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument("--workers", type=int, default=1, help="worker processes")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("benchmark", help="controllers x scenarios x seeds -> report")
    p.add_argument(
        "--quick", action="store_true", help="smoke run: 6 episodes, 2 short PPO runs (~1 min)"
    )
    p.add_argument("--name", help="report name (reports/<name>/)")
    p.add_argument("--out", default="reports", help="parent folder of the report")
    p.add_argument("--scenarios", help="comma-separated scenarios (default: preset)")
    p.add_argument(
        "--controllers",
        help="comma-separated controllers (default: the preset's; allowed "
        + ", ".join(CONTROLLERS)
        + ")",
    )
    p.add_argument("--episodes", type=int, help="episodes per scenario (default: preset)")
    p.add_argument("--timesteps", type=int, help="training steps per policy (default: preset)")
    p.add_argument(
        "--train-seeds", type=int, help="training runs per learned controller (default: preset)"
    )
    p.add_argument("--seed", type=int, default=0, help="first seed")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument("--workers", type=int, default=1, help="worker processes")
    p.set_defaults(func=cmd_benchmark)

    p = sub.add_parser(
        "report-docs", help="regenerate the results section of docs/benchmark.md from results.json"
    )
    p.add_argument("results", help="a benchmark's results.json")
    p.add_argument("--doc", default="docs/benchmark.md", help="Markdown file to update")
    p.set_defaults(func=cmd_report_docs)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wing-env`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args) or 0)
    except (ConfigError, UserError, ValueError) as exc:
        msg = " ".join(str(exc).split())
        print(f"wing-env: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wing-env: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
