"""Tests of the exact 2-D supersonic indicial functions and their exponential fits."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from wing_env.aero.indicial import (
    AMPLITUDE_BOUND_FACTOR,
    DISTINCT_FIT_NAMES,
    FUNCTION_NAMES,
    LEADING_EDGE_NAMES,
    MIN_POLE_RATIO,
    IndicialFit,
    IndicialGroupFit,
    exact_indicial,
    fit_error_table,
    fit_indicial,
    fit_indicial_group,
    initial_value,
    kussner_sears_sparks,
    phase_boundaries,
    steady_value,
    wagner_jones,
)

ALL_NAMES = FUNCTION_NAMES + LEADING_EDGE_NAMES
CSV_PATH = Path(__file__).resolve().parents[1] / "validation" / "data" / "indicial_exact_values.csv"
MACHS = (1.1, 1.5, 2.0, 3.0, 5.0, 10.0)


def _load_csv() -> dict[str, np.ndarray]:
    with CSV_PATH.open() as fh:
        rows = list(csv.reader(line for line in fh if not line.startswith("#")))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(header)}


# --------------------------------------------------------------------------------------------
# Exact functions
# --------------------------------------------------------------------------------------------


def test_exact_values_match_csv():
    table = _load_csv()
    assert set(ALL_NAMES) <= set(table)
    assert table["mach"].size >= 100
    for mach in np.unique(table["mach"]):
        rows = table["mach"] == mach
        for name in ALL_NAMES:
            got = exact_indicial(name, table["tau"][rows], mach)
            np.testing.assert_allclose(got, table[name][rows], rtol=0, atol=1e-8, err_msg=name)


@pytest.mark.parametrize("mach", MACHS)
def test_piston_lift_slope_through_phase_one(mach):
    tau_1, _ = phase_boundaries(mach)
    tau = np.linspace(0.0, tau_1, 25)
    lift_slope = 2 * math.pi * exact_indicial("Phi_c", tau, mach)
    np.testing.assert_allclose(lift_slope, 4.0 / mach, rtol=1e-13)
    assert 2 * math.pi * initial_value("Phi_c", mach) == pytest.approx(4.0 / mach, rel=1e-14)


@pytest.mark.parametrize("mach", MACHS)
def test_ackeret_limit_from_tau_2(mach):
    _, tau_2 = phase_boundaries(mach)
    tau = np.array([tau_2, 1.01 * tau_2, 3 * tau_2, 1e6])
    beta = math.sqrt(mach**2 - 1)
    np.testing.assert_allclose(
        2 * math.pi * exact_indicial("Phi_c", tau, mach), 4.0 / beta, rtol=1e-13
    )
    np.testing.assert_allclose(
        2 * math.pi * exact_indicial("psi_c", tau, mach), 4.0 / beta, rtol=1e-13
    )
    assert 2 * math.pi * steady_value("Phi_c", mach) == pytest.approx(4.0 / beta, rel=1e-14)
    # mid-chord moments vanish in the steady limit: centre of pressure at mid-chord
    for name in ("Phi_cM", "Phi_cq", "psi_cM"):
        np.testing.assert_allclose(exact_indicial(name, tau, mach), 0.0, atol=1e-15)
        assert steady_value(name, mach) == 0.0
    # leading-edge moment of the steady lift: -c_l/4 * chord, i.e. centre of pressure at c/2
    np.testing.assert_allclose(
        exact_indicial("Phi_cM0", tau, mach), -0.5 * exact_indicial("Phi_c", tau, mach), rtol=1e-13
    )


@pytest.mark.parametrize("mach", MACHS)
def test_phase_one_polynomials(mach):
    tau_1, _ = phase_boundaries(mach)
    t = np.linspace(0.0, tau_1, 17)
    pm = math.pi * mach
    expected = {
        "Phi_cM": t**2 / (8 * pm * mach**2),
        "Phi_cq": t**2 / (8 * pm * mach**2),
        "Phi_cMq": -1 / (6 * pm) - t**3 / (24 * pm * mach**2),
        "psi_c": t / pm,
        "psi_cM": t * (2 - t) / (4 * pm),
        "Phi_cM0": -1 / pm + t**2 / (8 * pm * mach**2),
        "Phi_cq0": 1 / pm + t**2 / (8 * pm * mach**2),
    }
    for name, values in expected.items():
        np.testing.assert_allclose(exact_indicial(name, t, mach), values, atol=1e-15, err_msg=name)


@pytest.mark.parametrize("mach", MACHS)
def test_flow_reversal_identity(mach):
    _, tau_2 = phase_boundaries(mach)
    tau = np.linspace(0.0, 1.2 * tau_2, 501)
    np.testing.assert_allclose(
        exact_indicial("Phi_cq", tau, mach), exact_indicial("Phi_cM", tau, mach), atol=1e-15
    )
    assert np.max(np.abs(exact_indicial("Phi_cM", tau, mach))) > 1e-5  # not trivially zero


@pytest.mark.parametrize("mach", (1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0))
@pytest.mark.parametrize("name", ALL_NAMES)
def test_continuity_at_phase_boundaries(name, mach):
    for tau_b in phase_boundaries(mach):
        below, above = exact_indicial(name, np.array([tau_b - 1e-9, tau_b + 1e-9]), mach)
        assert abs(above - below) < 1e-6


def test_initial_and_steady_helpers_match_exact():
    for mach in MACHS:
        for name in ALL_NAMES:
            assert exact_indicial(name, 0.0, mach) == pytest.approx(
                initial_value(name, mach), abs=1e-15
            )
            assert exact_indicial(name, 1e6, mach) == pytest.approx(
                steady_value(name, mach), abs=1e-15
            )
    assert initial_value("Phi_cMq", 2.0) == pytest.approx(-1 / (12 * math.pi))
    assert steady_value("Phi_cMq0", 2.0) == pytest.approx(-2 / (3 * math.pi * math.sqrt(3)))


def _pressure_fields(mach):
    beta = math.sqrt(mach**2 - 1)
    xi_1, xi_2 = (mach - 1) / mach, (mach + 1) / mach

    def f_g(x):
        if x <= xi_1:
            return mach / beta
        if x >= xi_2:
            return 0.0
        return mach / (math.pi * beta) * math.acos(min(1.0, max(-1.0, mach - beta**2 / (mach * x))))

    def f_a(x):
        if x <= xi_1:
            return 0.0
        if x >= xi_2:
            return 1.0
        return math.acos(min(1.0, max(-1.0, mach * (1 - x)))) / math.pi

    return f_a, f_g, (xi_1, xi_2)


@pytest.mark.parametrize("mach", (1.3, 2.0, 4.0))
def test_pressure_field_low_frequency_limit(mach):
    """Quasi-steady check of the plunge field (docs/physics.md 6.1): int (f - M/B) / xi^2 = -M/B^3.

    Slowly varying downwash must give p = (rho U / B) [w - (x/U) w' / (M^2 - 1)]; the classical
    (M^2 - 2)/(M^2 - 1) pitch-damping factor follows from it.
    """
    f_a, f_g, (xi_1, xi_2) = _pressure_fields(mach)
    beta = math.sqrt(mach**2 - 1)
    inner = quad(
        lambda x: (f_a(x) + f_g(x) - mach / beta) / x**2, xi_1, xi_2, epsabs=1e-13, limit=200
    )[0]
    tail = (1.0 - mach / beta) / xi_2  # f = 1 for xi >= xi_2 (zero below xi_1)
    assert inner + tail == pytest.approx(-mach / beta**3, rel=1e-9)


@pytest.mark.parametrize("mach", (1.3, 4.0))
def test_phase_two_closed_forms_against_quadrature_of_pressures(mach):
    """Integrate the pressure fields of docs/physics.md 6.1 numerically (not the closed forms)."""
    f_a, f_g, kinks = _pressure_fields(mach)
    tau_1, tau_2 = phase_boundaries(mach)
    for tau in np.linspace(tau_1, tau_2, 5)[1:-1]:
        z = 2.0 / tau
        pts = [p for p in kinks if p < z]

        def moment(k, field, z=z, pts=pts):
            return quad(lambda x: x**k * field(x), 0.0, z, points=pts, epsabs=1e-13, limit=200)[0]

        s = [moment(k, lambda x: f_a(x) + f_g(x)) for k in range(3)]
        g = [moment(k, f_g) for k in range(2)]
        two_pi = 2 * math.pi
        expected = {
            "Phi_c": 2 * tau / mach * s[0] / two_pi,
            "Phi_cM0": -(tau**2) / mach * s[1] / two_pi,
            "Phi_cMq0": -(tau**3) / (4 * mach) * (z * z * s[0] - s[2]) / two_pi,
            "psi_c": 2 * tau / mach * g[0] / two_pi,
            "psi_cM": (-(tau**2) / mach * g[1] + tau / mach * g[0]) / two_pi,
        }
        # pitch-rate lift: p = rho a q U t F(xi), F the running integral of the plunge field
        expected["Phi_cq0"] = tau**2 / mach * (z * s[0] - s[1]) / two_pi
        for name, value in expected.items():
            assert float(exact_indicial(name, tau, mach)) == pytest.approx(value, abs=1e-9), name


def test_exact_no_floating_point_warnings_and_shapes():
    with np.errstate(all="raise", under="ignore"):
        for mach in (1.0001, 1.05, 2.0, 50.0):
            tau_1, tau_2 = phase_boundaries(mach)
            tau = np.concatenate(
                [np.linspace(0, 2 * tau_2, 401), [tau_1, tau_2], tau_1 + np.array([-1e-15, 1e-15])]
            )
            for name in ALL_NAMES:
                assert np.all(np.isfinite(exact_indicial(name, tau, mach)))
    assert exact_indicial("Phi_c", 1.0, 2.0).shape == ()
    assert exact_indicial("Phi_c", [[0.0, 1.0], [2.0, 3.0]], 2.0).shape == (2, 2)


@pytest.mark.parametrize("bad_mach", (1.0, 0.5, -2.0, float("nan")))
def test_bad_mach_raises_naming_mach(bad_mach):
    for call in (
        lambda: exact_indicial("Phi_c", 1.0, bad_mach),
        lambda: steady_value("Phi_c", bad_mach),
        lambda: initial_value("Phi_c", bad_mach),
        lambda: fit_indicial("Phi_c", bad_mach),
    ):
        with pytest.raises(ValueError, match="mach"):
            call()


def test_unknown_name_and_negative_tau_raise():
    for call in (
        lambda: exact_indicial("Phi_xyz", 1.0, 2.0),
        lambda: steady_value("Phi_xyz", 2.0),
        lambda: fit_indicial("Phi_xyz", 2.0),
        lambda: fit_indicial_group(("Phi_c", "Phi_xyz"), 2.0),
    ):
        with pytest.raises(ValueError, match="Phi_xyz"):
            call()
    with pytest.raises(ValueError, match="tau"):
        exact_indicial("Phi_c", [0.0, -0.1], 2.0)
    with pytest.raises(ValueError, match="n_lags"):
        fit_indicial("Phi_c", 2.0, n_lags=0)
    with pytest.raises(ValueError, match="tau_max"):
        fit_indicial("Phi_c", 2.0, tau_max=-1.0)
    with pytest.raises(ValueError, match="initial_betas"):
        fit_indicial("Phi_c", 2.0, initial_betas=(1.0, 2.0))


# --------------------------------------------------------------------------------------------
# Fits
# --------------------------------------------------------------------------------------------


def test_documented_constraint_values():
    # docs/physics.md 6.1 (fits): consecutive poles at least 1.5 apart, |A_i| <= 5 max|Phi - A0|
    assert MIN_POLE_RATIO == 1.5
    assert AMPLITUDE_BOUND_FACTOR == 5.0


def _check_constraints(fit: IndicialFit, name: str, mach: float, tau_max: float = 40.0):
    assert fit.a0 == pytest.approx(steady_value(name, mach), abs=1e-15)
    assert float(fit(np.inf)) == pytest.approx(steady_value(name, mach), abs=1e-12)
    assert float(fit(0.0)) == pytest.approx(initial_value(name, mach), abs=1e-12)
    betas = np.array(fit.betas)
    assert np.all(betas > 0)
    assert np.all(betas[1:] / betas[:-1] >= MIN_POLE_RATIO * (1 - 1e-12))
    tau = np.linspace(0, tau_max, 20001)
    scale = np.max(np.abs(exact_indicial(name, tau, mach) - fit.a0))
    # the bound uses the maximum on the fit grid, which may differ slightly from this grid's
    assert np.max(np.abs(fit.amplitudes)) <= AMPLITUDE_BOUND_FACTOR * scale * (1 + 1e-3)


@pytest.mark.parametrize("mach", (1.5, 2.0, 2.5, 3.0))
def test_fits_constraints_and_accuracy(mach):
    for name in FUNCTION_NAMES:
        fit = fit_indicial(name, mach)
        assert fit.n_lags == 3 and fit.name == name and fit.mach == mach
        _check_constraints(fit, name, mach)
        # the reported error is the maximum on the window (checked on an independent grid)
        tau = np.linspace(0.0, 40.0, 16001)
        dense = np.max(np.abs(fit(tau) - exact_indicial(name, tau, mach)))
        assert dense <= fit.max_abs_error * 1.02
        assert fit.max_abs_error <= dense * 1.02 + 1e-12
        peak = np.max(np.abs(exact_indicial(name, tau, mach)))
        assert fit.max_rel_error == pytest.approx(fit.max_abs_error / peak, rel=1e-3)
    assert fit_indicial("Phi_c", mach).max_rel_error < 0.03


def test_fit_error_falls_with_number_of_lags():
    errors = [fit_indicial("Phi_c", 2.0, n_lags=n).max_abs_error for n in range(1, 9)]
    for n, fit in enumerate((fit_indicial("Phi_c", 2.0, n_lags=n) for n in range(1, 9)), 1):
        assert fit.n_lags == n
        _check_constraints(fit, "Phi_c", 2.0)
    tail = errors[2:]  # n_lags = 3 .. 8
    assert all(b <= a * 1.02 for a, b in zip(tail, tail[1:], strict=False))
    assert tail[-1] < 0.75 * tail[0]
    assert (
        fit_indicial("Phi_c", 1.5, n_lags=8).max_abs_error
        < fit_indicial("Phi_c", 1.5).max_abs_error
    )


def test_phi_cq_fit_is_phi_cm_fit():
    for mach in (1.5, 2.0):
        q, m = fit_indicial("Phi_cq", mach), fit_indicial("Phi_cM", mach)
        assert q.name == "Phi_cq" and m.name == "Phi_cM"
        assert (q.a0, q.amplitudes, q.betas) == (m.a0, m.amplitudes, m.betas)
        assert (q.max_abs_error, q.max_rel_error) == (m.max_abs_error, m.max_rel_error)


def test_fit_is_cached_and_repeatable():
    assert fit_indicial("psi_c", 2.2) == fit_indicial("psi_c", 2.2)
    assert fit_indicial("psi_c", 2.2) != fit_indicial("psi_c", 2.3)


def test_warm_start_from_neighbouring_mach():
    cold = fit_indicial("Phi_cMq", 2.5)
    neighbour = fit_indicial("Phi_cMq", 2.55)
    warm = fit_indicial("Phi_cMq", 2.5, initial_betas=neighbour.betas)
    _check_constraints(warm, "Phi_cMq", 2.5)
    assert warm.max_abs_error == pytest.approx(cold.max_abs_error, rel=0.05)
    np.testing.assert_allclose(warm.betas, cold.betas, rtol=0.05)


@pytest.mark.parametrize("mach", (1.06, 1.3, math.e, 4.0, 10.0))
def test_fits_work_across_mach_range(mach):
    for name in DISTINCT_FIT_NAMES:
        fit = fit_indicial(name, mach)
        _check_constraints(fit, name, mach)
        # three lags cannot follow the kinks closely (worst: psi_c ramp at M = 10, ~7 %)
        assert fit.max_abs_error < 0.1 * initial_value("Phi_c", mach)


def test_cold_fits_converge_in_a_bounded_number_of_evaluations(monkeypatch):
    """What keeps a cold fit cheap (~1 ms): few residual and Jacobian evaluations.

    The speed itself is printed by ``scripts/bench_model.py`` (cold fit / reference ratio).
    Counted per cold fit, including the lower-order fits that seed its starts; measured at most
    106 residuals and 73 Jacobians on this grid, so twice the budget of the starts and rounds
    fails the test.
    """
    from wing_env.aero import indicial

    counts = {"residual": 0, "jacobian": 0}
    residual, jacobian = indicial._VarPro.residual, indicial._VarPro.jacobian

    def counted_residual(self, u):
        counts["residual"] += 1
        return residual(self, u)

    def counted_jacobian(self, u):
        counts["jacobian"] += 1
        return jacobian(self, u)

    monkeypatch.setattr(indicial._VarPro, "residual", counted_residual)
    monkeypatch.setattr(indicial._VarPro, "jacobian", counted_jacobian)
    machs = np.linspace(1.2, 8.0, 8) + 0.0123  # not used elsewhere: really cold
    for mach in machs:
        for name in DISTINCT_FIT_NAMES:
            counts.update(residual=0, jacobian=0)
            fit = fit_indicial(name, float(mach))
            assert 0 < counts["residual"] <= 150, (name, mach, counts)
            assert 0 < counts["jacobian"] <= 110, (name, mach, counts)
            _check_constraints(fit, name, float(mach))
            assert np.isfinite(fit.max_abs_error)  # accuracy: test_fits_constraints_and_accuracy


@pytest.mark.parametrize("names", [("Phi_c", "Phi_cM"), ("Phi_cq", "Phi_cMq"), ("psi_c", "psi_cM")])
def test_group_fit_shares_poles(names):
    mach = 2.0
    group = fit_indicial_group(names, mach)
    assert isinstance(group, IndicialGroupFit)
    assert group.names == names and group.n_lags == 3
    fits = group.fits()
    assert list(fits) == list(names)
    for name, fit in fits.items():
        assert fit.betas == group.betas
        _check_constraints(fit, name, mach)
        single = fit_indicial(name, mach)
        assert fit.max_abs_error < 3.0 * single.max_abs_error
    with pytest.raises(ValueError, match="Phi_c0"):
        group.fit("Phi_c0")


def test_group_of_one_is_the_single_fit():
    single = fit_indicial("Phi_cMq", 2.0)
    member = fit_indicial_group(("Phi_cMq",), 2.0).fit("Phi_cMq")
    np.testing.assert_allclose(member.betas, single.betas, rtol=1e-8)
    np.testing.assert_allclose(member.amplitudes, single.amplitudes, rtol=1e-6, atol=1e-12)


def test_fit_error_table_rows():
    rows = fit_error_table(2.0, n_lags_values=(3, 4))
    assert len(rows) == 2 * len(DISTINCT_FIT_NAMES)
    assert {r["name"] for r in rows} == set(DISTINCT_FIT_NAMES)
    for row in rows:
        assert set(row) == {"name", "mach", "n_lags", "max_abs_error", "max_rel_error"}
        fit = fit_indicial(row["name"], 2.0, n_lags=row["n_lags"])
        assert row["max_abs_error"] == fit.max_abs_error
        assert row["max_rel_error"] == fit.max_rel_error


def test_indicial_fit_evaluation_and_validation():
    fit = IndicialFit("x", math.nan, 1.0, (-0.2, -0.3), (0.5, 2.0), math.nan, math.nan)
    assert fit.n_lags == 2 and fit.initial_value == pytest.approx(0.5)
    tau = np.array([[0.0, 1.0], [3.0, np.inf]])
    expected = 1.0 - 0.2 * np.exp(-0.5 * tau) - 0.3 * np.exp(-2.0 * tau)
    np.testing.assert_allclose(fit(tau), expected)
    assert fit(tau).shape == (2, 2) and fit(1.0).shape == ()
    h = 1e-6
    assert float(fit.derivative(1.0)) == pytest.approx(
        float((fit(1.0 + h) - fit(1.0 - h)) / (2 * h)), rel=1e-6
    )
    with pytest.raises(ValueError, match="same length"):
        IndicialFit("x", math.nan, 1.0, (-0.2,), (0.5, 2.0), math.nan, math.nan)
    with pytest.raises(ValueError, match="betas"):
        IndicialFit("x", math.nan, 1.0, (-0.2, -0.3), (0.5, -2.0), math.nan, math.nan)


def test_incompressible_references():
    wagner, kussner = wagner_jones(), kussner_sears_sparks()
    assert math.isnan(wagner.mach) and math.isnan(kussner.mach)
    assert float(wagner(0.0)) == pytest.approx(0.5)
    assert float(wagner(np.inf)) == 1.0 and float(kussner(np.inf)) == 1.0
    assert float(kussner(0.0)) == pytest.approx(0.0, abs=1e-15)
    # values of the R. T. Jones and Sears-Sparks formulas (docs/physics.md 6.2), 4 decimals
    assert float(wagner(1.0)) == pytest.approx(0.5942, abs=5e-5)
    assert float(wagner(20.0)) == pytest.approx(0.9328, abs=5e-5)
    assert float(kussner(1.0)) == pytest.approx(0.3770, abs=5e-5)
    assert float(kussner(20.0)) == pytest.approx(0.9629, abs=5e-5)
