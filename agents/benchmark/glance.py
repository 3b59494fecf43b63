"""The report's opening: what was run (quick runs first), one table, the claims, the returns.

A pure function of ``results.json``, drawn by :func:`agents.benchmark.report.render_report`:

- :func:`run_header`: for a ``--quick`` run, or one with fewer than
  :data:`~agents.benchmark.presets.MIN_CLAIM_EPISODES` episodes per scenario, how much was
  trained and on how few episodes, and that no target verdicts are given
  (:func:`carries_verdicts`).
- :func:`glance_table`: scenario x controller, IQM efficacy [95 % CI], the best of each row in
  bold, scenarios with *quiet* episodes flagged (:func:`quiet_episodes`).
- :func:`claim_rows`: every unordered pair of controllers once, P(X > Y) [95 % CI], n and the
  verdict the CI carries.
- :func:`return_table`: scenario x controller, IQM return [95 % CI] over training seeds x all
  episodes: the raw scores behind the efficacy, which a quiet episode does not blow up.

Efficacy = (J_open − J)/(J_open − J_clairvoyant) = (1 − J/J_open)/h with h = 1 − J_clair/J_open
the share of the open-loop cost the clairvoyant removes (its *headroom*). On an episode with a
small h (light gusts, a stable wing) efficacy multiplies a controller's cost differences by 1/h,
so its CI is wide for reasons of the normaliser, not of the controller; the returns carry the
comparison there.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents import stats
from agents.benchmark.presets import MIN_CLAIM_EPISODES

__all__ = [
    "QUIET_HEADROOM",
    "above_bound",
    "carries_verdicts",
    "claim_rows",
    "claims_table",
    "columns",
    "convergence_table",
    "fmt_iv",
    "glance_table",
    "quiet_episodes",
    "return_iqm",
    "return_table",
    "run_header",
]

#: An episode is *quiet* when the clairvoyant removes less than this share of its open-loop
#: cost: its efficacy multiplies cost differences by more than 1 / QUIET_HEADROOM.
QUIET_HEADROOM = 0.1
#: Controllers whose efficacy is fixed by definition (0 and 1): not compared, not marked best.
_BOUNDS = ("openloop", "clairvoyant")


def _fmt(x: float | None, digits: int = 3) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def fmt_iv(d: dict | None, digits: int = 3) -> str:
    """``estimate [low, high]`` of an interval dict (``estimate`` or ``mean``), or an en dash."""
    if d is None:
        return "–"
    est = d.get("estimate", d.get("mean"))
    if est is None or not np.isfinite(est):
        return "–"
    return f"{_fmt(est, digits)} [{_fmt(d['ci_low'], digits)}, {_fmt(d['ci_high'], digits)}]"


def carries_verdicts(results: dict[str, Any]) -> bool:
    """Whether the run can carry target verdicts: not ``--quick``, enough episodes everywhere.

    A quick run trains on a smoke-test budget, and with fewer than
    :data:`MIN_CLAIM_EPISODES` (efficacy) episodes a percentile bootstrap is not trusted as a CI.
    """
    if results.get("quick"):
        return False
    return all(
        st["efficacy_episodes"] >= MIN_CLAIM_EPISODES for st in results["statistics"].values()
    )


def _budget(meta: dict[str, Any], agents: dict[str, Any]) -> list[str]:
    """``ppo: 2 training seeds x 1024 env steps (2 envs)`` per learned algorithm."""
    out = []
    for algo in sorted({t["algo"] for t in meta["training_runs"]}):
        runs = [t for t in meta["training_runs"] if t["algo"] == algo]
        steps = "/".join(str(n) for n in sorted({t["timesteps"] for t in runs} - {None}))
        n_envs = agents.get(algo, {}).get("n_envs")
        envs = f" ({n_envs} envs)" if n_envs is not None else ""
        seeds = len({t["train_seed"] for t in runs})
        out.append(f"`{algo}`: {seeds} training seeds x {steps or '?'} env steps{envs}")
    return out


def run_header(results: dict[str, Any]) -> str | None:
    """The report's first paragraph where the run cannot carry verdicts; else None.

    How much was trained (per learned algorithm: training seeds x env steps, envs), on how few
    episodes it was scored, and why no target verdicts (and which claims) are given.
    """
    if carries_verdicts(results):
        return None
    quick = bool(results.get("quick"))
    n_eff = [s["efficacy_episodes"] for s in results["statistics"].values()]
    budget = _budget(results["metadata"], results.get("agents", {}))
    why = ["a `--quick` budget is a smoke test's, not the benchmark's"] if quick else []
    if min(n_eff) < MIN_CLAIM_EPISODES:
        why.append(f"fewer than {MIN_CLAIM_EPISODES} episodes are too few for a bootstrap CI")
    lo, hi = min(n_eff), max(n_eff)
    claims = (
        "no claims either"
        if hi < MIN_CLAIM_EPISODES
        else f"claims only on scenarios with at least {MIN_CLAIM_EPISODES} episodes"
        if lo < MIN_CLAIM_EPISODES
        else "the claims stand on their CIs"
    )
    return (
        ("**Quick run (`--quick`).** " if quick else "**Small run.** ")
        + f"Trained: {'; '.join(budget) if budget else 'nothing (no learned controller)'}. "
        f"Scored on {results['episodes_per_scenario']} episodes per scenario "
        f"({lo if lo == hi else f'{lo}–{hi}'} with an efficacy). "
        f"**No target verdicts are given** ({'; '.join(why)}), {claims}. "
        "The published comparison is `wing-env benchmark --name standard`."
    )


def quiet_episodes(results: dict[str, Any], scenario: str) -> tuple[int, int]:
    """(quiet, total) of a scenario's efficacy episodes: clairvoyant headroom < QUIET_HEADROOM.

    The efficacy episodes are those where the open loop's efficacy is finite (the clairvoyant
    completed them), as in :func:`agents.benchmark.summary.summarize`.
    """
    ret: dict[str, dict[int, float]] = {"openloop": {}, "clairvoyant": {}}
    ok = set()
    for e in results["episodes"]:
        if e["scenario"] == scenario and e["controller"] in _BOUNDS:
            ret[e["controller"]][e["episode_seed"]] = -float(e["return"])  # J = -return
            if e["controller"] == "openloop" and np.isfinite(e["efficacy"]):
                ok.add(e["episode_seed"])
    h = [1.0 - ret["clairvoyant"][s] / ret["openloop"][s] for s in ok if ret["openloop"][s] > 0]
    return int(np.sum(np.asarray(h) < QUIET_HEADROOM)), len(ok)


def columns(results: dict[str, Any], bounds: bool) -> list[str]:
    """Controllers of every scenario, in the scenarios' order (bounds optional).

    A controller that runs only on some scenarios (``lqr-fixed``) goes after the one it follows
    where it first runs, so the columns keep the preset's order.
    """
    out: list[str] = []
    for st in results["statistics"].values():
        prev = None
        for c in st["controllers"]:
            if c not in out:
                out.insert(out.index(prev) + 1 if prev in out else len(out), c)
            prev = c
    return [c for c in out if bounds or c not in _BOUNDS]


def _marked_row(cells: dict[str, dict | None], names: list[str], best_of: list[str]) -> list[str]:
    """Cells ``estimate [lo, hi]``, the highest estimate among ``best_of`` in bold.

    Every cell whose shown estimate equals the best's is bold (ties at the shown precision).
    """
    est = {c: (cells.get(c) or {}).get("estimate", (cells.get(c) or {}).get("mean")) for c in names}
    finite = [est[c] for c in best_of if est.get(c) is not None and np.isfinite(est[c])]
    top = _fmt(max(finite)) if finite else None
    out = []
    for c in names:
        if c not in cells:
            out.append("not run")
            continue
        text = fmt_iv(cells[c])
        e = est[c]
        bold = c in best_of and e is not None and np.isfinite(e) and _fmt(e) == top
        out.append(f"**{text}**" if bold else text)
    return out


def glance_table(results: dict[str, Any]) -> tuple[list[str], list[list[str]], list[str]]:
    """Headers, rows and flagged scenarios of the opening table (IQM efficacy [95 % CI]).

    One row per scenario: the clairvoyant's headroom (share of the open-loop cost it removes,
    mean [95 % CI]) and each controller's IQM efficacy over training seeds x episodes, the best
    in bold. A scenario with quiet episodes (:func:`quiet_episodes`) is marked ``†``.
    """
    names = columns(results, bounds=False)
    head = ["scenario", "n", "headroom [%]", *[f"`{c}`" for c in names]]
    rows, flagged = [], []
    for sc, st in results["statistics"].items():
        quiet, _ = quiet_episodes(results, sc)
        if quiet:
            flagged.append(sc)
        cells = {c: e["efficacy_iqm"] for c, e in st["controllers"].items()}
        rows.append(
            [
                f"`{sc}`" + (" †" if quiet else ""),
                str(st["efficacy_episodes"]),
                fmt_iv(st["clairvoyant_cost_reduction_pct"]),
                *_marked_row(cells, names, [c for c in names if c in cells]),
            ]
        )
    return head, rows, flagged


def return_iqm(
    results: dict[str, Any], scenario: str, *, n_resamples: int = stats.N_RESAMPLES
) -> dict[str, dict[str, Any]]:
    """Controller -> IQM return [95 % CI] over training seeds x every episode of a scenario.

    Computed from the episode records (:func:`agents.stats.iqm_interval`, seeded with the run's
    seed), so a ``results.json`` written before this existed renders too.
    """
    seeds = results["statistics"][scenario]["episode_seeds"]
    rows: dict[str, dict[Any, dict[int, float]]] = {}
    for e in results["episodes"]:
        if e["scenario"] == scenario:
            runs = rows.setdefault(e["controller"], {})
            runs.setdefault(e["train_seed"], {})[e["episode_seed"]] = float(e["return"])
    out = {}
    for c, runs in rows.items():
        m = np.array([[r[s] for s in seeds] for r in runs.values()], dtype=float)
        if m.size and np.all(np.isfinite(m)):
            iv = stats.iqm_interval(m, n_resamples=n_resamples, seed=int(results.get("seed", 0)))
            out[c] = iv.as_dict()
    return out


def return_table(
    results: dict[str, Any], returns: dict[str, dict[str, dict]] | None = None
) -> tuple[list[str], list[list[str]]]:
    """Headers and rows: scenario x controller, IQM return [95 % CI], the best causal in bold.

    ``returns``: scenario -> :func:`return_iqm` (computed when not given).
    """
    names = columns(results, bounds=True)
    head = ["scenario", "n", *[f"`{c}`" for c in names]]
    rows = []
    for sc, st in results["statistics"].items():
        cells = returns[sc] if returns is not None else return_iqm(results, sc)
        causal = [c for c in names if c in cells and c != "clairvoyant"]  # the bound is not a rival
        rows.append([f"`{sc}`", str(st["episodes"]), *_marked_row(cells, names, causal)])
    return head, rows


def _verdict(p: dict[str, Any], x: str, y: str) -> str:
    """What the CI of P(X > Y) carries."""
    if not np.isfinite(p["estimate"]) or p["n"] < MIN_CLAIM_EPISODES:
        return f"too few episodes (< {MIN_CLAIM_EPISODES})"
    if p["ci_low"] > 0.5:
        return f"`{x}` better"
    if p["ci_high"] < 0.5:
        return f"`{y}` better"
    return "no ordering (CI contains 0.5)"


def claim_rows(statistics: dict[str, Any]) -> list[dict[str, Any]]:
    """Every unordered pair of compared controllers once per scenario, with its verdict.

    X is a controller, Y one of its references (``vs``); a pair both of whose members have the
    other as a reference is stated once, from the first in the summary's order (P(X > Y) and
    P(Y > X) say the same). Learned controllers come first. The verdict: X or Y better where
    the 95 % CI of P(X > Y) (efficacy) lies above or below 0.5, no ordering where it contains
    0.5, and none on fewer than :data:`MIN_CLAIM_EPISODES` episodes.

    Each row: ``scenario, x, y, p (interval dict), runs, verdict``.
    """
    out = []
    for sc, st in statistics.items():
        seen: set[frozenset[str]] = set()
        rows = []
        for c, e in st["controllers"].items():
            if c in _BOUNDS:
                continue
            for ref, v in e["vs"].items():
                pair = frozenset((c, ref))
                p = v["p_improvement"]
                if pair in seen or ref in _BOUNDS or not np.isfinite(p["estimate"]):
                    continue
                seen.add(pair)
                rows.append(
                    {
                        "scenario": sc,
                        "x": c,
                        "y": ref,
                        "p": p,
                        "runs": e["runs"],
                        "verdict": _verdict(p, c, ref),
                        "learned": e["kind"] == "learned",
                    }
                )
        out += sorted(rows, key=lambda r: not r["learned"])  # stable: learned first
    return out


def claims_table(statistics: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Headers and rows of the claims table (:func:`claim_rows`)."""
    head = ["scenario", "X", "Y", "P(X > Y) [95 % CI]", "n episodes x runs of X", "verdict"]
    rows = [
        [
            f"`{r['scenario']}`",
            f"`{r['x']}`",
            f"`{r['y']}`",
            fmt_iv(r["p"]),
            f"{r['p']['n']} x {r['runs']}",
            r["verdict"],
        ]
        for r in claim_rows(statistics)
    ]
    return head, rows


