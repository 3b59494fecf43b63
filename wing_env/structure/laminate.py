"""Classical lamination theory for the wall laminate: ply -> Q-bar(theta) -> A, B, D, shear.

Wall axes (docs/physics.md §1): index 1 = s (contour, hoop), 2 = y (span), 6 = sy; transverse
shear 4 = (y, n) and 5 = (s, n). The ply angle theta is measured in the wall plane from +s
toward +y, so theta = 90 deg puts the fibres along the span. Plies are stacked in n from -h/2
(inner face) to +h/2 (outer face).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Laminate", "Ply", "laminate", "ply_stiffness", "rotated_stiffness"]


@dataclass(frozen=True)
class Ply:
    """One orthotropic ply.

    Parameters
    ----------
    E11, E22 : float
        Fibre-direction and transverse moduli [Pa].
    G12, G13, G23 : float
        Shear moduli [Pa].
    nu12 : float
        Major Poisson ratio [-].
    rho : float
        Density [kg/m^3].
    thickness : float
        Ply thickness [m].
    angle : float
        Fibre angle from +s toward +y [rad].
    """

    E11: float
    E22: float
    G12: float
    G13: float
    G23: float
    nu12: float
    rho: float
    thickness: float
    angle: float


@dataclass(frozen=True)
class Laminate:
    """Through-thickness integrated stiffness and mass of a wall laminate.

    Attributes
    ----------
    A, B, D : ndarray, shape (3, 3)
        Membrane [N/m], coupling [N] and bending [N m] stiffness in the order (s, y, sy).
    shear : ndarray, shape (2, 2)
        Transverse shear stiffness [[A44, A45], [A45, A55]] [N/m].
    m0, m2 : float
        Mass moments (integral of rho and rho n^2 over n) [kg/m^2], [kg].
    thickness : float
        Total thickness h [m].
    """

    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    shear: np.ndarray
    m0: float
    m2: float
    thickness: float


def ply_stiffness(ply: Ply) -> tuple[np.ndarray, np.ndarray]:
    """Plane-stress stiffness in material axes.

    Returns
    -------
    Q : ndarray, shape (3, 3)
        [[Q11, Q12, 0], [Q12, Q22, 0], [0, 0, Q66]] [Pa].
    Qs : ndarray, shape (2,)
        Transverse shear stiffnesses (Q44, Q55) = (G23, G13) [Pa].
    """
    nu21 = ply.nu12 * ply.E22 / ply.E11
    delta = 1.0 - ply.nu12 * nu21
    q11 = ply.E11 / delta
    q22 = ply.E22 / delta
    q12 = ply.nu12 * ply.E22 / delta
    Q = np.array([[q11, q12, 0.0], [q12, q22, 0.0], [0.0, 0.0, ply.G12]])
    return Q, np.array([ply.G23, ply.G13])


def rotated_stiffness(ply: Ply) -> tuple[np.ndarray, np.ndarray]:
    """Transformed reduced stiffness Q-bar(theta) in wall axes (s, y, sy) and transverse shear.

    Returns
    -------
    Qbar : ndarray, shape (3, 3)
        In-plane stiffness [Pa], order (s, y, sy).
    Qbar_s : ndarray, shape (2, 2)
        [[Q44, Q45], [Q45, Q55]] [Pa] with 4 = (y, n), 5 = (s, n).
    """
    Q, (g23, g13) = ply_stiffness(ply)
    q11, q12, q22, q66 = Q[0, 0], Q[0, 1], Q[1, 1], Q[2, 2]
    c, s = math.cos(ply.angle), math.sin(ply.angle)
    c2, s2 = c * c, s * s
    qb11 = q11 * c2 * c2 + 2 * (q12 + 2 * q66) * s2 * c2 + q22 * s2 * s2
    qb22 = q11 * s2 * s2 + 2 * (q12 + 2 * q66) * s2 * c2 + q22 * c2 * c2
    qb12 = (q11 + q22 - 4 * q66) * s2 * c2 + q12 * (s2 * s2 + c2 * c2)
    qb66 = (q11 + q22 - 2 * q12 - 2 * q66) * s2 * c2 + q66 * (s2 * s2 + c2 * c2)
    qb16 = (q11 - q12 - 2 * q66) * s * c2 * c + (q12 - q22 + 2 * q66) * s2 * s * c
    qb26 = (q11 - q12 - 2 * q66) * s2 * s * c + (q12 - q22 + 2 * q66) * s * c2 * c
    Qbar = np.array([[qb11, qb12, qb16], [qb12, qb22, qb26], [qb16, qb26, qb66]])
    q44 = g23 * c2 + g13 * s2
    q55 = g13 * c2 + g23 * s2
    q45 = (g13 - g23) * c * s
    return Qbar, np.array([[q44, q45], [q45, q55]])


def laminate(plies: tuple[Ply, ...]) -> Laminate:
    """Integrate the ply stiffnesses through the thickness (inner face first).

    Parameters
    ----------
    plies : tuple of Ply
        Stacking sequence from the inner face (n = -h/2) outward.

    Returns
    -------
    Laminate
        A, B, D, transverse shear and mass moments.
    """
    if not plies:
        raise ValueError("plies: at least one ply is required")
    h = sum(p.thickness for p in plies)
    A = np.zeros((3, 3))
    B = np.zeros((3, 3))
    D = np.zeros((3, 3))
    S = np.zeros((2, 2))
    m0 = m2 = 0.0
    n_lo = -0.5 * h
    for ply in plies:
        n_hi = n_lo + ply.thickness
        Qbar, Qs = rotated_stiffness(ply)
        d1 = n_hi - n_lo
        d2 = (n_hi**2 - n_lo**2) / 2.0
        d3 = (n_hi**3 - n_lo**3) / 3.0
        A += Qbar * d1
        B += Qbar * d2
        D += Qbar * d3
        S += Qs * d1
        m0 += ply.rho * d1
        m2 += ply.rho * d3
        n_lo = n_hi
    return Laminate(A=A, B=B, D=D, shear=S, m0=m0, m2=m2, thickness=h)
