"""Static divergence at the edges: zero coupling, one-sided divergence, absurd densities."""

import math

import numpy as np
import pytest

from wing_env.config import ConfigError, WingConfig
from wing_env.model.stability import (
    COUPLING_RTOL,
    DIVERGENCE_STATUSES,
    _upper_lower_roots,
    bending_torsion_uncoupled,
)
from wing_env.pipeline import build_beam, build_continuous, build_section, static_divergence
from wing_env.report.tables import divergence_table


def _div(**updates):
    return static_divergence(WingConfig().with_updates(updates))


@pytest.mark.parametrize("theta", [0.0, 90.0, 180.0, -90.0])
@pytest.mark.parametrize("model", ["WR+TS", "WR+NTS", "FW+TS"])
def test_uncoupled_unswept_wing_does_not_diverge(theta, model):
    res = _div(**{"wing.ply_angle_deg": theta, "structure.model": model})
    assert res.status == "no_divergence"
    assert res.divergence_mach is None and res.lower_root_mach is None


@pytest.mark.parametrize("theta", [0.0, 90.0, 180.0])
def test_round_off_coupling_is_below_the_tolerance(theta):
    beam = build_beam(WingConfig().with_updates({"wing.ply_angle_deg": theta}))
    assert bending_torsion_uncoupled(beam)
    s = beam.section
    assert abs(s.a37) / math.sqrt(s.a33 * s.a77) < 1e-3 * COUPLING_RTOL


def test_small_genuine_coupling_is_kept():
    """A real (tiny) coupling is not snapped: 1e-3 deg still gives a (huge) divergence root."""
    beam = build_beam(WingConfig().with_updates({"wing.ply_angle_deg": 1e-3}))
    assert not bending_torsion_uncoupled(beam)
    res = static_divergence(WingConfig().with_updates({"wing.ply_angle_deg": 1e-3}))
    assert res.status == "diverges" and res.divergence_mach > 1e4


def test_0_and_180_deg_are_the_same_lay_up():
    s0 = build_section(WingConfig().with_updates({"wing.ply_angle_deg": 0.0}))
    s180 = build_section(WingConfig().with_updates({"wing.ply_angle_deg": 180.0}))
    assert s0 == s180
    for updates in (
        {},
        {"aero.theory": "incompressible"},
        {"wing.sweep_deg": -30.0},
        {"wing.sweep_deg": 20.0, "aero.sweep_kinematics": "effective"},
    ):
        a = _div(**{"wing.ply_angle_deg": 0.0, **updates})
        b = _div(**{"wing.ply_angle_deg": 180.0, **updates})
        assert a == b, updates


def test_uncoupled_torsional_divergence_is_still_found():
    """Incompressible: the aerodynamic centre at c/4 ahead of the elastic axis diverges the
    uncoupled wing in torsion, q_D = GJ-type stiffness / (e c L_a): decoupling must keep it."""
    res = _div(**{"wing.ply_angle_deg": 0.0, "aero.theory": "incompressible"})
    assert res.status == "diverges"
    # Same result from the full (coupled-form) modal problem with the ply 1e-5 deg away.
    ref = _div(**{"wing.ply_angle_deg": 1e-5, "aero.theory": "incompressible"})
    assert res.divergence_speed_m_s == pytest.approx(ref.divergence_speed_m_s, rel=1e-6)


def test_diverged_below_a_lower_root_is_reported():
    updates = {
        "wing.ply_angle_deg": 175.2,
        "wing.aspect_ratio": 7.29,
        "wing.sweep_deg": -30.0,
        "aero.sweep_kinematics": "effective",
    }
    res = _div(**updates)
    assert res.status == "diverged_below_lower_root"
    assert res.divergence_mach is None
    assert res.lower_root_mach > math.sqrt(2.0)
    # The dynamic plant agrees: a real eigenvalue in the right half-plane just below the root,
    # none just above it.
    cfg = WingConfig().with_updates(updates)

    def max_real(mach):
        eig = np.linalg.eigvals(build_continuous(cfg, mach=mach).A)
        real = eig[np.abs(eig.imag) < 1e-9]
        return real.real.max()

    assert max_real(0.98 * res.lower_root_mach) > 0
    assert max_real(1.02 * res.lower_root_mach) < 0


def test_divergence_table_shows_the_lower_root():
    cfg = WingConfig().with_updates({"wing.sweep_deg": -30.0, "aero.sweep_kinematics": "effective"})
    rows = divergence_table(cfg, [175.2], [7.29], ["WR+TS"], [-30.0])
    (row,) = rows
    assert row["status"] == "diverged_below_lower_root"
    assert row["lower_root_mach"] > math.sqrt(2.0)


def test_roots_do_not_overflow():
    m_up, m_low = _upper_lower_roots(1e300)
    assert m_up == pytest.approx(1e300, rel=1e-12) and m_low == pytest.approx(1.0)
    m_up, m_low = _upper_lower_roots(3.0)
    for m in (m_up, m_low):
        assert m**2 / math.sqrt(m**2 - 1) == pytest.approx(3.0, rel=1e-12)


def test_tiny_density_gives_a_finite_result():
    res = _div(**{"flight.air_density": 1e-300})
    assert res.status == "diverges"
    ref = _div()
    # M_D ~ C_D for large C_D, and C_D scales as 1/rho
    c_ref = ref.divergence_mach**2 / math.sqrt(ref.divergence_mach**2 - 1)
    assert res.divergence_mach == pytest.approx(c_ref * 1.225 / 1e-300, rel=1e-9)
    assert all(
        v is not None and math.isfinite(v)
        for v in (res.divergence_dynamic_pressure_pa, res.divergence_speed_m_s)
    )


@pytest.mark.parametrize("rho", [1e-306, 5e-324])
def test_density_beyond_float_range_is_a_one_line_error(rho):
    with pytest.raises(ConfigError, match="flight.air_density") as exc:
        _div(**{"flight.air_density": rho})
    assert "\n" not in str(exc.value)


def test_statuses_listed():
    assert set(DIVERGENCE_STATUSES) == {
        "diverges",
        "no_divergence",
        "diverged_throughout_supersonic",
        "diverged_below_lower_root",
    }
    assert np.isfinite(COUPLING_RTOL) and 1e-10 < COUPLING_RTOL < 1e-6
