"""``wing-env`` command line: parses, calls the library, prints. No model logic here.

User errors print one line ``wing-env: error: ...`` on stderr (naming the option or key, the
value and the allowed range) and exit with status 2: argparse's own errors, every option
checked here before any work starts (strict numbers: ``0x10``, ``1_000``, ``inf`` or ``nan`` are
not numbers; counts are integers with a range; output files must be writable regular files in
an existing folder), and :class:`~wing_env.config.ConfigError`, which the library raises for
invalid user input. Anything else escaping the library is a bug: a traceback, exit status 1.
``--json`` prints machine-readable results on stdout.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import re
import stat
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from wing_env.config import ConfigError, WingConfig, load_config
from wing_env.config_core import short_repr
from wing_env.report.io import check_output_file

__all__ = ["main"]

log = logging.getLogger("wing_env")

#: Largest seed accepted (seeds seed + i must stay below 2**32 for NumPy's legacy seeding).
MAX_SEED = 2**31 - 1


class UserError(ConfigError):
    """An error in a command-line option: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line (no usage block) with exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"wing-env: error: {' '.join(message.split())}\n")


def _config(args: argparse.Namespace) -> WingConfig:
    return load_config(args.config, args.set or [])


# --------------------------------------------------------------------------- option types

_INT_RE = re.compile(r"[-+]?[0-9]{1,30}")
_FLOAT_RE = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]{1,4})?")


