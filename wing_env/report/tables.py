"""Tables of the model over parameter grids (the divergence table of the paper's Tables 3-4)."""

from __future__ import annotations

from collections.abc import Sequence

from wing_env.config import WingConfig
from wing_env.pipeline import build_beam, build_section, static_divergence

__all__ = ["benchmark_table", "divergence_table"]


def divergence_table(
    cfg: WingConfig,
    ply_angles_deg: Sequence[float],
    aspect_ratios: Sequence[float],
    models: Sequence[str],
    sweeps_deg: Sequence[float] = (0.0,),
) -> list[dict[str, object]]:
    """Divergence Mach for every (ply angle, aspect ratio, model, sweep) cell.

    The section is built once per ply angle and the beam once per (ply angle, AR, model); the
    sweep changes only the aerodynamics. Every cell's config is validated like a single run.

    Parameters
    ----------
    cfg : WingConfig
        Base configuration (material, geometry, flight, aero options).
    ply_angles_deg, aspect_ratios, models, sweeps_deg : sequences
        Grid values (ply angle and sweep in degrees).

    Returns
    -------
    list of dict
        One row per cell: ply_angle_deg, aspect_ratio, model, sweep_deg, divergence_mach,
        status, lower_root_mach, divergence_dynamic_pressure_pa.
    """
    rows: list[dict[str, object]] = []
    for theta in ply_angles_deg:
        cfg_t = cfg.with_updates({"wing.ply_angle_deg": float(theta)})
        section = build_section(cfg_t) if cfg.beam is None else None
        for ar in aspect_ratios:
            for model in models:
                cfg_c = cfg_t.with_updates(
                    {"wing.aspect_ratio": float(ar), "structure.model": model}
                )
                beam = build_beam(cfg_c, section if section is not None else build_section(cfg_c))
                for sweep in sweeps_deg:
                    cfg_s = cfg_c.with_updates({"wing.sweep_deg": float(sweep)})
                    res = static_divergence(cfg_s, beam)
                    rows.append(
                        {
                            "ply_angle_deg": float(theta),
                            "aspect_ratio": float(ar),
                            "model": model,
                            "sweep_deg": float(sweep),
                            "divergence_mach": res.divergence_mach,
                            "status": res.status,
                            "lower_root_mach": res.lower_root_mach,
                            "divergence_dynamic_pressure_pa": res.divergence_dynamic_pressure_pa,
                        }
                    )
    return rows


def _iv(d, digits: int = 3) -> str:
    """``estimate [low, high]`` of an interval dict, or an en dash."""
    if d is None:
        return "–"
    est = d.get("estimate", d.get("mean"))
    if est is None or est != est:  # NaN
        return "–"
    return f"{est:.{digits}g} [{d['ci_low']:.{digits}g}, {d['ci_high']:.{digits}g}]"


def benchmark_table(
    rows: list[dict[str, object]], stats: dict[str, object], scenario: str
) -> tuple[list[str], list[list[str]]]:
    """Headers and rows of a scenario's benchmark table (every cell with its n or CI).

    Parameters
    ----------
    rows : list of dict
        Long-format rows {scenario, controller, metric, mean, ci_low, ci_high, n}.
    stats : dict
        The scenario's entry of ``results.json["statistics"]``.
    scenario : str
        Scenario name.

    Returns
    -------
    headers, table : list
        Column names and one row of strings per controller.
    """
    by = {
        (r["controller"], r["metric"]): r
        for r in rows
        if r["scenario"] == scenario  # type: ignore[index]
    }
    refs = [r for r in ("lqr", "mpc") if r in stats["controllers"]]  # type: ignore[operator]
    head = ["controller", "kind", "runs", "n", "n eff.", "efficacy IQM", "efficacy mean"]
    head += [f"Δ efficacy vs {r} (paired)" for r in refs]
    head += [f"P(> {r})" for r in refs]
    head += ["return", "peak reduction [%]", "failures"]
    table = []
    for c, e in stats["controllers"].items():  # type: ignore[union-attr]
        fail = by.get((c, "failure"))
        cells = [
            c,
            e["kind"],
            str(e["runs"]),
            str(e["n"]),
            str(e["n_efficacy"]),
            _iv(e["efficacy_iqm"]),
            _iv(by.get((c, "efficacy"))),
        ]
        cells += [_iv(e["vs"].get(r, {}).get("efficacy_difference")) for r in refs]
        cells += [_iv(e["vs"].get(r, {}).get("p_improvement")) for r in refs]
        cells += [
            _iv(by.get((c, "return")), 4),
            _iv(by.get((c, "reduction_peak_tip_deflection_pct"))),
            "–" if fail is None else f"{100 * fail['mean']:.0f} % of {fail['n']}",
        ]
        table.append(cells)
    return head, table
