"""Extended Galerkin discretisation of the thin-walled beam and its free-vibration modes.

The fields over eta = y/L in [0, 1] are expanded as w0 = Psi_w^T q_w, phi = Psi_phi^T q_phi and
(shearable models) theta_x = Psi_x^T q_x. The shape functions satisfy only the geometric root
conditions (Eq. 24a / 26a; for warping restraint also phi'(0) = 0): eta^k P_j(2 eta - 1) with
shifted Legendre polynomials P_j, j = 0..N-1, which span exactly the paper's monomials
eta^k..eta^(k+N-1) but stay well conditioned for N up to 20. For this self-adjoint problem the
EGM (Galerkin plus natural-boundary residuals) equals Rayleigh-Ritz on the energies of
``SectionProperties``, so K and M are symmetric.

Sign conventions: w0 up, phi nose-up about +y, theta_x about +x (theta_x = -w0' without shear).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.polynomial import Legendre
from scipy import linalg

from wing_env.config_core import ConfigError
from wing_env.structure.section import SectionProperties

__all__ = ["BeamModel", "FieldMatrices", "beam_model", "field_matrices"]

StructuralModel = Literal["WR+TS", "WR+NTS", "FW+TS", "FW+NTS"]


def _basis(n: int, power: int) -> list[Legendre]:
    """eta^power * P_j(2 eta - 1), j = 0..n-1, as Legendre series on [0, 1]."""
    eta = Legendre([0.5, 0.5], domain=[0.0, 1.0])
    factor = eta**power
    return [factor * Legendre.basis(j, domain=[0.0, 1.0]) for j in range(n)]


def _evaluate(funcs: list[Legendre], eta: np.ndarray, order: int) -> np.ndarray:
    """Matrix (len(eta), len(funcs)) of d^order f / d eta^order."""
    return np.column_stack([f.deriv(order)(eta) if order else f(eta) for f in funcs])


@dataclass(frozen=True)
class FieldMatrices:
    """Maps from the modal coordinates to the fields at given stations eta.

    Each array has shape (len(eta), m) and gives the field per unit modal coordinate:
    ``w`` [m], ``w_y`` = dw0/dy [-], ``phi`` [rad], ``phi_y`` = dphi/dy [1/m], ``theta_x``
    [rad], and for the root loads ``bending_moment`` and ``torque`` [N m] (mode-displacement
    method, positive for upward bending / nose-up twisting of the outboard part).
    """

    eta: np.ndarray
    w: np.ndarray
    w_y: np.ndarray
    phi: np.ndarray
    phi_y: np.ndarray
    theta_x: np.ndarray
    bending_moment: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True)
class BeamModel:
    """Discretised beam: stiffness, mass, modes and the shape functions.

    Attributes
    ----------
    model : str
        Variant ``WR+TS`` | ``WR+NTS`` | ``FW+TS`` | ``FW+NTS``.
    section : SectionProperties
        The section stiffness and inertia used.
    semispan : float
        L [m].
    K, M : ndarray
        Stiffness and mass matrices in the shape-function coordinates (SI, symmetric).
    frequencies_hz : ndarray, shape (m,)
        Natural frequencies of the kept modes [Hz].
    omega : ndarray, shape (m,)
        Circular frequencies [rad/s].
    modes : ndarray, shape (n_dof, m)
        Mode shapes Theta normalised so that Theta^T M Theta = modal_mass I.
    modal_mass : float
        Reference mass b1 L (2b)^2 [kg m^2]; makes the modal coordinates of the order of the
        tip deflection in chords (w/2b).
    n_shape : int
        Shape functions per field N.
    """

    model: StructuralModel
    section: SectionProperties
    semispan: float
    K: np.ndarray
    M: np.ndarray
    frequencies_hz: np.ndarray
    omega: np.ndarray
    modes: np.ndarray
    modal_mass: float
    n_shape: int

    @property
    def n_modes(self) -> int:
        """Number of kept modes m."""
        return self.modes.shape[1]

    @property
    def shearable(self) -> bool:
        """True for the transverse-shear (TS) variants."""
        return self.model.endswith("+TS")

    @property
    def warping_restrained(self) -> bool:
        """True for the warping-restraint (WR) variants."""
        return self.model.startswith("WR")

    def bases(self) -> dict[str, list[Legendre]]:
        """Shape functions of each field (``w``, ``phi`` and, if shearable, ``x``)."""
        return _field_bases(self.model, self.n_shape)


def _field_bases(model: str, n: int) -> dict[str, list[Legendre]]:
    wr = model.startswith("WR")
    ts = model.endswith("+TS")
    bases = {"w": _basis(n, 1 if ts else 2), "phi": _basis(n, 2 if wr else 1)}
    if ts:
        bases["x"] = _basis(n, 1)
    return bases


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


@functools.lru_cache(maxsize=256)
def _eta_blocks(model: str, n: int, eta: tuple[float, ...]) -> dict[str, np.ndarray]:
    """Field rows over all dofs at eta with eta-derivatives (cached; read-only arrays)."""
    bases = _field_bases(model, n)
    names = list(bases)
    n_dof = n * len(names)
    x = np.asarray(eta)
    out: dict[str, np.ndarray] = {}
    for k, name in enumerate(names):
        for order in range(4):
            row = np.zeros((x.size, n_dof))
            row[:, k * n : (k + 1) * n] = _evaluate(bases[name], x, order)
            row.setflags(write=False)
            out[f"{name}{order}"] = row
    return out


def _blocks(model: str, n: int, eta: np.ndarray, L: float) -> dict[str, np.ndarray]:
    """Field rows over all dofs at eta: values and y-derivatives (1/L per eta-derivative)."""
    rows = _eta_blocks(model, n, tuple(float(e) for e in np.ravel(eta)))
    return {key: val / L ** int(key[-1]) for key, val in rows.items()}


def beam_model(
    section: SectionProperties,
    semispan: float,
    model: StructuralModel,
    n_shape: int,
    n_modes: int,
) -> BeamModel:
    """Assemble K and M (Rayleigh-Ritz = EGM here) and solve the free-vibration problem.

    Parameters
    ----------
    section : SectionProperties
        Stiffness and inertia per unit span.
    semispan : float
        L [m].
    model : {"WR+TS", "WR+NTS", "FW+TS", "FW+NTS"}
        FW drops the warping terms a56, a66 and I_w (and the root condition phi'(0) = 0);
        NTS sets theta_x = -w0' (a55 -> infinity) and keeps the rotary inertia as I_r w0_t'^2.
    n_shape : int
        Shape functions per field N.
    n_modes : int
        Modes kept m.

    Returns
    -------
    BeamModel
        Matrices, natural frequencies and mass-normalised modes.

    Raises
    ------
    ValueError
        If the discretised problem is not positive definite.
    """
    L = semispan
    wr = model.startswith("WR")
    ts = model.endswith("+TS")
    eta, wq = _gauss(2 * n_shape + 8)
    f = _blocks(model, n_shape, eta, L)
    weight = L * wq

    def form(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a * weight[:, None]).T @ b

    def sym(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        m = form(a, b)
        return m + m.T

    s = section
    a56 = s.a56 if wr else 0.0
    a66 = s.a66 if wr else 0.0
    i_w = s.warping_inertia if wr else 0.0
    phi1, phi2 = f["phi1"], f["phi2"]
    if ts:
        if not math.isfinite(s.a55):
            raise ValueError(f"structure.model = {model}: needs a finite shear stiffness a55")
        kappa = f["x1"]
        gamma = f["w1"] + f["x0"]
        K = (
            s.a33 * form(kappa, kappa)
            + s.a37 * sym(kappa, phi1)
            + s.a55 * form(gamma, gamma)
            + a56 * sym(gamma, phi2)
            + a66 * form(phi2, phi2)
            + s.a77 * form(phi1, phi1)
        )
        M = (
            s.mass_per_length * form(f["w0"], f["w0"])
            - s.static_unbalance * sym(f["w0"], f["phi0"])
            + s.polar_inertia * form(f["phi0"], f["phi0"])
            + s.rotary_inertia * form(f["x0"], f["x0"])
            + i_w * form(phi1, phi1)
        )
    else:
        curv = f["w2"]
        K = (
            s.a33 * form(curv, curv)
            - s.a37 * sym(curv, phi1)
            + a66 * form(phi2, phi2)
            + s.a77 * form(phi1, phi1)
        )
        M = (
            s.mass_per_length * form(f["w0"], f["w0"])
            - s.static_unbalance * sym(f["w0"], f["phi0"])
            + s.polar_inertia * form(f["phi0"], f["phi0"])
            + s.rotary_inertia * form(f["w1"], f["w1"])
            + i_w * form(phi1, phi1)
        )
    K = 0.5 * (K + K.T)
    M = 0.5 * (M + M.T)
    # A valid but degenerate input (e.g. a section 1e-300 m deep) gives matrices that are not
    # positive definite in floating point: a user error (ConfigError), not a library bug.
    try:
        w2, vec = linalg.eigh(K, M, subset_by_index=[0, n_modes - 1])
    except linalg.LinAlgError:
        raise ConfigError(
            f"structure.model = {model}, n_shape = {n_shape}: the section and material values "
            "give a mass or stiffness matrix that is not positive definite in floating point "
            "(degenerate dimensions or stiffness ratios)"
        ) from None
    if w2.shape[0] != n_modes or not (np.all(np.isfinite(w2)) and np.all(np.isfinite(vec))):
        raise ConfigError(
            f"structure.n_modes = {n_modes}: the section and material values give "
            f"{w2.shape[0]} finite modes in floating point (degenerate mass or stiffness values)"
        )
    if np.any(w2 <= 0):
        raise ConfigError(
            f"structure.model = {model}: non-positive stiffness eigenvalue {w2.min():.3g} "
            "(degenerate section or material values)"
        )
    modal_mass = s.mass_per_length * L * (2.0 * s.semichord) ** 2
    vec = vec * math.sqrt(modal_mass)  # eigh returns M-orthonormal vectors
    # Sign convention: each mode's largest tip component positive (reproducible shapes).
    tip = field_rows(model, n_shape, L, np.array([1.0]))
    tip_vals = np.vstack([tip["w"], tip["phi"]]) @ vec
    for j in range(vec.shape[1]):
        k = int(np.argmax(np.abs(tip_vals[:, j])))
        if tip_vals[k, j] < 0:
            vec[:, j] = -vec[:, j]
    omega = np.sqrt(w2)
    return BeamModel(
        model=model,
        section=section,
        semispan=L,
        K=K,
        M=M,
        frequencies_hz=omega / (2.0 * math.pi),
        omega=omega,
        modes=vec,
        modal_mass=modal_mass,
        n_shape=n_shape,
    )


def field_rows(model: str, n_shape: int, semispan: float, eta: np.ndarray) -> dict[str, np.ndarray]:
    """Rows over the shape-function dofs giving the fields at eta (see :class:`FieldMatrices`).

    Returns a dict with ``w``, ``w_y``, ``w_yy``, ``phi``, ``phi_y``, ``phi_yy``, ``phi_yyy``,
    ``theta_x`` and ``theta_x_y``, each of shape (len(eta), n_dof).
    """
    f = _blocks(model, n_shape, np.asarray(eta, dtype=float), semispan)
    ts = model.endswith("+TS")
    return {
        "w": f["w0"],
        "w_y": f["w1"],
        "w_yy": f["w2"],
        "w_yyy": f["w3"],
        "phi": f["phi0"],
        "phi_y": f["phi1"],
        "phi_yy": f["phi2"],
        "phi_yyy": f["phi3"],
        "theta_x": f["x0"] if ts else -f["w1"],
        "theta_x_y": f["x1"] if ts else -f["w2"],
    }


def field_matrices(beam: BeamModel, eta: np.ndarray) -> FieldMatrices:
    """Fields per unit modal coordinate at the stations eta.

    Root loads (mode-displacement method): bending moment M_b = -(a33 theta_x' + a37 phi'),
    torque T = a77 phi' + a37 theta_x' - a66 phi''' - a56 (w0'' + theta_x') (WR+TS natural
    boundary terms of Eq. 24b; the warping terms vanish for FW).
    """
    eta = np.atleast_1d(np.asarray(eta, dtype=float))
    r = field_rows(beam.model, beam.n_shape, beam.semispan, eta)
    s = beam.section
    wr = beam.warping_restrained
    a56 = s.a56 if (wr and beam.shearable) else 0.0
    a66 = s.a66 if wr else 0.0
    bending = -(s.a33 * r["theta_x_y"] + s.a37 * r["phi_y"])
    torque = s.a77 * r["phi_y"] + s.a37 * r["theta_x_y"] - a66 * r["phi_yyy"]
    if beam.shearable:
        torque = torque - a56 * (r["w_yy"] + r["theta_x_y"])
    V = beam.modes
    return FieldMatrices(
        eta=eta,
        w=r["w"] @ V,
        w_y=r["w_y"] @ V,
        phi=r["phi"] @ V,
        phi_y=r["phi_y"] @ V,
        theta_x=r["theta_x"] @ V,
        bending_moment=bending @ V,
        torque=torque @ V,
    )