def _range_text(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    def fmt(v: float) -> str:
        return str(v) if isinstance(v, int) else f"{v:g}"

    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {fmt(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {fmt(hi)}")
    return " and ".join(parts)


def _number(
    kind: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> Callable[[str], float | int]:
    """An argparse type: a strict decimal integer (``kind="int"``) or finite float in range."""
    word = "an integer" if kind == "int" else "a finite number"
    allowed = f"{word} {_range_text(lo, hi, lo_open, hi_open)}".strip()

    def parse(text: str) -> float | int:
        text = text.strip()
        rx = _INT_RE if kind == "int" else _FLOAT_RE
        value: float | int
        if not rx.fullmatch(text):
            raise argparse.ArgumentTypeError(f"{short_repr(text)}: expected {allowed}")
        value = int(text) if kind == "int" else float(text)
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{short_repr(text)}: expected {allowed}")
        low_bad = lo is not None and (value <= lo if lo_open else value < lo)
        high_bad = hi is not None and (value >= hi if hi_open else value > hi)
        if low_bad or high_bad:
            raise argparse.ArgumentTypeError(f"{short_repr(text)}: expected {allowed}")
        return value

    parse.__name__ = kind
    return parse


_SEED = _number("int", 0, MAX_SEED)
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,63}")


def _name(text: str) -> str:
    """An argparse type: a report name (one path component, 1-64 plain characters)."""
    if not _NAME_RE.fullmatch(text) or text in (".", ".."):
        raise argparse.ArgumentTypeError(
            f"{short_repr(text)}: expected 1-64 characters of A-Z a-z 0-9 . _ + - "
            "(starting with a letter or digit)"
        )
    return text


def _output_file(option: str, plot: bool = False) -> Callable[[str], Path]:
    """An argparse type: a plain output file that can be written (checked before any work).

    The path must not be a folder, a special file or a symbolic link (an existing regular file
    is replaced), its folder must exist and be writable, and a plot's suffix must be a format
    matplotlib writes.
    """

    def parse(text: str) -> Path:
        shown = short_repr(text, 120)
        if not text or "\0" in text or len(text) > 4096:
            raise argparse.ArgumentTypeError(f"{shown}: expected a file path")
        path = Path(text)
        try:  # not a folder, special file or symlink; a writable folder (probed)
            check_output_file(path, overwrite=True, option=option)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc).split(" = ", 1)[-1]) from None
        if plot and path.suffix:
            from matplotlib.backend_bases import FigureCanvasBase

            formats = sorted(FigureCanvasBase.get_supported_filetypes())
            if path.suffix[1:].lower() not in formats:
                raise argparse.ArgumentTypeError(
                    f"{shown}: unknown plot format {path.suffix!r}; allowed: {', '.join(formats)}"
                )
        return path

    parse.__name__ = "file"
    return parse


def _output_folder(text: str) -> Path:
    """An argparse type: a folder to create or reuse (its nearest existing ancestor writable)."""
    shown = short_repr(text, 120)
    if not text or "\0" in text or len(text) > 4096:
        raise argparse.ArgumentTypeError(f"{shown}: expected a folder path")
    path = Path(text)
    probe = path
    while True:
        try:
            st = probe.stat()
            break
        except FileNotFoundError:
            if probe.parent == probe:
                raise argparse.ArgumentTypeError(f"{shown}: no existing folder above it") from None
            probe = probe.parent
        except OSError as exc:
            raise argparse.ArgumentTypeError(f"{shown}: cannot use ({exc.strerror})") from None
    if not stat.S_ISDIR(st.st_mode):
        raise argparse.ArgumentTypeError(f"{shown}: {str(probe)!r} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{shown}: folder {str(probe)!r} is not writable")
    return path


def _check_model(model: str) -> None:
    """A trained run folder (with model.zip), a model .zip file or an exported policy folder."""
    path = Path(model)
    if path.is_dir() and (path / "policy.json").exists():
        return  # an exported policy: its files are checked when loaded
    target = path / "model.zip" if path.is_dir() else path
    if not target.is_file() or target.suffix != ".zip":
        raise UserError(
            f"--model = {short_repr(model)}: expected a trained run folder with model.zip "
            "(or a model .zip file, or an exported policy folder with policy.json)"
        )


def _float_list(
    text: str, name: str, lo: float | None = None, hi: float | None = None, max_len: int = 200
) -> list[float]:
    parse = _number("float", lo, hi)
    items = [v for v in text.split(",") if v.strip()]
    if not items or len(items) > max_len:
        raise UserError(
            f"{name} = {short_repr(text)}: expected 1 to {max_len} comma-separated numbers"
        )
    try:
        return [float(parse(v)) for v in items]
    except argparse.ArgumentTypeError as exc:
        raise UserError(f"{name} = {short_repr(text)}: item {exc}") from None


def _names(text: str, name: str, allowed: Sequence[str], max_len: int = 20) -> list[str]:
    items = list(dict.fromkeys(v.strip() for v in text.split(",") if v.strip()))
    bad = [v for v in items if v not in allowed]
    if not items or bad or len(items) > max_len:
        what = f"unknown {short_repr(bad[0])}" if bad else "expected at least one"
        raise UserError(f"{name} = {short_repr(text)}: {what}; allowed: {', '.join(allowed)}")
    return items


def _check_scenarios(names: Sequence[str]) -> None:
    """Load each scenario once (a ConfigError names the bad one) before any work starts."""
    from wing_env.envs.scenario import load_scenario

    for name in names:
        load_scenario(name)


def _available_memory() -> float:
    """Memory available to this process [bytes] (MemAvailable; physical memory otherwise)."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8.0 * 2**30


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


def _check_file_outputs(args: argparse.Namespace, names: Sequence[str]) -> None:
    """Probe every file output before computing (distinct, writable, nothing replaced)."""
    import os

    seen: dict[str, str] = {}
    for name in names:
        value = getattr(args, name)
        if not value:
            continue
        path = os.path.abspath(value)
        if path in seen:
            raise UserError(f"--{name} = {value}: the same file as --{seen[path]}")
        seen[path] = name
        check_output_file(value, overwrite=args.overwrite, option=f"--{name}")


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


#: Largest divergence table computed in one call (cells).
MAX_TABLE_CELLS = 2000


def cmd_divergence_table(args: argparse.Namespace) -> int:
    """A whole divergence table in one call (section once per ply angle, beam once per cell)."""
    from wing_env.report.tables import divergence_table

    cfg = _config(args)
    plies = _float_list(args.ply_angles, "--ply-angles", -180.0, 180.0)
    ars = _float_list(args.aspect_ratios, "--aspect-ratios", 0.5, 100.0)
    sweeps = _float_list(args.sweeps, "--sweeps", -75.0, 75.0)
    models = _names(args.models, "--models", ("WR+TS", "WR+NTS", "FW+TS", "FW+NTS"))
    cells = len(plies) * len(ars) * len(sweeps) * len(models)
    if cells > MAX_TABLE_CELLS:
        raise UserError(
            f"--ply-angles x --aspect-ratios x --sweeps x --models = {cells} cells: allowed "
            f"at most {MAX_TABLE_CELLS}"
        )
    rows = divergence_table(cfg, plies, ars, models, sweeps)
    if args.json:
        _print_json({"rows": rows})
    else:
        print(f"{'ply':>6} {'AR':>5} {'model':>7} {'sweep':>6} {'M_D':>8} {'lower':>8}  status")
        for r in rows:
            print(
                f"{r['ply_angle_deg']:6.1f} {r['aspect_ratio']:5.2f} {r['model']:>7} "
                f"{r['sweep_deg']:6.1f} {_fmt(r['divergence_mach']):>8} "
                f"{_fmt(r['lower_root_mach']):>8}  {r['status']}"
            )
    return 0


def cmd_flutter(args: argparse.Namespace) -> int:
    """Flutter (and dynamic divergence) over a Mach or speed sweep."""
    from wing_env.pipeline import flutter, static_divergence

    cfg = _config(args)
    incompressible = cfg.aero.theory == "incompressible"
    if incompressible:
        lo, hi = args.speed_min, args.speed_max
        if not lo < hi:
            raise UserError(f"--speed-min/--speed-max = {lo:g}/{hi:g}: need min < max [m/s]")
    else:
        lo, hi = args.mach_min, args.mach_max
        piston = cfg.aero.theory == "piston"
        if not ((lo > 1.0) if piston else (lo >= 1.05)) or not lo < hi:
            need = "1 < min < max" if piston else "1.05 <= min < max"
            raise UserError(
                f"--mach-min/--mach-max = {lo:g}/{hi:g}: need {need} "
                f"(for aero.theory = {cfg.aero.theory})"
            )
    if args.plot:
        check_output_file(args.plot, overwrite=args.overwrite, option="--plot")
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

        plot_root_locus(res, str(args.plot))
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
    _check_file_outputs(args, ("csv", "plot"))
    res = event_response(cfg, args.event, args.duration_tau, args.dt_tau)
    series = ("tau", "w_tip_hat", "phi_tip", "theta_x_tip")
    if args.csv:
        from wing_env.report.io import write_csv

        write_csv(str(args.csv), {k: res[k] for k in series})
    if args.plot:
        from wing_env.report.plots import plot_response

        plot_response(res, str(args.plot))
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
        print(
            "peak: "
            + ", ".join(f"{k} = {v:.6g}" for k, v in res["peak"].items() if type(v) is float)
        )
        print(f"window: tau = {res['window']['duration_tau']:.6g}, settled: {res['settled']}")
        if res["peak_at_window_end"]:
            print("warning: a peak sits at the window's end; a longer --duration-tau may raise it")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Regenerate the paper-reproduction report."""
    from wing_env.report.io import prepare_output_folder
    from wing_env.report.reproduce import write_reproduction_report

    target = prepare_output_folder(args.out, overwrite=args.overwrite, option="--out")
    path = write_reproduction_report(target, quick=args.quick)
    print(f"report written to {path}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    """Train (or resume) an SB3 policy."""
    from agents.hyperparams import load_hyperparameters
    from agents.sb3 import train
    from agents.sb3_artefacts import prepare_run_folder

    _check_scenarios([args.scenario])
    load_hyperparameters(args.algo, args.agent_config)  # a ConfigError before any folder
    out = args.out or f"runs/{args.algo}-{args.scenario}"
    prepare_run_folder(out, option="--out", trust_pickle=args.trust_pickle)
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
    )
    print(f"model written to {path}/model.zip")
    return 0


def cmd_export_policy(args: argparse.Namespace) -> int:
    """Export a training run's policy as plain arrays + JSON (loads without unpickling)."""
    from agents.policy_export import export_policy
    from wing_env.report.io import OutputError, prepare_output_folder

    _check_model(args.model)
    prepare_output_folder(args.out, option="--out")  # before loading anything
    try:
        path = export_policy(args.model, args.out, algo=args.algo, trust_pickle=args.trust_pickle)
    except OutputError as exc:
        raise OutputError(str(exc).replace("dest_folder = ", "--out = ", 1)) from None
    print(f"policy written to {path}/policy.npz and {path}/policy.json")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate controllers on seeded episodes of a scenario."""
    from agents.evaluate import CONTROLLERS, evaluate
    from agents.executor import make_executor
    from agents.registry import LEARNED

    names = _names(args.controller, "--controller", CONTROLLERS)
    models = {n: args.model for n in names if n in LEARNED}
    if models and args.model is None:
        raise UserError(
            f"--controller = {','.join(models)}: a learned controller needs --model "
            "(a trained run folder)"
        )
    if models:
        _check_model(args.model)
    if args.seed + args.episodes > MAX_SEED:
        raise UserError(f"--seed + --episodes = {args.seed + args.episodes}: allowed <= {MAX_SEED}")
    _check_scenarios([args.scenario])
    if models:
        from agents.evaluate import make_controller, make_env

        env = make_env(args.scenario)  # check the model files once, before any episode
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


def quick_workers(quick: bool) -> int:
    """Default ``--workers`` of ``wing-env benchmark``: 2 for ``--quick`` (1 on a 1-CPU machine).

    Results are in task order and every task seeds its own episodes and training runs
    (one BLAS / torch thread each), so the worker count changes the wall time, not the numbers.
    """
    return min(2, os.cpu_count() or 1) if quick else 1


def cmd_benchmark(args: argparse.Namespace) -> int:
    """Controllers x scenarios x seeds -> reports/<name>/."""
    from agents.benchmark import run_benchmark
    from agents.evaluate import CONTROLLERS

    scen = tuple(s.strip() for s in (args.scenarios or "").split(",") if s.strip()) or None
    if args.scenarios is not None and scen is None:
        raise UserError(f"--scenarios = {args.scenarios!r}: expected at least one scenario")
    _check_scenarios(scen or ())
    ctrl = None
    if args.controllers is not None:
        ctrl = tuple(_names(args.controllers, "--controllers", CONTROLLERS))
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


def _bench_bytes(num_envs: int, n_steps: int) -> float:
    """Upper estimate of the speed benchmark's memory [bytes] for ``num_envs`` envs.

    Per env and vector env: the two pre-drawn episode banks of up to two 8-byte input series of
    ``n_steps + 3`` samples, and 4 kB of state, outputs and bookkeeping; two vector envs are
    alive at once while one is replaced, plus the raw product's buffers (within the 4 kB).
    """
    per_env = 2 * 2 * 8 * (n_steps + 3) + 4096
    return float(2 * per_env * num_envs + 64 * 2**20)


def cmd_report_docs(args: argparse.Namespace) -> int:
    """Regenerate the results section of docs/benchmark.md from a results.json."""
    from agents.benchmark import write_docs_results

    try:
        path = write_docs_results(args.results, args.doc, ablations=args.ablations)
    except ValueError as exc:  # an unreadable results file or ablation record: one line
        raise UserError(str(exc)) from None
    print(f"results section written to {path}")
    return 0


def cmd_bench_speed(args: argparse.Namespace) -> int:
    """Speed of the batched env against the raw product, single envs and SyncVectorEnv."""
    from wing_env.envs import bench
    from wing_env.envs.scenario import load_scenario

    need = _bench_bytes(args.num_envs, load_scenario("gust").n_steps)
    avail = _available_memory()
    if need > 0.5 * avail:
        raise UserError(
            f"--num-envs = {args.num_envs}: the benchmark needs about {need:.3g} bytes "
            f"(estimate), more than half of the {avail:.3g} bytes available"
        )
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
        help=(
            "override a config key, e.g. --set wing.aspect_ratio=7 (repeatable); VALUE is one "
            "strict YAML value: 2.5 is a number, '\"2.5\"' a string"
        ),
    )
    p.add_argument("--json", action="store_true", help="print JSON on stdout")


def _add_overwrite_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing output file; write into a folder wing-env did not create "
        "(only wing-env's own files are ever replaced)",
    )


def _add_trust_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--trust-pickle",
        action="store_true",
        help="allow loading pickled files of older runs (vecnormalize*.pkl): unpickling can run "
        "arbitrary code, use only for files you trust",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from agents.registry import ALGOS, CONTROLLERS

    parser = _Parser(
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
    mach = _number("float", 1.0, 20.0)
    p.add_argument("--mach-min", type=mach, default=1.05, help="sweep start, normal Mach [-]")
    p.add_argument("--mach-max", type=mach, default=10.0, help="sweep end, normal Mach [-]")
    speed = _number("float", 0.0, 1e4, lo_open=True)
    p.add_argument(
        "--speed-min",
        type=speed,
        default=20.0,
        help="sweep start for the incompressible theory [m/s]",
    )
    p.add_argument(
        "--speed-max",
        type=speed,
        default=300.0,
        help="sweep end for the incompressible theory [m/s]",
    )
    p.add_argument(
        "--points",
        type=_number("int", 2, 20000),
        default=200,
        help="sweep points before refinement",
    )
    p.add_argument(
        "--plot",
        type=_output_file("--plot", plot=True),
        metavar="FILE.png",
        help="write a root-locus / V-g plot",
    )
    _add_overwrite_option(p)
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
        "--duration-tau",
        type=_number("float", 0.0, 1e12, lo_open=True),
        default=None,
        help="response length in tau = U_n t / b [-]; default: until settled (the last event "
        "plus 7 slowest time constants of the plant)",
    )
    p.add_argument(
        "--dt-tau",
        type=_number("float", 0.0, 10.0, lo_open=True),
        default=0.05,
        help="sampling step in tau [-]",
    )
    p.add_argument(
        "--csv",
        type=_output_file("--csv"),
        metavar="FILE",
        help="write tau and the tip histories as CSV",
    )
    p.add_argument(
        "--plot",
        type=_output_file("--plot", plot=True),
        metavar="FILE.png",
        help="write a plot of the tip histories",
    )
    _add_overwrite_option(p)
    p.set_defaults(func=cmd_response)

    p = sub.add_parser("bench-speed", help="env-steps/s of the vector env vs its ceiling")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    p.add_argument(
        "--num-envs",
        type=_number("int", 1, 2**24),
        default=4096,
        help="envs N of the vector env (a memory estimate is checked first)",
    )
    p.add_argument(
        "--threads",
        type=_number("int", 1, 1024),
        default=1,
        help="BLAS threads for every measurement",
    )
    p.set_defaults(func=cmd_bench_speed)

    p = sub.add_parser("reproduce", help="paper-reproduction report (Markdown, HTML, plots)")
    p.add_argument("--out", default="reports/paper", help="output folder")
    p.add_argument("--quick", action="store_true", help="coarser grids (for CI)")
    _add_overwrite_option(p)
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("train", help="train an SB3 policy (PPO, SAC, TD3) on a scenario")
    p.add_argument("--algo", choices=list(ALGOS), default="ppo", help="algorithm")
    p.add_argument("--scenario", default="gust", help="env scenario (configs/scenarios)")
    p.add_argument("--seed", type=_SEED, default=0, help=f"training seed (0 to {MAX_SEED})")
    p.add_argument(
        "--timesteps",
        type=_number("int", 1, 10**12),
        help="total env steps (default: the agent config)",
    )
    p.add_argument(
        "--out",
        type=_output_folder,
        help="run folder (default runs/<algo>-<scenario>); resumed if present with the same "
        "settings (see --restart)",
    )
    p.add_argument("--agent-config", metavar="FILE", help="rl-zoo3 style hyperparameter YAML")
    p.add_argument(
        "--n-envs",
        type=_number("int", 1, 1024),
        help="parallel envs (default: the agent config)",
    )
    p.add_argument(
        "--checkpoint-freq",
        type=_number("int", 1, 10**12),
        help="env steps between checkpoints",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--restart",
        action="store_true",
        help="start afresh in --out (removes only the files wing-env wrote there) instead of "
        "resuming; needed when the settings differ from the recorded run",
    )
    _add_trust_option(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser(
        "export-policy",
        help="write a trained run's policy as policy.npz + policy.json (for committing)",
    )
    p.add_argument("--model", required=True, help="trained run folder (wing-env train --out)")
    p.add_argument("--out", required=True, type=_output_folder, help="policy folder to write")
    p.add_argument(
        "--algo", choices=list(ALGOS), help="algorithm (default: the run's run.json; must agree)"
    )
    _add_trust_option(p)
    p.set_defaults(func=cmd_export_policy)

    p = sub.add_parser("evaluate", help="evaluate controllers on seeded episodes")
    p.add_argument(
        "--controller",
        default="lqr",
        help="comma-separated: " + ", ".join(CONTROLLERS),
    )
    p.add_argument("--model", help="trained run folder or exported policy folder for ppo/sac/td3")
    p.add_argument("--scenario", default="gust", help="env scenario")
    p.add_argument(
        "--allow-other-scenario",
        action="store_true",
        help="evaluate a model trained on another scenario (only where the observation spaces "
        "match exactly)",
    )
    p.add_argument(
        "--episodes",
        type=_number("int", 1, 100_000),
        default=10,
        help="episodes (seeds seed..seed+N-1)",
    )
    p.add_argument("--seed", type=_SEED, default=0, help=f"first episode seed (0 to {MAX_SEED})")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument("--workers", type=_number("int", 1, 1024), default=1, help="worker processes")
    p.add_argument("--json", action="store_true", help="print JSON on stdout")
    _add_trust_option(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("benchmark", help="controllers x scenarios x seeds -> report")
    p.add_argument(
        "--quick", action="store_true", help="smoke run: 6 episodes, 2 short PPO runs (~1 min)"
    )
    p.add_argument(
        "--name",
        type=_name,
        help="report name (reports/<name>/); 'standard' selects the standard preset",
    )
    p.add_argument("--out", default="reports", help="parent folder of the report")
    p.add_argument("--scenarios", help="comma-separated scenarios (default: preset)")
    p.add_argument(
        "--controllers",
        help="comma-separated controllers (default: the preset's; allowed "
        + ", ".join(CONTROLLERS)
        + ")",
    )
    p.add_argument(
        "--episodes",
        type=_number("int", 1, 100_000),
        help="episodes per scenario (default: preset)",
    )
    p.add_argument(
        "--timesteps",
        type=_number("int", 1, 10**12),
        help="training steps per policy (default: preset)",
    )
    p.add_argument("--seed", type=_SEED, default=0, help=f"first seed (0 to {MAX_SEED})")
    p.add_argument(
        "--train-seeds",
        type=_number("int", 1, 1000),
        help="training runs per learned controller (default: preset)",
    )
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="executor")
    p.add_argument(
        "--workers",
        type=_number("int", 1, 1024),
        help="worker processes (default: the preset's: --quick min(2, CPU count), --name "
        "standard one per core, otherwise 1; the numbers do not depend on it)",
    )
    _add_overwrite_option(p)
    p.set_defaults(func=cmd_benchmark)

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wing-env`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a one-line argparse error (2)
        return exc.code if isinstance(exc.code, int) else 2
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args) or 0)
    except ConfigError as exc:  # invalid user input; any other exception is a bug (exit 1)
        msg = " ".join(str(exc).split())
        print(f"wing-env: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wing-env: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
