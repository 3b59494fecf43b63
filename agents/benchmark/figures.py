"""The benchmark report's figures (Matplotlib, Agg backend, PNG written atomically).

Each figure is a function of ``results.json`` content (or of the episode histories the run
keeps beside it), drawn by :func:`agents.benchmark.report.render_report`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents.stats import bootstrap_ci
from wing_env.report.plots import plt, save_figure

__all__ = [
    "plot_aggregate_efficacy",
    "plot_benchmark_bars",
    "plot_benchmark_histories",
    "plot_learning_curves",
    "plot_paired_differences",
    "plot_performance_profiles",
]

BENCH_DPI = 100  # dots per inch of the benchmark report's figures


def plot_benchmark_histories(histories: list[dict], path: str | Path, title: str) -> Path:
    """Tip deflection [m], tip twist [rad] and control moment [N m/m] of several controllers."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    fig.subplots_adjust(left=0.11, right=0.98, bottom=0.07, top=0.95, hspace=0.12)
    keys = (
        ("tip_deflection", "tip deflection [m]"),
        ("tip_twist", "tip twist [rad]"),
        ("control_moment", "control moment [N m/m]"),
    )
    for h in histories:
        for ax, (key, _) in zip(axes, keys):
            ax.plot(h["time"], h[key], lw=1.0, label=h["controller"])
    for ax, (_, label) in zip(axes, keys):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, ncol=3)
    axes[0].set_title(title, fontsize=10)
    axes[-1].set_xlabel("time [s]")
    return save_figure(fig, path, BENCH_DPI, crop=False)


