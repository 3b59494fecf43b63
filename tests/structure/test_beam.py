import dataclasses
import math

import numpy as np
import pytest
from scipy import linalg, optimize

from wing_env.structure.beam import beam_model, field_matrices
from wing_env.structure.section import WallMaterial, biconvex_midline, cas_section_properties

PAPER = dict(E11=206.8e9, E22=5.17e9, G12=3.10e9, G13=2.55e9, G23=2.55e9, nu12=0.25, rho=1528.0)
L = 6 * 0.3785


def section(theta):
    wall = WallMaterial(**PAPER, wall_thickness=0.0203, n_plies=6, ply_angle=math.radians(theta))
    return cas_section_properties(wall, biconvex_midline(0.757, 0.0997))


def shooting_frequencies(F_of_omega, root_free, tip_rows, omegas):
    """Exact frequencies of a constant-coefficient ODE y' = F y by shooting with expm."""

    def det(w):
        Y = linalg.expm(F_of_omega(w) * L)[:, root_free]
        return np.linalg.det(tip_rows(w) @ Y)

    vals = np.array([det(w) for w in omegas])
    roots = []
    for k in range(1, omegas.size):
        if np.sign(vals[k - 1]) != np.sign(vals[k]):
            roots.append(optimize.brentq(det, omegas[k - 1], omegas[k], xtol=1e-10))
    return np.array(roots) / (2 * math.pi)


def test_uncoupled_euler_bernoulli_and_st_venant_exact():
    s = dataclasses.replace(section(90.0), rotary_inertia=0.0)
    assert abs(s.a37) < 1e-6 * s.a33
    beam = beam_model(s, L, "FW+NTS", 8, 4)
    f = np.sort(beam.frequencies_hz)
    eb = [1.8751040687, 4.6940911330]
    bend = [(x / L) ** 2 * math.sqrt(s.a33 / s.mass_per_length) / (2 * math.pi) for x in eb]
    tors = [
        (2 * n - 1) * math.pi / (2 * L) * math.sqrt(s.a77 / s.polar_inertia) / (2 * math.pi)
        for n in (1, 2, 3)
    ]
    expected = np.sort(bend + tors)[:4]
    np.testing.assert_allclose(f, expected, rtol=2e-4)


def test_uncoupled_timoshenko_exact():
    s = section(90.0)
    beam = beam_model(s, L, "FW+TS", 10, 6)
    EI, kGA, m, Ir = s.a33, s.a55, s.mass_per_length, s.rotary_inertia

    def F(w):  # y = [w, w', th, th']
        return np.array(
            [
                [0, 1, 0, 0],
                [-(w**2) * m / kGA, 0, 0, -1],
                [0, 0, 0, 1],
                [0, kGA / EI, (kGA - w**2 * Ir) / EI, 0],
            ]
        )

    tip = lambda w: np.array([[0, 1, 1, 0], [0, 0, 0, 1.0]])  # noqa: E731  w'+th = 0, th' = 0
    exact = shooting_frequencies(F, [1, 3], tip, np.linspace(50, 1500, 600))[:2]
    nearest = [beam.frequencies_hz[np.argmin(np.abs(beam.frequencies_hz - e))] for e in exact]
    np.testing.assert_allclose(nearest, exact, rtol=1e-4)


def test_uncoupled_vlasov_torsion_exact():
    s = section(90.0)
    beam = beam_model(s, L, "WR+NTS", 10, 6)
    EG, GJ, Ip, Iw = s.a66, s.a77, s.polar_inertia, s.warping_inertia

    def F(w):  # y = [phi, phi', phi'', phi''']
        return np.array(
            [
                [0, 1, 0, 0],
                [0, 0, 1, 0],
                [0, 0, 0, 1],
                [w**2 * Ip / EG, 0, (GJ - w**2 * Iw) / EG, 0],
            ]
        )

    def tip(w):
        return np.array([[0, 0, 1, 0], [0, GJ - w**2 * Iw, 0, -EG]])

    exact = shooting_frequencies(F, [2, 3], tip, np.linspace(50, 1600, 800))[:2]
    nearest = [beam.frequencies_hz[np.argmin(np.abs(beam.frequencies_hz - e))] for e in exact]
    np.testing.assert_allclose(nearest, exact, rtol=1e-4)
    # warping restraint stiffens torsion above the free-warping St-Venant value
    assert exact[0] > 1.1 * (math.sqrt(GJ / Ip) / (4 * L))


def test_reference_frequencies_45deg():
    f = beam_model(section(45.0), L, "WR+TS", 7, 4).frequencies_hz
    np.testing.assert_allclose(f, [10.12, 59.71, 77.54, 160.90], rtol=1e-3)


@pytest.mark.parametrize("model", ["WR+TS", "WR+NTS", "FW+TS", "FW+NTS"])
def test_high_order_basis_stays_positive_definite_and_converged(model):
    s = section(45.0)
    f12 = beam_model(s, L, model, 12, 5).frequencies_hz
    f16 = beam_model(s, L, model, 16, 5).frequencies_hz
    np.testing.assert_allclose(f12, f16, rtol=1e-4)
    b = beam_model(s, L, model, 20, 5)
    assert np.all(np.linalg.eigvalsh(b.M) > 0)


def test_modes_are_mass_normalised_and_symmetric():
    b = beam_model(section(45.0), L, "WR+TS", 7, 5)
    np.testing.assert_allclose(b.K, b.K.T, rtol=0, atol=1e-9 * np.abs(b.K).max())
    G = b.modes.T @ b.M @ b.modes
    np.testing.assert_allclose(G, b.modal_mass * np.eye(5), atol=1e-9 * b.modal_mass)


def test_root_boundary_conditions_and_tip_fields():
    b = beam_model(section(45.0), L, "WR+TS", 7, 5)
    root = field_matrices(b, np.array([0.0]))
    assert np.allclose(root.w, 0) and np.allclose(root.phi, 0) and np.allclose(root.theta_x, 0)
    assert np.allclose(root.phi_y, 0)  # warping restrained at the root
    fw = beam_model(section(45.0), L, "FW+TS", 7, 5)
    assert not np.allclose(field_matrices(fw, np.array([0.0])).phi_y, 0)
