"""Per-scenario statistics of the benchmark records, and the learned controllers' targets.

:func:`summarize` turns the episode records into the ``statistics`` block of
``results.json`` (:mod:`agents.stats`: IQM efficacy, P(X > ref), paired differences,
performance profiles, the clairvoyant failures and bound); :func:`rl_targets` judges the
targets of :data:`agents.benchmark.presets.TARGETS` on it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents import registry, stats
from agents.benchmark.presets import REFERENCES, TARGETS, Target

__all__ = ["rl_targets", "summarize"]


def _matrix(records, scenario, controller, metric, seeds) -> np.ndarray:
    """(runs, episodes) matrix of a metric, rows by train_seed, columns in ``seeds`` order."""
    rows: dict[Any, dict[int, float]] = {}
    for e in records:
        if e["scenario"] == scenario and e["controller"] == controller:
            rows.setdefault(e["train_seed"], {})[e["episode_seed"]] = float(e[metric])
    keys = sorted(rows, key=lambda k: -1 if k is None else k)
    return np.array([[rows[k][s] for s in seeds] for k in keys], dtype=float).reshape(
        len(keys), len(seeds)
    )


def summarize(
    records: list[dict[str, Any]],
    controllers: dict[str, list[str]],
    *,
    n_resamples: int = 2000,
    seed: int = 0,
) -> dict[str, Any]:
    """Per-scenario statistics of the benchmark records (JSON-ready).

    Parameters
    ----------
    records : list of dict
        Episode records with the paired metrics (``efficacy``) already added
        (:func:`agents.evaluate.aggregate`).
    controllers : dict
        Scenario -> the controllers run on it (open loop and clairvoyant included).
    n_resamples, seed : int
        Bootstrap resamples and seed of every interval.
    """
    kw = {"n_resamples": n_resamples, "seed": seed}
    return {sc: _scenario(records, sc, names, kw) for sc, names in controllers.items()}


def _scenario(records, sc: str, names: list[str], kw: dict[str, int]) -> dict[str, Any]:
    """One scenario's entry of ``statistics`` (see :func:`summarize`)."""
    seeds = sorted({e["episode_seed"] for e in records if e["scenario"] == sc})
    clair = {
        e["episode_seed"]: e
        for e in records
        if e["scenario"] == sc and e["controller"] == "clairvoyant"
    }
    failed = [s for s in seeds if clair.get(s) is not None and clair[s]["failure"]]
    eff_open = _matrix(records, sc, "openloop", "efficacy", seeds)
    eff_seeds = [s for s, v in zip(seeds, eff_open[0]) if np.isfinite(v)]
    scores = {c: _matrix(records, sc, c, "efficacy", eff_seeds) for c in names}
    rets = {c: _matrix(records, sc, c, "return", seeds) for c in names}
    j_open = -rets["openloop"][0]
    j_clair = -rets["clairvoyant"][0]
    ok = np.isin(seeds, eff_seeds)
    bound = stats.bootstrap_ci(100.0 * (1.0 - j_clair[ok] / j_open[ok]))
    per = {c: _controller(c, names, scores, rets, len(seeds), len(eff_seeds), kw) for c in names}
    taus, profiles = _profiles(names, scores, bool(eff_seeds), kw)
    return {
        "episodes": len(seeds),
        "episode_seeds": seeds,
        "clairvoyant_failures": {
            "count": len(failed),
            "share": len(failed) / len(seeds) if seeds else float("nan"),
            "episode_seeds": failed,
        },
        "efficacy_episodes": len(eff_seeds),
        "clairvoyant_cost_reduction_pct": {
            "mean": bound[0],
            "ci_low": bound[1],
            "ci_high": bound[2],
            "n": int(ok.sum()),
        },
        "controllers": per,
        "profile_taus": taus.tolist(),
        "profiles": profiles,
    }