def plot_benchmark_bars(
    rows: list[dict], scenario: str, controllers: list[str], metrics, path: str | Path
) -> Path:
    """Bar charts (mean, 95 % CI error bars) of several metrics for one scenario."""
    n = len(metrics)
    cols = 3
    rows_ = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows_, cols, figsize=(12, 3.4 * rows_), squeeze=False)
    h = 3.4 * rows_  # figure height [in]: margins of fixed size in inches
    fig.subplots_adjust(
        left=0.06, right=0.99, bottom=0.85 / h, top=1 - 0.55 / h, hspace=0.6, wspace=0.22
    )
    x = np.arange(len(controllers))
    for ax, (metric, label) in zip(np.ravel(axes), metrics):
        means, lo, hi = [], [], []
        for c in controllers:
            r = next(
                (
                    r
                    for r in rows
                    if r["scenario"] == scenario and r["controller"] == c and r["metric"] == metric
                ),
                None,
            )
            m = np.nan if r is None else r["mean"]
            means.append(m)
            lo.append(0.0 if r is None or not np.isfinite(m) else m - r["ci_low"])
            hi.append(0.0 if r is None or not np.isfinite(m) else r["ci_high"] - m)
        ax.bar(x, np.nan_to_num(means), yerr=[lo, hi], capsize=3, color="tab:blue", alpha=0.8)
        ax.set_xticks(x, controllers, rotation=30, fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    for ax in np.ravel(axes)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{scenario}: mean and 95 % bootstrap CI", fontsize=10)
    return save_figure(fig, path, BENCH_DPI, crop=False)


def plot_paired_differences(stats: dict, path: str | Path, scenario: str) -> Path | None:
    """Paired per-episode efficacy differences (mean, 95 % CI) of each controller vs LQR / MPC.

    Returns None (and writes nothing) when no reference was run.
    """
    per = stats["controllers"]
    refs = [r for r in ("lqr", "mpc") if r in per]
    if not refs:
        return None
    fig, axes = plt.subplots(
        1, len(refs), figsize=(5.5 * len(refs), 0.45 * len(per) + 1.6), layout="constrained"
    )
    for ax, ref in zip(np.atleast_1d(axes), refs):
        names = [c for c, e in per.items() if ref in e["vs"]]
        y = np.arange(len(names))
        for k, c in enumerate(names):
            d = per[c]["vs"][ref]["efficacy_difference"]
            if not np.isfinite(d["estimate"]):
                continue
            ax.errorbar(
                d["estimate"],
                k,
                xerr=[[d["estimate"] - d["ci_low"]], [d["ci_high"] - d["estimate"]]],
                fmt="o",
                color="tab:blue",
                capsize=3,
            )
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_yticks(
            y, [f"{c} (n = {per[c]['vs'][ref]['efficacy_difference']['n']})" for c in names]
        )
        ax.set_xlabel(f"efficacy − efficacy of {ref} (per episode)")
        ax.grid(alpha=0.3, axis="x")
        ax.set_title(f"{scenario}: paired differences vs {ref}", fontsize=10)
    return save_figure(fig, path, BENCH_DPI)


def plot_performance_profiles(stats: dict, path: str | Path, scenario: str) -> Path:
    """Performance profiles of efficacy: fraction of runs x episodes with efficacy > tau."""
    taus = np.asarray(stats["profile_taus"])
    fig, ax = plt.subplots(figsize=(7, 4.2))
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.12, top=0.93)
    for c, p in stats["profiles"].items():
        (line,) = ax.plot(taus, p["profile"], lw=1.3, label=c)
        ax.fill_between(taus, p["low"], p["high"], color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel(r"efficacy threshold $\tau$")
    ax.set_ylabel(r"fraction of runs x episodes with efficacy > $\tau$")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{scenario}: performance profile (n = {stats['efficacy_episodes']})", fontsize=10)
    return save_figure(fig, path, BENCH_DPI, crop=False)


def plot_learning_curves(curves: list[dict], path: str | Path, scenario: str) -> Path:
    """Eval return vs env steps, mean and 95 % bootstrap CI over training seeds, per algorithm.

    Parameters
    ----------
    curves : list of dict
        ``{controller, train_seed, timesteps, mean_return}`` of each training run.
    """
    fig, ax = plt.subplots(figsize=(7, 4.2))
    fig.subplots_adjust(left=0.13, right=0.98, bottom=0.12, top=0.93)
    for algo in sorted({c["controller"] for c in curves}):
        runs = [c for c in curves if c["controller"] == algo]
        n = min(len(c["timesteps"]) for c in runs)
        if n == 0:
            continue
        steps = np.asarray(runs[0]["timesteps"][:n])
        vals = np.array([c["mean_return"][:n] for c in runs])
        ci = np.array([bootstrap_ci(vals[:, k]) for k in range(n)])
        (line,) = ax.plot(steps, ci[:, 0], "o-", lw=1.3, label=f"{algo} ({len(runs)} seeds)")
        ax.fill_between(steps, ci[:, 1], ci[:, 2], color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("env steps")
    ax.set_ylabel("eval return (mean over the callback's episodes)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{scenario}: learning curves", fontsize=10)
    return save_figure(fig, path, BENCH_DPI, crop=False)


#: Left end of the aggregate figure's efficacy axis: an interval reaching below it is clipped
#: (drawn to the edge, its lower end written beside it), so one policy far below the open loop
#: does not squeeze every other interval of its panel into a line.
AGGREGATE_XMIN = -1.0


def plot_aggregate_efficacy(
    statistics: dict, path: str | Path, names: list[str], flagged: tuple[str, ...] = ()
) -> Path:
    """IQM efficacy with its 95 % CI per controller, one panel per scenario (rliable style).

    As ``rliable.plot_utils.plot_interval_estimates``: one row per controller, the CI as a bar,
    the IQM as a black tick; open loop (0) and clairvoyant (1) are the dashed lines.

    Parameters
    ----------
    statistics : dict
        ``results.json["statistics"]``.
    path : str or Path
        PNG file.
    names : list of str
        The controllers, one row each, top to bottom.
    flagged : tuple of str
        Scenarios with quiet episodes (their title gets a dagger).
    """
    scenarios = list(statistics)
    colors = plt.get_cmap("tab10")
    fig, axes = plt.subplots(
        1,
        len(scenarios),
        figsize=(max(6.0, 2.6 * len(scenarios)), 0.42 * len(names) + 1.3),
        sharey=True,
        squeeze=False,
        layout="constrained",
    )
    for ax, sc in zip(axes[0], scenarios):
        per = statistics[sc]["controllers"]
        lows = [per[c]["efficacy_iqm"]["ci_low"] for c in names if _has_iqm(per, c)]
        left = max(AGGREGATE_XMIN, min([0.0, *lows]))
        for k, c in enumerate(names):
            if not _has_iqm(per, c):
                continue
            iv = per[c]["efficacy_iqm"]
            lo, hi = max(iv["ci_low"], left), max(iv["ci_high"], left)
            ax.barh(k, hi - lo, left=lo, height=0.6, color=colors(k % 10), alpha=0.75)
            if iv["estimate"] >= left:
                ax.vlines(iv["estimate"], k - 0.28, k + 0.28, color="k", alpha=0.6)
            if iv["ci_high"] < left:  # wholly off the axis: the numbers instead
                text = f"◀ {iv['estimate']:.3g} [{iv['ci_low']:.3g}, {iv['ci_high']:.3g}]"
                ax.text(left, k, text, fontsize=7, va="center", ha="left")
            elif iv["ci_low"] < left:
                ax.text(left, k, f"◀ {iv['ci_low']:.3g}", fontsize=7, va="center", ha="left")
        for x in (0.0, 1.0):
            ax.axvline(x, color="0.4", lw=0.8, ls="--")
        ax.set_xlim(left - 0.05 * (1.05 - left), 1.05)
        ax.set_title(f"{sc}{' †' if sc in flagged else ''}", fontsize=10)
        ax.set_xlabel("IQM efficacy")
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].set_yticks(range(len(names)), names)
    axes[0][0].invert_yaxis()
    return save_figure(fig, path, BENCH_DPI)


def _has_iqm(per: dict, c: str) -> bool:
    iv = per.get(c, {}).get("efficacy_iqm")
    return iv is not None and bool(np.isfinite(iv["estimate"]))