def above_bound(statistics: dict[str, Any]) -> list[str]:
    """Sentences naming controllers that beat the clairvoyant bound on some episode."""
    return [
        f"`{c}` beats the clairvoyant bound on {e['efficacy_above_bound']} episode(s) of `{sc}`: "
        "the bound does not hold there."
        for sc, st in statistics.items()
        for c, e in st["controllers"].items()
        if e.get("efficacy_above_bound")
    ]


def convergence_table(results: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """How the training runs ended, per learned controller and scenario (runs to a plateau).

    One row per (algorithm, scenario) in run order: the runs, how many stopped at their
    plateau and how many reached their cap, the env steps trained (median, min–max) out of
    the cap, and each run's IQM efficacy over the benchmark episodes (25 % trimmed mean, no
    CI), listed in the order of the env steps it trained: whether the runs that stopped early
    are the weak ones. Empty when no run trained to a plateau (``training_runs[*].convergence``).
    """
    from scipy.stats import trim_mean

    head = ["controller", "scenario", "runs", "plateau", "cap", "env steps: median [min, max]",
            "cap [env steps]", "each run's IQM efficacy, fewest steps first"]  # fmt: skip
    groups: dict[tuple[str, str], list[tuple[dict[str, Any], int]]] = {}
    for t in results["metadata"]["training_runs"]:
        if t.get("convergence"):
            key = (t["algo"], t["scenario"])
            groups.setdefault(key, []).append((t["convergence"], t["train_seed"]))
    eff: dict[tuple[str, str, int], list[float]] = {}
    for e in results["episodes"]:
        x = e.get("efficacy")
        if e.get("train_seed") is not None and x is not None and np.isfinite(x):
            eff.setdefault((e["controller"], e["scenario"], e["train_seed"]), []).append(x)
    rows = []
    for (algo, sc), runs in groups.items():
        conv = [c for c, _ in runs]
        per_run = [
            _fmt(float(trim_mean(eff[(algo, sc, seed)], 0.25)), 2)
            if eff.get((algo, sc, seed))
            else "–"
            for _, seed in sorted(runs, key=lambda r: (r[0]["steps"], r[1]))
        ]
        steps = sorted(c["steps"] for c in conv)
        ended = [c["stopped"] for c in conv]
        caps = sorted({c["cap"] for c in conv})
        rows.append(
            [
                f"`{algo}`",
                f"`{sc}`",
                str(len(conv)),
                str(ended.count("plateau")),
                str(ended.count("cap")),
                f"{float(np.median(steps)):.0f} [{steps[0]}, {steps[-1]}]",
                "/".join(str(c) for c in caps),
                ", ".join(per_run),
            ]
        )
    return head, rows