def _controller(c, names, scores, rets, n: int, n_eff: int, kw) -> dict[str, Any]:
    """A controller's IQM efficacy and its comparisons with the references (on paired seeds)."""
    s = scores[c]
    entry: dict[str, Any] = {
        "kind": registry.get(c).kind,
        "runs": int(s.shape[0]),
        "n": n,
        "n_efficacy": n_eff,
        "efficacy_iqm": stats.iqm_interval(s, **kw).as_dict() if s.shape[1] else None,
        "efficacy_above_bound": int(np.sum(s > 1.0 + 1e-6)),
        "vs": {},
    }
    for ref in REFERENCES:
        if ref == c or ref not in names:
            continue
        r = scores[ref]
        poi = stats.probability_of_improvement_interval(s, r, **kw)
        d_eff = stats.paired_difference(s.mean(axis=0), r.mean(axis=0), **kw)
        d_ret = stats.paired_difference(rets[c].mean(axis=0), rets[ref].mean(axis=0), **kw)
        entry["vs"][ref] = {
            "p_improvement": poi.as_dict(),
            "efficacy_difference": d_eff.as_dict(),
            "return_difference": d_ret.as_dict(),
        }
    return entry


def _profiles(names, scores, any_efficacy: bool, kw) -> tuple[np.ndarray, dict[str, Any]]:
    """Performance profiles of efficacy on a grid of thresholds tau from min(0, lowest) to 1."""
    finite = np.concatenate([s.ravel() for s in scores.values()]) if any_efficacy else []
    lo = min(0.0, float(np.floor(10 * np.min(finite)) / 10)) if len(finite) else 0.0
    taus = np.linspace(max(lo, -2.0), 1.0, 31)
    profiles = {}
    for c in names:
        if scores[c].shape[1] == 0:
            continue
        p, plo, phi = stats.performance_profile(scores[c], taus, **kw)
        profiles[c] = {"profile": p.tolist(), "low": plo.tolist(), "high": phi.tolist()}
    return taus, profiles


def rl_targets(
    statistics: dict[str, Any], targets: tuple[Target, ...] = TARGETS
) -> list[dict[str, Any]]:
    """The learned controllers' targets, judged on the IQM efficacy's 95 % CI (JSON-ready rows).

    Per scenario the *best* learned controller is the one with the highest IQM efficacy (over
    its training runs x episodes); a target with ``each`` is judged for every learned
    controller instead, one row each. A target (:data:`agents.benchmark.presets.TARGETS`) is
    ``met`` only when the lower end of that CI clears its threshold (the reference's IQM
    efficacy plus the margin, or 0), so a met target is a claim the CI carries. A target
    whose reference did not run on the scenario is skipped.

    Each row: ``scenario, target, controller, threshold, estimate, ci_low, ci_high, met``.
    """
    rows = []
    for sc, st in statistics.items():
        per = st["controllers"]
        learned = [
            c for c, e in per.items() if e["kind"] == "learned" and e["efficacy_iqm"] is not None
        ]
        if not learned:
            continue
        best = max(learned, key=lambda c: per[c]["efficacy_iqm"]["estimate"])
        ref = {c: (per[c]["efficacy_iqm"] or {}).get("estimate") for c in per}
        for t in targets:
            if t.scenario not in (None, sc):
                continue
            if t.reference is None:
                threshold = 0.0
            elif ref.get(t.reference) is None:
                continue
            else:
                threshold = float(ref[t.reference]) + t.margin
            for c in learned if t.each else [best]:
                iv = per[c]["efficacy_iqm"]
                ok = iv["ci_low"] > threshold if t.strict else iv["ci_low"] >= threshold
                rows.append(
                    {
                        "scenario": sc,
                        "target": t.label,
                        "controller": c,
                        "threshold": threshold,
                        "estimate": iv["estimate"],
                        "ci_low": iv["ci_low"],
                        "ci_high": iv["ci_high"],
                        "met": bool(ok and np.isfinite(threshold)),
                    }
                )
    return rows
