"""Turbulence shaping filters (Dryden, von Karman) and their exact discrete sample.

:func:`shaping_filter` gives a continuous filter whose output, driven by unit white noise, has
the vertical gust spectrum; :func:`discretize_filter` samples it with a zero-order hold and
scales the held noise so that the discrete output variance is exactly sigma_w^2 (used by
:class:`~wing_env.envs.events.Turbulence` events and the augmented plant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, solve_discrete_lyapunov

from wing_env.envs.scenario import TurbulenceSpectrum

__all__ = [
    "DRYDEN_DEN",
    "DRYDEN_NUM",
    "VON_KARMAN_DEN",
    "VON_KARMAN_NUM",
    "DiscreteFilter",
    "ShapingFilter",
    "discretize_filter",
    "dryden_psd",
    "filter_psd",
    "shaping_filter",
    "von_karman_psd",
]

#: Rational (3rd-order) fit of the von Karman vertical spectrum in s T, T = L_w / V (within 1 %
#: of the spectrum for L_w omega / V <= 1, 5 % up to 10):
#: H(s) = (1 + 2.7478 sT + 0.3398 (sT)^2) / (1 + 2.9958 sT + 1.9754 (sT)^2 + 0.1539 (sT)^3).
VON_KARMAN_NUM = (1.0, 2.7478, 0.3398)
VON_KARMAN_DEN = (1.0, 2.9958, 1.9754, 0.1539)
#: Dryden vertical: H(s) = (1 + sqrt(3) sT) / (1 + sT)^2.
DRYDEN_NUM = (1.0, math.sqrt(3.0))
DRYDEN_DEN = (1.0, 2.0, 1.0)


@dataclass(frozen=True)
class ShapingFilter:
    """Continuous shaping filter x' = A x + B n, w_G = C x (time in seconds, unit DC gain).

    The filter has the shape of the spectrum only: its noise input is scaled afterwards so that
    the sampled output has variance sigma_w^2 (:func:`discretize_filter`). States are
    controllable-canonical in the dimensionless time t/T (T = L_w / V), so each state is of the
    order of w_G.

    Attributes
    ----------
    spectrum : str
        ``dryden`` or ``von_karman``.
    length_scale : float
        L_w [m].
    speed : float
        Speed through the frozen turbulence V [m/s].
    A, B, C : ndarray
        (n, n) [1/s], (n, 1) [1/s], (1, n) [-].
    """

    spectrum: TurbulenceSpectrum
    length_scale: float
    speed: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    @property
    def n_states(self) -> int:
        """Filter order."""
        return self.A.shape[0]

    @property
    def time_constant(self) -> float:
        """T = L_w / V [s]."""
        return self.length_scale / self.speed


def shaping_filter(
    spectrum: TurbulenceSpectrum, length_scale: float, speed: float
) -> ShapingFilter:
    """Dryden (2nd-order) or von Karman (3rd-order rational fit) vertical-gust filter.

    Parameters
    ----------
    spectrum : {"dryden", "von_karman"}
        Spectrum.
    length_scale : float
        L_w [m].
    speed : float
        Flight speed through the turbulence V [m/s].

    Returns
    -------
    ShapingFilter
        Controllable-canonical realisation with |H(0)| = 1.
    """
    if spectrum == "dryden":
        num, den = DRYDEN_NUM, DRYDEN_DEN
    elif spectrum == "von_karman":
        num, den = VON_KARMAN_NUM, VON_KARMAN_DEN
    else:
        raise ValueError(f"spectrum = {spectrum!r}: allowed dryden, von_karman")
    if not (length_scale > 0 and speed > 0):
        raise ValueError(f"length_scale = {length_scale}, speed = {speed}: must be > 0")
    T = length_scale / speed
    n = len(den) - 1
    lead = den[-1]
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -np.asarray(den[:-1]) / lead
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0 / lead
    C = np.zeros((1, n))
    C[0, : len(num)] = num
    return ShapingFilter(spectrum, float(length_scale), float(speed), A / T, B / T, C)


@dataclass(frozen=True)
class DiscreteFilter:
    """The shaping filter sampled with a zero-order-held noise of unit variance per sigma_w.

    x_f[k+1] = Phi x_f[k] + Gamma (sigma_w e_k), e_k ~ N(0, 1), w_G = C x_f; the stationary
    variance of w_G is sigma_w^2 exactly.

    Attributes
    ----------
    Phi : ndarray (n, n)
        exp(A dt).
    Gamma : ndarray (n, 1)
        ZOH noise input, already scaled by ``gain``.
    C : ndarray (1, n)
        Output row.
    gain : float
        Noise gain applied to the filter's B.
    covariance : ndarray (n, n)
        Stationary state covariance per unit sigma_w^2.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    gain: float
    covariance: np.ndarray


def discretize_filter(filt: ShapingFilter, dt: float) -> DiscreteFilter:
    """Sample the filter exactly (ZOH noise) and scale the noise to the right variance.

    Parameters
    ----------
    filt : ShapingFilter
        Continuous filter.
    dt : float
        Step [s].

    Returns
    -------
    DiscreteFilter
        With C P C^T = 1 for the stationary covariance P per unit sigma_w^2.
    """
    n = filt.n_states
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = filt.A
    M[:n, n:] = filt.B
    E = expm(M * dt)
    Phi, G = E[:n, :n], E[:n, n:]
    P = solve_discrete_lyapunov(Phi, G @ G.T)
    gain = 1.0 / math.sqrt(float((filt.C @ P @ filt.C.T)[0, 0]))
    return DiscreteFilter(Phi, G * gain, filt.C, gain, P * gain**2)


def filter_psd(filt: ShapingFilter, omega: np.ndarray) -> np.ndarray:
    """|H(i omega)|^2 of the filter (shape only, unit at omega = 0) [-]."""
    n = filt.n_states
    out = np.empty(len(omega))
    for k, w in enumerate(np.asarray(omega, dtype=float)):
        h = filt.C @ np.linalg.solve(1j * w * np.eye(n) - filt.A, filt.B)
        out[k] = float(abs(h[0, 0]) ** 2)
    return out / float((filt.C @ np.linalg.solve(-filt.A, filt.B))[0, 0]) ** 2


def dryden_psd(omega: np.ndarray, length_scale: float, speed: float) -> np.ndarray:
    """Dryden vertical spectrum shape (1 + 3 x^2) / (1 + x^2)^2, x = L omega / V [-]."""
    x = np.asarray(omega) * length_scale / speed
    return (1 + 3 * x**2) / (1 + x**2) ** 2


def von_karman_psd(omega: np.ndarray, length_scale: float, speed: float) -> np.ndarray:
    """Von Karman vertical spectrum shape (1 + 8/3 (1.339 x)^2) / (1 + (1.339 x)^2)^(11/6)."""
    x = 1.339 * np.asarray(omega) * length_scale / speed
    return (1 + 8.0 / 3.0 * x**2) / (1 + x**2) ** (11.0 / 6.0)
