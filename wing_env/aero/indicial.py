"""Exact 2-D supersonic indicial functions (Lomax problem) and their exponential fits.

This module provides

* the exact indicial functions of a thin flat plate in 2-D linearised supersonic flow, in closed
  form (phase I polynomials, phase II closed forms, phase III Ackeret), for a step in plunge
  (heave) velocity, a step in pitch rate and the entry into a sharp-edged gust
  (paper Eqs. 11-14 and 17; derivation in ``docs/physics.md`` Sect. 6.1);
* their exponential ("quasi-polynomial") approximations of paper Eq. (15),
  ``Phi(tau) ~ A0 + sum_i A_i exp(-beta_i tau)``, fitted by variable projection with the
  constraints of ``docs/physics.md`` Sect. 6.1, singly (:func:`fit_indicial`) or with poles
  shared by the functions driven by the same input (:func:`fit_indicial_group`);
* the classical incompressible references (Wagner after R. T. Jones, Kuessner after
  Sears & Sparks).

Conventions (``docs/physics.md`` Sect. 6.1)
-------------------------------------------
* Chord ``c = 2b``; non-dimensional time ``tau = U t / b`` (semichords travelled) [-].
* Every function is a coefficient divided by ``2*pi`` ("per 2 pi"), because the paper writes the
  loads with the factor ``pi rho U^2 (2b) = 2 pi q c``:

  ======================  ==================================================================
  name                    definition
  ======================  ==================================================================
  ``Phi_c``               ``c_l / (2 pi alpha)`` for a step in plunge velocity ``alpha = w/U``
  ``Phi_cM0``             ``c_m,LE / (2 pi alpha)`` (moment about the leading edge)
  ``Phi_cq0``             ``c_l / (2 pi q c / U)`` for a step in pitch rate ``q`` about the LE
  ``Phi_cMq0``            ``c_m,LE / (2 pi q c / U)``
  ``Phi_cM``              ``(Phi_cM)_{c/2} = Phi_cM0 + Phi_c / 2``                 Eq. (14b)
  ``Phi_cq``              ``(Phi_cq)_{c/2} = Phi_cq0 - Phi_c / 2``                 Eq. (14b)
  ``Phi_cMq``             ``Phi_cMq0 - Phi_cM0 / 2 + Phi_cq0 / 2 - Phi_c / 4``      Eq. (14a)
  ``psi_c``               ``c_l / (2 pi w_g / U)`` for the entry into a sharp-edged gust
  ``psi_cM``              ``c_m,c/2 / (2 pi w_g / U)``                              Eq. (17)
  ======================  ==================================================================

  with ``c_l = L / (q c)`` and ``c_m = M / (q c^2)``; moments are positive nose-up. Names without
  the trailing ``0`` refer to the mid-chord (the paper's reference axis).
* Phase boundaries: ``tau_1 = 2M/(M+1)`` (the aft-running wave reaches the trailing edge) and
  ``tau_2 = 2M/(M-1)`` (the last wave leaves it); ``B = sqrt(M^2 - 1)``.

By the flow-reversal theorem ``(Phi_cq)_{c/2} == (Phi_cM)_{c/2}`` identically (``docs/physics.md``
Sect. 6.1), so the two share one fit.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg.lapack import dgesv as _gesv
from scipy.optimize import leastsq

__all__ = [
    "AMPLITUDE_BOUND_FACTOR",
    "DISTINCT_FIT_NAMES",
    "FUNCTION_NAMES",
    "LEADING_EDGE_NAMES",
    "MAX_BETA",
    "MIN_POLE_RATIO",
    "IndicialFit",
    "IndicialGroupFit",
    "exact_indicial",
    "fit_error_table",
    "fit_indicial",
    "fit_indicial_group",
    "initial_value",
    "kussner_sears_sparks",
    "phase_boundaries",
    "steady_value",
    "wagner_jones",
]

logger = logging.getLogger(__name__)

FUNCTION_NAMES: tuple[str, ...] = ("Phi_c", "Phi_cM", "Phi_cq", "Phi_cMq", "psi_c", "psi_cM")
"""Mid-chord indicial functions used by the aeroelastic model (Eqs. 13-17)."""

LEADING_EDGE_NAMES: tuple[str, ...] = ("Phi_cM0", "Phi_cq0", "Phi_cMq0")
"""Leading-edge functions of Eqs. (11)-(12) (``Phi_c`` is the same about either point)."""

DISTINCT_FIT_NAMES: tuple[str, ...] = ("Phi_c", "Phi_cM", "Phi_cMq", "psi_c", "psi_cM")
"""The mid-chord functions that need a fit of their own (``Phi_cq`` is ``Phi_cM``)."""

_ALL_NAMES: tuple[str, ...] = FUNCTION_NAMES + LEADING_EDGE_NAMES

# Functions that are identical by the flow-reversal theorem: fitted once, under the canonical name.
_CANONICAL_FIT_NAME: dict[str, str] = {"Phi_cq": "Phi_cM"}

MIN_POLE_RATIO: float = 1.5
"""Smallest ratio ``beta_{i+1}/beta_i`` between consecutive poles of a fit (docs/physics.md 6.1)."""

AMPLITUDE_BOUND_FACTOR: float = 5.0
"""Bound ``|A_i| <= AMPLITUDE_BOUND_FACTOR * max|Phi - A0|`` of the fits (docs/physics.md)."""

MAX_BETA: float = 25.0
"""Largest admissible pole [1/tau]. A faster pole is not resolved on the fit grid near
``tau = 0`` and would let the fit side-step the exact initial value."""

# Closed-form limits as multiples of 1/(pi*M) (tau = 0+, piston) and 1/(pi*B) (steady, Ackeret).
_PISTON_OR_ACKERET_FACTOR: dict[str, float] = {
    "Phi_c": 2.0,
    "Phi_cM": 0.0,
    "Phi_cq": 0.0,
    "Phi_cMq": -1.0 / 6.0,
    "psi_c": 2.0,
    "psi_cM": 0.0,
    "Phi_cM0": -1.0,
    "Phi_cq0": 1.0,
    "Phi_cMq0": -2.0 / 3.0,
}
# The gust loads build up from zero: the gust front enters at the leading edge at tau = 0.
_ZERO_AT_START: frozenset[str] = frozenset({"psi_c", "psi_cM"})


# --------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------


def _check_mach(mach: float) -> float:
    """Return ``mach`` as a float; raise ``ValueError`` unless it is finite and > 1."""
    try:
        value = float(mach)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"mach must be a real number > 1, got {mach!r}") from exc
    if not math.isfinite(value) or value <= 1.0:
        raise ValueError(
            f"mach must be > 1 (supersonic leading edge; the functions are singular at M = 1), "
            f"got mach={mach!r}"
        )
    return value


def _check_name(name: str, allowed: tuple[str, ...] = _ALL_NAMES) -> str:
    """Raise ``ValueError`` naming ``name`` if it is not an indicial function of this module."""
    if name not in allowed:
        raise ValueError(f"unknown indicial function name {name!r}; expected one of {allowed}")
    return name


def _check_tau_max(tau_max: float) -> float:
    value = float(tau_max)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"tau_max must be finite and > 0, got tau_max={tau_max!r}")
    return value


def _check_n_lags(n_lags: int) -> int:
    if isinstance(n_lags, bool) or int(n_lags) != n_lags or n_lags < 1:
        raise ValueError(f"n_lags must be an integer >= 1, got n_lags={n_lags!r}")
    return int(n_lags)


# --------------------------------------------------------------------------------------------
# Exact functions
# --------------------------------------------------------------------------------------------


def phase_boundaries(mach: float) -> tuple[float, float]:
    """Phase boundaries ``tau_1 = 2M/(M+1)`` and ``tau_2 = 2M/(M-1)`` [semichords].

    Parameters
    ----------
    mach : float
        Mach number normal to the leading edge [-], > 1.

    Returns
    -------
    tuple of float
        ``(tau_1, tau_2)``: the aft-running Mach wave from the leading edge reaches the trailing
        edge at ``tau_1``; the last wave leaves it at ``tau_2`` (``docs/physics.md`` Sect. 6.1).
    """
    m = _check_mach(mach)
    return 2.0 * m / (m + 1.0), 2.0 * m / (m - 1.0)


def _leading_edge_coefficients(tau: NDArray[np.float64], mach: float) -> dict[str, NDArray]:
    """Exact coefficients (not divided by 2 pi) about the leading edge, ``docs/physics.md`` 6.1.

    Returns ``c_la`` (lift per alpha), ``c_ma`` (LE moment per alpha), ``c_lq``, ``c_mq`` (per
    ``q c / U``), ``c_lg``, ``c_mg`` (per ``w_g / U``). ``tau`` is a 1-D array, ``tau >= 0``.
    """
    m = mach
    b2 = m * m - 1.0
    b = math.sqrt(b2)
    tau_1, tau_2 = 2.0 * m / (m + 1.0), 2.0 * m / (m - 1.0)
    names = ("c_la", "c_ma", "c_lq", "c_mq", "c_lg", "c_mg")
    out = {k: np.empty_like(tau) for k in names}

    phase_1 = tau <= tau_1
    phase_3 = tau >= tau_2
    phase_2 = ~(phase_1 | phase_3)

    # Phase I: exact polynomials (piston-like; the trailing edge has not yet been reached).
    t = tau[phase_1]
    m3 = m**3
    out["c_la"][phase_1] = 4.0 / m
    out["c_ma"][phase_1] = -2.0 / m + t**2 / (4.0 * m3)
    out["c_lq"][phase_1] = 2.0 / m + t**2 / (4.0 * m3)
    out["c_mq"][phase_1] = -4.0 / (3.0 * m) - t**3 / (12.0 * m3)
    out["c_lg"][phase_1] = 2.0 * t / m
    out["c_mg"][phase_1] = -(t**2) / (2.0 * m)

    # Phase III: Ackeret (steady) values.
    out["c_la"][phase_3] = 4.0 / b
    out["c_lg"][phase_3] = 4.0 / b
    out["c_ma"][phase_3] = -2.0 / b
    out["c_mg"][phase_3] = -2.0 / b
    out["c_lq"][phase_3] = 2.0 / b
    out["c_mq"][phase_3] = -4.0 / (3.0 * b)

    # Phase II: moments S_k, G_k of the pressure distributions over the chord, in closed form.
    if np.any(phase_2):
        t = tau[phase_2]
        z = 2.0 / t  # trailing edge in the similarity variable xi = x/(U t)
        y = np.clip(m * (t - 2.0) / t, -1.0, 1.0)
        g = np.clip(m - b2 * t / (2.0 * m), -1.0, 1.0)
        big_y = np.arccos(y)
        big_p = np.arccos(g)
        r_y = np.sqrt(1.0 - y * y)
        r_g = np.sqrt(1.0 - g * g)
        dd = b2 * t / (2.0 * m)  # = M - g
        aux_0 = y * big_y - r_y
        aux_1 = (2.0 * y * y - 1.0) / 4.0 * big_y - y / 4.0 * r_y
        aux_2 = y**3 / 3.0 * big_y - (y * y + 2.0) / 9.0 * r_y
        pm = math.pi * m
        a_0 = -aux_0 / pm
        a_1 = (-aux_0 + aux_1 / m) / pm
        a_2 = (-aux_0 + 2.0 * aux_1 / m - aux_2 / m**2) / pm
        j_1 = big_y / b
        j_2 = m / b**3 * big_y - r_g / (b2 * dd)
        j_3 = (2.0 * m * m + 1.0) / (2.0 * b**5) * big_y - 0.5 * r_g * (
            3.0 * m / (b2 * b2 * dd) + 1.0 / (b2 * dd * dd)
        )
        xi_1 = (m - 1.0) / m
        cw = m / (math.pi * b)
        g_0 = cw * (z * big_p - math.pi * xi_1 + b2 / m * j_1)
        g_1 = cw * (z * z * big_p / 2.0 - math.pi * xi_1**2 / 2.0 + b2 * b2 / (2.0 * m * m) * j_2)
        g_2 = cw * (z**3 * big_p / 3.0 - math.pi * xi_1**3 / 3.0 + b2**3 / (3.0 * m3) * j_3)
        steady_0 = m / b * xi_1
        steady_1 = m / b * xi_1**2 / 2.0
        steady_2 = m / b * xi_1**3 / 3.0
        s_0 = steady_0 + a_0 + g_0
        s_1 = steady_1 + a_1 + g_1
        s_2 = steady_2 + a_2 + g_2
        gust_0 = steady_0 + g_0
        gust_1 = steady_1 + g_1
        c_la = 2.0 * t / m * s_0
        c_ma = -(t * t) / m * s_1
        out["c_la"][phase_2] = c_la
        out["c_ma"][phase_2] = c_ma
        out["c_lq"][phase_2] = c_la + c_ma  # flow-reversal identity, exact for every tau
        out["c_mq"][phase_2] = -(t**3) / (4.0 * m) * (z * z * s_0 - s_2)
        out["c_lg"][phase_2] = 2.0 * t / m * gust_0
        out["c_mg"][phase_2] = -(t * t) / m * gust_1
    return out


def _all_exact(tau: NDArray[np.float64], mach: float) -> dict[str, NDArray]:
    """All nine functions (per 2 pi) from one evaluation of the leading-edge coefficients."""
    c = _leading_edge_coefficients(tau, mach)
    two_pi = 2.0 * math.pi
    phi_c = c["c_la"] / two_pi
    phi_cm0 = c["c_ma"] / two_pi
    phi_cq0 = c["c_lq"] / two_pi
    phi_cmq0 = c["c_mq"] / two_pi
    psi_c = c["c_lg"] / two_pi
    return {
        "Phi_c": phi_c,
        # Eq. (14): transfer of the reference point from the leading edge to mid-chord.
        "Phi_cM": phi_cm0 + 0.5 * phi_c,
        "Phi_cq": phi_cq0 - 0.5 * phi_c,
        "Phi_cMq": phi_cmq0 - 0.5 * phi_cm0 + 0.5 * phi_cq0 - 0.25 * phi_c,
        "psi_c": psi_c,
        "psi_cM": c["c_mg"] / two_pi + 0.5 * psi_c,
        "Phi_cM0": phi_cm0,
        "Phi_cq0": phi_cq0,
        "Phi_cMq0": phi_cmq0,
    }


def exact_indicial(name: str, tau: ArrayLike, mach: float) -> np.ndarray:
    """Exact 2-D supersonic indicial function (per 2 pi) at non-dimensional times ``tau``.

    Closed forms of ``docs/physics.md`` Sect. 6.1: polynomials in phase I
    (``0 <= tau <= tau_1 = 2M/(M+1)``), arccos closed forms in phase II, Ackeret constants in
    phase III (``tau >= tau_2 = 2M/(M-1)``). Mid-chord functions follow from the leading-edge
    ones by the transfer of Eq. (14); the gust functions are those of Eq. (17). The functions are
    continuous at ``tau_1`` and ``tau_2``.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` (mid-chord) or :data:`LEADING_EDGE_NAMES`.
    tau : array_like
        Non-dimensional time ``tau = U t / b`` [semichords travelled], ``tau >= 0``;
        ``tau = 0`` is read as ``0+`` (just after the step).
    mach : float
        Mach number normal to the leading edge [-], > 1.

    Returns
    -------
    numpy.ndarray
        Function values [-] (coefficient divided by ``2 pi``; moments nose-up positive, per unit
        chord squared), with the shape of ``tau``.

    Raises
    ------
    ValueError
        If ``mach <= 1``, ``name`` is unknown or any ``tau < 0``.

    Examples
    --------
    >>> import math
    >>> round(float(exact_indicial("Phi_c", 0.0, 2.0)) * 2 * math.pi, 12)  # piston 4/M
    2.0
    """
    _check_name(name)
    m = _check_mach(mach)
    t = np.asarray(tau, dtype=float)
    if np.any(t < 0.0):
        raise ValueError(f"tau must be >= 0 (time since the step), got min(tau)={t.min()!r}")
    flat = t.reshape(-1)
    return _all_exact(flat, m)[name].reshape(t.shape)


def steady_value(name: str, mach: float) -> float:
    """Steady (``tau -> infinity``, Ackeret) value of an indicial function, per 2 pi.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` or :data:`LEADING_EDGE_NAMES`.
    mach : float
        Mach number [-], > 1.

    Returns
    -------
    float
        ``k / (pi B)`` with ``B = sqrt(M^2 - 1)`` and ``k = 2`` (``Phi_c``, ``psi_c``: lift slope
        ``4/B``), ``0`` (mid-chord ``Phi_cM``, ``Phi_cq``, ``psi_cM``: centre of pressure at
        mid-chord), ``-1/6`` (``Phi_cMq``), ``-1`` (``Phi_cM0``), ``1`` (``Phi_cq0``),
        ``-2/3`` (``Phi_cMq0``); ``docs/physics.md`` Sect. 6.1.
    """
    _check_name(name)
    m = _check_mach(mach)
    return _PISTON_OR_ACKERET_FACTOR[name] / (math.pi * math.sqrt(m * m - 1.0))


def initial_value(name: str, mach: float) -> float:
    """Value of an indicial function at ``tau = 0+`` (piston theory), per 2 pi.

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` or :data:`LEADING_EDGE_NAMES`.
    mach : float
        Mach number [-], > 1.

    Returns
    -------
    float
        ``k / (pi M)`` with the same ``k`` as :func:`steady_value` (lift slope ``4/M``), except
        for the gust functions ``psi_c`` and ``psi_cM``, which start from 0
        (``docs/physics.md`` Sect. 6.1).
    """
    _check_name(name)
    m = _check_mach(mach)
    if name in _ZERO_AT_START:
        return 0.0
    return _PISTON_OR_ACKERET_FACTOR[name] / (math.pi * m)


# --------------------------------------------------------------------------------------------
# Fit data: the tau grid and the exact values on it (cached per Mach number and window)
# --------------------------------------------------------------------------------------------

# Points per phase of the fit grid: phase I (smooth polynomials), phase II (cosine-spaced so that
# the kinks at tau_1 and tau_2 are resolved), phase III (geometric stretching away from tau_2).
_GRID_POINTS: tuple[int, int, int] = (16, 64, 48)
# The fit errors are measured on the fit grid with every interval split into this many parts.
_ERROR_GRID_REFINEMENT: int = 4


@dataclass(frozen=True)
class _FitData:
    """Fit grid, quadrature weights and exact values of all functions at one Mach number."""

    tau: NDArray[np.float64]
    sqrt_w: NDArray[np.float64]
    values: dict[str, NDArray[np.float64]]
    error_tau: NDArray[np.float64]
    error_values: dict[str, NDArray[np.float64]]


def _fit_grid(mach: float, tau_max: float) -> NDArray[np.float64]:
    """Fit grid on ``[0, tau_max]``, dense at the phase boundaries ``tau_1`` and ``tau_2``."""
    n_1, n_2, n_3 = _GRID_POINTS
    tau_1, tau_2 = 2.0 * mach / (mach + 1.0), 2.0 * mach / (mach - 1.0)
    parts = [np.linspace(0.0, min(tau_1, tau_max), n_1, endpoint=False)]
    if tau_1 < tau_max:
        end = min(tau_2, tau_max)
        theta = np.linspace(0.0, math.pi, n_2, endpoint=False)
        parts.append(tau_1 + (end - tau_1) * 0.5 * (1.0 - np.cos(theta)))
    if tau_2 < tau_max:
        stretch = 30.0
        s = (np.geomspace(1.0, 1.0 + stretch, n_3) - 1.0) / stretch
        parts.append(tau_2 + (tau_max - tau_2) * s)
    parts.append(np.array([tau_max]))
    return np.unique(np.concatenate(parts))


def _readonly(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.flags.writeable = False
    return a


@functools.lru_cache(maxsize=256)
def _fit_data(mach: float, tau_max: float) -> _FitData:
    tau = _fit_grid(mach, tau_max)
    weights = np.zeros_like(tau)  # trapezoidal quadrature: the fit is an L2 fit in tau
    steps = np.diff(tau)
    weights[:-1] += 0.5 * steps
    weights[1:] += 0.5 * steps
    sqrt_w = np.sqrt(weights)
    k = _ERROR_GRID_REFINEMENT
    fine = (tau[:-1, None] + steps[:, None] * (np.arange(k) / k)[None, :]).reshape(-1)
    error_tau = np.append(fine, tau[-1])
    values = {n: _readonly(v) for n, v in _all_exact(tau, mach).items()}
    error_values = {n: _readonly(v) for n, v in _all_exact(error_tau, mach).items()}
    return _FitData(
        tau=_readonly(tau),
        sqrt_w=_readonly(sqrt_w),
        values=values,
        error_tau=_readonly(error_tau),
        error_values=error_values,
    )


# --------------------------------------------------------------------------------------------
# Variable-projection least squares with shared poles
# --------------------------------------------------------------------------------------------

_LOG_MIN_RATIO = math.log(MIN_POLE_RATIO)
# Smallest admissible pole, as a fraction of 1/tau_max: a slower pole is a constant on the window.
_MIN_BETA_TAU_MAX = 0.05
# Gaps are kept off their bounds by this fraction of the span (the map has zero slope there).
_GAP_FLOOR = 1e-4


@functools.lru_cache(maxsize=16)
def _lower_triangle(n: int) -> NDArray[np.float64]:
    """``L[k, i] = 1`` for ``i <= k``."""
    return _readonly(np.tril(np.ones((n, n))))


@dataclass(frozen=True)
class _PoleMap:
    """Smooth map from unconstrained parameters ``u`` to admissible poles.

    With ``ln beta_1 = ln beta_min + g_0`` and ``ln(beta_{k+1}/beta_k) = ln MIN_POLE_RATIO + g_k``,
    the non-negative gaps ``g_0 .. g_{l-1}`` and the top gap ``g_l = ln beta_max - ln beta_l`` sum
    to the fixed span ``S``; they are parametrised as ``g_k = S u_k^2 / Q`` (``k < l``) and
    ``g_l = S / Q`` with ``Q = 1 + sum u_k^2``. Every ``u`` therefore gives increasing poles in
    ``[beta_min, beta_max]`` whose consecutive ratios are at least ``MIN_POLE_RATIO``. Gaps that
    sit on their bound are *pinned* (``free[k]`` false, ``g_k = 0``) and drop out of ``u``:
    the map has zero slope on the bound, and LM would zig-zag there.
    """

    n_lags: int
    log_beta_min: float
    span: float
    free: tuple[bool, ...]

    @classmethod
    def create(cls, n_lags: int, tau_max: float) -> _PoleMap:
        log_max = math.log(MAX_BETA)
        needed = (n_lags - 1) * _LOG_MIN_RATIO
        # leave at least a factor e^2 of freedom, even for very short windows
        log_min = min(math.log(_MIN_BETA_TAU_MAX / tau_max), log_max - needed - 2.0)
        return cls(n_lags, log_min, log_max - log_min - needed, (True,) * n_lags)

    def with_free(self, free: NDArray[np.bool_]) -> _PoleMap:
        return dataclasses.replace(self, free=tuple(bool(f) for f in free))

    def _full(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        if all(self.free):
            return u
        full = np.zeros(self.n_lags)
        full[np.array(self.free)] = u
        return full

    def betas(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        full = self._full(u)
        gaps = (self.span / (1.0 + float(u @ u))) * full * full
        return np.exp(self.log_beta_min + _LOG_MIN_RATIO * _ARANGE[: self.n_lags] + gaps.cumsum())

    def dlogbeta_du(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Jacobian ``d ln(beta_k) / d u_i`` (rows k, columns the free parameters i)."""
        full = self._full(u)
        q = 1.0 + float(u @ u)
        frac = (full * full).cumsum() / q
        jac = (2.0 * self.span / q) * full[None, :] * (_lower_triangle(self.n_lags) - frac[:, None])
        return jac if all(self.free) else jac[:, np.array(self.free)]

    def admissible(self, betas: ArrayLike) -> NDArray[np.float64]:
        """Sort a starting guess and push it strictly inside the admissible set."""
        n = self.n_lags
        b = np.sort(np.asarray(betas, dtype=float).reshape(-1))
        if b.size != n or not np.all(np.isfinite(b)) or np.any(b <= 0.0):
            raise ValueError(f"initial_betas must hold n_lags={n} positive poles, got {betas!r}")
        floor = _GAP_FLOOR * self.span
        log_b = np.log(b)
        log_b[0] = max(log_b[0], self.log_beta_min + floor)
        for k in range(1, n):
            log_b[k] = max(log_b[k], log_b[k - 1] + _LOG_MIN_RATIO + floor)
        top = self.log_beta_min + (n - 1) * _LOG_MIN_RATIO + self.span - floor
        if log_b[-1] > top:
            # shrink the gaps proportionally so that the top pole fits under MAX_BETA
            gaps = self.gaps(np.exp(log_b))[:-1] - floor
            scale = max(0.0, 1.0 - (log_b[-1] - top) / max(float(gaps.sum()), 1e-300))
            log_b = (
                self.log_beta_min + _LOG_MIN_RATIO * np.arange(n) + np.cumsum(floor + gaps * scale)
            )
        return np.exp(log_b)

    def gaps(self, betas: NDArray[np.float64]) -> NDArray[np.float64]:
        """All ``l + 1`` gaps ``g_0 .. g_l`` of admissible poles."""
        log_b = np.log(betas)
        inner = np.concatenate([[log_b[0] - self.log_beta_min], np.diff(log_b) - _LOG_MIN_RATIO])
        return np.append(inner, self.span - inner.sum())

    def u_from_betas(self, betas: ArrayLike) -> NDArray[np.float64]:
        gaps = self.gaps(self.admissible(betas))[:-1]
        free = np.array(self.free)
        gaps[~free] = 0.0
        return np.sqrt(gaps[free] / (self.span - gaps.sum()))


_ARANGE = _readonly(np.arange(64, dtype=float))


@dataclass(frozen=True)
class _Target:
    """One function in a (possibly joint) fit: data and constraints."""

    name: str
    y: NDArray[np.float64]  # sqrt(w) * (Phi - A0) on the fit grid
    a0: float  # exact steady value (fixed)
    d: float  # Phi(0+) - A0 = sum of the amplitudes (fixed)
    a_max: float  # amplitude bound
    weight: float  # weight of this function's residual in a joint fit


def _solve_small(matrix: NDArray, rhs: NDArray) -> NDArray:
    """Solve a small dense system (LAPACK gesv, least squares if singular)."""
    _, _, x, info = _gesv(matrix, rhs)
    if info != 0:
        x = np.linalg.lstsq(matrix, rhs, rcond=None)[0]
    return x


class _VarPro:
    """Residual and Jacobian of the variable-projection problem in the poles.

    For given poles the amplitudes of each target solve the linear least-squares problem with the
    equality ``sum(A_i) = Phi(0+) - A0`` and the bounds ``|A_i| <= a_max`` (greedy active set on
    the KKT system of the normal equations; these are well conditioned because consecutive poles
    differ by at least ``MIN_POLE_RATIO``). The outer problem in the poles is solved by MINPACK
    Levenberg-Marquardt (:func:`scipy.optimize.leastsq`) on the parameters of :class:`_PoleMap`.
    """

    def __init__(self, data: _FitData, targets: list[_Target], poles: _PoleMap) -> None:
        self.data = data
        self.targets = targets
        self.poles = poles
        self._cache: dict[bytes, tuple] = {}

    @staticmethod
    def _amplitudes(
        gram: NDArray, h: NDArray, target: _Target
    ) -> tuple[NDArray, NDArray | None, NDArray]:
        """Constrained amplitudes: ``(A, free mask or None when all are free, KKT matrix)``."""
        n = h.size
        kkt = np.ones((n + 1, n + 1))
        kkt[:n, :n] = gram
        kkt[n, n] = 0.0
        rhs = np.empty(n + 1)
        rhs[:n] = h
        rhs[n] = target.d
        amps = _solve_small(kkt, rhs)[:n]
        if np.abs(amps).max() <= target.a_max:
            return amps, None, kkt
        # greedy active set: fix the worst violator at its bound, solve again
        fixed = np.zeros(n, dtype=bool)
        values = np.zeros(n)
        while True:
            excess = np.abs(amps) - target.a_max
            excess[fixed] = -np.inf
            worst = int(excess.argmax())
            n_free = n - int(fixed.sum())
            if excess[worst] <= 0.0 or n_free == 1:
                return amps, ~fixed, kkt
            fixed[worst] = True
            values[worst] = math.copysign(target.a_max, amps[worst])
            free = ~fixed
            n_free -= 1
            kkt = np.ones((n_free + 1, n_free + 1))
            kkt[:n_free, :n_free] = gram[free][:, free]
            kkt[n_free, n_free] = 0.0
            rhs = np.empty(n_free + 1)
            rhs[:n_free] = h[free] - gram[free][:, fixed] @ values[fixed]
            rhs[n_free] = target.d - values[fixed].sum()
            amps = values.copy()
            amps[free] = _solve_small(kkt, rhs)[:n_free]

    def evaluate(self, u: NDArray[np.float64]) -> tuple:
        """Poles, weighted basis, stacked residual and per-target amplitude data at ``u``."""
        key = u.tobytes()
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        betas = self.poles.betas(u)
        ew = np.exp(np.multiply.outer(-self.data.tau, betas)) * self.data.sqrt_w[:, None]
        gram = ew.T @ ew
        per_target = []
        residuals = []
        for t in self.targets:
            amps, free, kkt = self._amplitudes(gram, t.y @ ew, t)
            res = ew @ amps - t.y
            per_target.append((amps, free, kkt, res))
            residuals.append(res if t.weight == 1.0 else t.weight * res)
        state = (betas, ew, residuals[0] if len(residuals) == 1 else np.concatenate(residuals))
        state = (*state, per_target)
        if len(self._cache) >= 4:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = state
        return state

    def residual(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.evaluate(u)[2]

    def jacobian(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Jacobian ``d r / d u`` of the residual (chain rule through :class:`_PoleMap`)."""
        return self.jacobian_log_beta(u) @ self.poles.dlogbeta_du(u)

    def jacobian_log_beta(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Golub-Pereyra Jacobian ``d r / d ln(beta)`` of the variable-projection residual.

        ``dr/dbeta_k = D_k + E dA/dbeta_k`` with ``D_k = -tau E_k A_k`` and ``dA/dbeta_k`` from
        the derivative of the KKT system of the amplitudes.
        """
        betas, ew, _, per_target = self.evaluate(u)
        tew = self.data.tau[:, None] * ew
        cross = ew.T @ tew
        blocks = []
        for t, (amps, free, kkt, res) in zip(self.targets, per_target, strict=True):
            n_free = kkt.shape[0] - 1
            d_model = -tew * amps  # d(model)/d(beta_k) at fixed amplitudes
            rhs = np.zeros((n_free + 1, betas.size))
            if free is None:
                rhs[:n_free] = cross * amps
                rhs[np.arange(n_free), np.arange(n_free)] += res @ tew
                basis = ew
            else:
                rhs[:n_free] = cross[free] * amps
                idx = np.flatnonzero(free)
                rhs[np.arange(n_free), idx] += res @ tew[:, idx]
                basis = ew[:, free]
            block = d_model + basis @ _solve_small(kkt, rhs)[:n_free]
            blocks.append(block if t.weight == 1.0 else t.weight * block)
        jac = blocks[0] if len(blocks) == 1 else np.vstack(blocks)
        return jac * betas

    def _run(self, betas0: NDArray[np.float64], max_nfev: int) -> tuple[NDArray, int, bool]:
        u0 = self.poles.u_from_betas(betas0)
        if u0.size == 0:
            return self.poles.betas(u0), 0, True
        with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
            u, _, info, _, ier = leastsq(
                self.residual,
                u0,
                Dfun=self.jacobian,
                full_output=True,
                ftol=_FTOL,
                xtol=_XTOL,
                maxfev=max_nfev,
                factor=_LM_STEP_FACTOR,
            )
        return self.poles.betas(u), int(info["nfev"]), ier in (1, 2, 3, 4)

    def solve(self, betas0: ArrayLike, max_nfev: int) -> tuple[NDArray, list[NDArray], float, int]:
        """Fit from ``betas0``: ``(betas, amplitudes per target, cost, nfev)``.

        Levenberg-Marquardt rounds with an active set on the pole constraints: gaps that run
        onto their bound are pinned there, and released again if the gradient points inward.
        """
        base = self.poles
        free = np.ones(base.n_lags, dtype=bool)
        betas = base.admissible(betas0)
        total = 0
        for _ in range(_MAX_ACTIVE_SET_ROUNDS):
            self.poles = base.with_free(free)
            self._cache.clear()
            budget = min(max_nfev - total, _ROUND_NFEV_PER_LAG * (base.n_lags + 1))
            betas, nfev, converged = self._run(betas, max(budget, 2 * base.n_lags))
            total += nfev
            gaps = base.gaps(betas)
            at_bound = free & (gaps[:-1] < _PIN_TOL * base.span)
            release = np.zeros_like(free)
            if not free.all():
                # release pinned gaps whose cost gradient points into the admissible set
                # (ln beta_j grows with the gap g_k for j >= k)
                u = self.poles.u_from_betas(betas)
                res = self.residual(u)
                grad_log_beta = self.jacobian_log_beta(u).T @ res
                grad_gap = np.cumsum(grad_log_beta[::-1])[::-1]
                release = ~free & (grad_gap < -_RELEASE_TOL * max(float(res @ res), 1e-300))
            if total >= max_nfev or (converged and not at_bound.any() and not release.any()):
                break
            free = (free & ~at_bound) | release
            if not free.any() and gaps[-1] <= _PIN_TOL * base.span:
                break
        u = self.poles.u_from_betas(betas)
        betas, _, res, per_target = self.evaluate(u)
        self.poles = base
        self._cache.clear()
        return betas, [p[0] for p in per_target], 0.5 * float(res @ res), total


# Levenberg-Marquardt settings: relative cost / parameter tolerances and the initial step bound
# relative to |u| (MINPACK's default of 100 makes wild first steps). The cost valley is flat
# along the amplitude bounds: tightening ftol from 1e-5 to 1e-9 changes the max errors of the
# 3-lag fits by < 0.2 % (relative) but doubles the evaluations.
_FTOL = 1e-5
_XTOL = 1e-4
_LM_STEP_FACTOR = 0.3
# Active set on the pole constraints: a gap below _PIN_TOL * span is pinned to its bound; a
# pinned gap is released when d(cost)/d(gap) < -_RELEASE_TOL * cost.
_PIN_TOL = 1e-3
_RELEASE_TOL = 1e-3
_MAX_ACTIVE_SET_ROUNDS = 6
# LM evaluations per active-set round, per lag (+1)
_ROUND_NFEV_PER_LAG = 5


def _make_targets(
    names: tuple[str, ...], mach: float, data: _FitData, weights: tuple[float, ...]
) -> list[_Target]:
    targets = []
    for name, weight in zip(names, weights, strict=True):
        a0 = steady_value(name, mach)
        values = data.values[name]
        scale = float(np.max(np.abs(values - a0)))
        targets.append(
            _Target(
                name=name,
                y=data.sqrt_w * (values - a0),
                a0=a0,
                d=initial_value(name, mach) - a0,
                a_max=AMPLITUDE_BOUND_FACTOR * scale if scale > 0.0 else math.inf,
                weight=float(weight),
            )
        )
    return targets


# --------------------------------------------------------------------------------------------
# Cold-start templates
# --------------------------------------------------------------------------------------------

# Starting poles for the 3-lag fits [1/tau], tabulated against Mach number. They are the best of
# a multi-start global search (30 random starts plus continuation) at each tabulated Mach number,
# with the constraints and the fit window tau_max = 40 of this module; fit_indicial interpolates
# them in ln(beta) against ln(M - 1) and then refines them, so they only need to lie in the right
# basin. Between Mach numbers whose optima belong to different families both neighbours are
# tried as well. Longer fits start from the (l-1)-lag fit with one pole inserted; shorter ones
# from the 3-lag template with one pole dropped.
_TEMPLATE_MACH: tuple[float, ...] = (
    1.05, 1.1, 1.2, 1.35, 1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 5.0, 7.0, 10.0,
)  # fmt: skip
_TEMPLATE_BETAS_L3: dict[str, tuple[tuple[float, float, float], ...]] = {
    "Phi_c": (
        (0.00125, 0.05437, 2.618), (0.107, 0.1605, 0.2408), (0.1931, 0.2918, 0.463),
        (0.5887, 1.01, 2.051), (0.7073, 1.32, 2.878), (0.827, 1.637, 3.787),
        (0.8985, 1.821, 4.352), (0.9778, 2.02, 4.991), (1.019, 2.122, 5.327),
        (1.059, 2.219, 5.656), (1.077, 2.263, 5.807), (1.093, 2.3, 5.94),
        (1.101, 2.32, 6.011),
    ),
    "Phi_cM": (
        (0.00125, 0.01337, 0.1763), (0.04656, 0.1141, 0.2492), (0.2644, 0.6211, 2.644),
        (0.3824, 0.9692, 3.651), (0.4671, 1.194, 4.204), (0.567, 1.423, 4.642),
        (0.6362, 1.56, 4.815), (0.7261, 1.713, 4.891), (0.7821, 1.791, 4.858),
        (0.8482, 1.867, 4.744), (0.8858, 1.902, 4.644), (0.9268, 1.931, 4.506),
        (0.9562, 1.946, 4.389),
    ),
    "Phi_cMq": (
        (0.001628, 0.007752, 0.08947), (0.1552, 0.2772, 0.5866), (0.2613, 0.5172, 1.314),
        (0.3546, 0.7937, 2.168), (0.4102, 0.9781, 2.766), (0.4662, 1.169, 3.41),
        (0.4996, 1.284, 3.806), (0.5368, 1.411, 4.252), (0.5561, 1.478, 4.485),
        (0.6306, 1.555, 4.231), (0.6894, 1.594, 3.983), (0.7596, 1.631, 3.708),
        (0.8134, 1.652, 3.511),
    ),
    "psi_c": (
        (0.005675, 0.05136, 0.6229), (0.2276, 0.3414, 0.5121), (0.3979, 0.5969, 0.8954),
        (0.1383, 0.2074, 0.3112), (0.3839, 0.5758, 0.8637), (0.5243, 0.7865, 1.18),
        (0.6091, 0.9137, 1.371), (1.542, 2.371, 3.885), (1.653, 2.619, 4.43),
        (1.758, 2.848, 4.962), (1.805, 2.949, 5.205), (1.846, 3.034, 5.416),
        (1.867, 3.079, 5.529),
    ),
    "psi_cM": (
        (0.00125, 0.01125, 0.2356), (0.05775, 0.1218, 0.2814), (0.1254, 0.2357, 0.5432),
        (0.2071, 0.376, 0.8449), (0.2666, 0.4954, 1.057), (0.3264, 0.6338, 1.305),
        (0.8998, 1.975, 5.976), (1.02, 2.348, 7.167), (1.085, 2.525, 7.82),
        (1.148, 2.688, 8.45), (1.177, 2.761, 8.766), (1.203, 2.822, 9.022),
        (1.216, 2.855, 9.182),
    ),
}  # fmt: skip
# The leading-edge functions have no table of their own: they start from the plunge-lift one.
_TEMPLATE_FOR: dict[str, str] = {
    "Phi_cq": "Phi_cM",
    "Phi_cM0": "Phi_c",
    "Phi_cq0": "Phi_c",
    "Phi_cMq0": "Phi_cMq",
}
# Slowest pole of the generic starts of joint fits (poles doubling from there) [1/tau].
_GENERIC_START_SCALES: tuple[float, ...] = (0.05, 0.15, 0.5, 1.5)
# Neighbouring tabulated optima whose ln(beta) differ by more than this are different families.
_FAMILY_JUMP = 0.7


def _template_starts(name: str, mach: float) -> list[NDArray[np.float64]]:
    """Return starting poles for a 3-lag fit of ``name`` at ``mach`` (interpolated template)."""
    table = np.log(np.asarray(_TEMPLATE_BETAS_L3[_TEMPLATE_FOR.get(name, name)]))
    nodes = np.log(np.asarray(_TEMPLATE_MACH) - 1.0)
    x = min(max(math.log(mach - 1.0), nodes[0]), nodes[-1])
    i = int(np.clip(np.searchsorted(nodes, x) - 1, 0, nodes.size - 2))
    w = (x - nodes[i]) / (nodes[i + 1] - nodes[i])
    starts = [np.exp((1.0 - w) * table[i] + w * table[i + 1])]
    if np.abs(table[i] - table[i + 1]).max() > _FAMILY_JUMP:
        starts += [np.exp(table[i]), np.exp(table[i + 1])]
    return starts


def _insertion_starts(betas: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Return (l+1)-lag starts: the l-lag poles with one pole added below, above or between."""
    log_b = np.log(np.sort(betas))
    starts = [np.append(log_b[0] - 0.9, log_b), np.append(log_b, log_b[-1] + 0.9)]
    for k in range(log_b.size - 1):
        starts.append(np.insert(log_b, k + 1, 0.5 * (log_b[k] + log_b[k + 1])))
    return [np.exp(s) for s in starts]


# --------------------------------------------------------------------------------------------
# Fit results
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class IndicialFit:
    """Exponential approximation ``Phi(tau) = A0 + sum_i A_i exp(-beta_i tau)``, Eq. (15).

    Parameters
    ----------
    name : str
        Function fitted (see :data:`FUNCTION_NAMES`), or the name of a reference fit.
    mach : float
        Mach number of the fit [-]; ``nan`` for functions that do not depend on Mach number.
    a0 : float
        Constant term ``A0`` [-] (per 2 pi): the exact steady value for the supersonic fits.
    amplitudes : tuple of float
        Lag amplitudes ``A_i`` [-] (per 2 pi).
    betas : tuple of float
        Lag poles ``beta_i`` [1/tau, i.e. per semichord travelled], all > 0, increasing.
    max_abs_error : float
        ``max |fit - exact|`` on the fit window [-] (``nan`` where no exact function is known).
    max_rel_error : float
        ``max_abs_error / max |exact|`` on the fit window [-].

    Notes
    -----
    The Duhamel/lag-state realisation (``docs/physics.md`` Sect. 6.4) needs ``A0``, ``A_i``,
    ``beta_i`` and ``Phi(0) = A0 + sum A_i`` (:attr:`initial_value`).
    """

    name: str
    mach: float
    a0: float
    amplitudes: tuple[float, ...]
    betas: tuple[float, ...]
    max_abs_error: float
    max_rel_error: float

    def __post_init__(self) -> None:
        if len(self.amplitudes) != len(self.betas):
            raise ValueError(
                f"amplitudes and betas must have the same length, got {len(self.amplitudes)} "
                f"and {len(self.betas)}"
            )
        if any(not (b > 0.0 and math.isfinite(b)) for b in self.betas):
            raise ValueError(f"betas must be finite and > 0, got {self.betas!r}")

    @property
    def n_lags(self) -> int:
        """Number of exponential (lag) terms ``l``."""
        return len(self.betas)

    @property
    def initial_value(self) -> float:
        """``Phi(0+) = A0 + sum(A_i)`` [-]."""
        return self.a0 + math.fsum(self.amplitudes)

    def __call__(self, tau: ArrayLike) -> np.ndarray:
        """Evaluate the fit at non-dimensional times ``tau`` [semichords]; shape of ``tau``."""
        t = np.asarray(tau, dtype=float)
        betas = np.asarray(self.betas)
        return self.a0 + np.exp(-t[..., None] * betas) @ np.asarray(self.amplitudes)

    def derivative(self, tau: ArrayLike) -> np.ndarray:
        """``dPhi/dtau = -sum A_i beta_i exp(-beta_i tau)`` [1/semichord]; shape of ``tau``."""
        t = np.asarray(tau, dtype=float)
        betas = np.asarray(self.betas)
        return np.exp(-t[..., None] * betas) @ (-np.asarray(self.amplitudes) * betas)


@dataclass(frozen=True)
class IndicialGroupFit:
    """Joint fit of several indicial functions that share their poles (lag states).

    Functions driven by the same input share the lag states of that input (``docs/physics.md``
    Sects. 6.1 and 6.4): ``("Phi_c", "Phi_cM")`` by the plunge input ``w_aT``,
    ``("Phi_cq", "Phi_cMq")`` by the pitch-rate input (the paper's Eq. (15b) already uses
    ``beta^cq`` for both), ``("psi_c", "psi_cM")`` by the gust.

    Parameters
    ----------
    names : tuple of str
        Functions fitted jointly.
    mach : float
        Mach number [-].
    betas : tuple of float
        Shared poles [1/tau], increasing, all > 0.
    a0 : tuple of float
        ``A0`` of each function (exact steady value) [-], in the order of ``names``.
    amplitudes : tuple of tuple of float
        ``A_i`` of each function [-], in the order of ``names``.
    max_abs_error, max_rel_error : tuple of float
        Errors of each function on the fit window (as in :class:`IndicialFit`).
    """

    names: tuple[str, ...]
    mach: float
    betas: tuple[float, ...]
    a0: tuple[float, ...]
    amplitudes: tuple[tuple[float, ...], ...]
    max_abs_error: tuple[float, ...]
    max_rel_error: tuple[float, ...]

    @property
    def n_lags(self) -> int:
        """Number of shared lag terms ``l``."""
        return len(self.betas)

    def fit(self, name: str) -> IndicialFit:
        """Return the :class:`IndicialFit` of one member function (sharing :attr:`betas`)."""
        if name not in self.names:
            raise ValueError(f"unknown name {name!r} in this group; expected one of {self.names}")
        i = self.names.index(name)
        return IndicialFit(
            name=name,
            mach=self.mach,
            a0=self.a0[i],
            amplitudes=self.amplitudes[i],
            betas=self.betas,
            max_abs_error=self.max_abs_error[i],
            max_rel_error=self.max_rel_error[i],
        )

    def fits(self) -> dict[str, IndicialFit]:
        """All member fits, keyed by name."""
        return {name: self.fit(name) for name in self.names}


# --------------------------------------------------------------------------------------------
# Fitting
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _RawFit:
    betas: tuple[float, ...]
    a0: tuple[float, ...]
    amplitudes: tuple[tuple[float, ...], ...]
    max_abs_error: tuple[float, ...]
    max_rel_error: tuple[float, ...]
    cost: float


def _cold_starts(
    names: tuple[str, ...], mach: float, n_lags: int, tau_max: float
) -> list[NDArray[np.float64]]:
    if len(names) > 1:
        # a joint fit starts from the single fits of its members and a few generic pole sets
        members = dict.fromkeys(names)
        singles = [_fit_cached((n,), mach, n_lags, tau_max, None, (1.0,)) for n in members]
        generic = [s * 2.0 ** np.arange(n_lags) for s in _GENERIC_START_SCALES]
        return [np.asarray(single.betas) for single in singles] + generic
    name = names[0]
    if n_lags == 3:
        return _template_starts(name, mach)
    if n_lags == 2:
        base = _template_starts(name, mach)[0]
        return [np.delete(base, k) for k in range(3)]
    if n_lags == 1:
        return [np.array([b]) for b in (0.1, 0.4, 1.5)]
    shorter = _fit_cached(names, mach, n_lags - 1, tau_max, None, (1.0,))
    return _insertion_starts(np.asarray(shorter.betas))


@functools.lru_cache(maxsize=4096)
def _fit_cached(
    names: tuple[str, ...],
    mach: float,
    n_lags: int,
    tau_max: float,
    initial_betas: tuple[float, ...] | None,
    weights: tuple[float, ...],
) -> _RawFit:
    """Fit (canonical names, validated and rounded arguments); cached."""
    data = _fit_data(mach, tau_max)
    targets = _make_targets(names, mach, data, weights)
    problem = _VarPro(data, targets, _PoleMap.create(n_lags, tau_max))
    if initial_betas is None:
        starts = _cold_starts(names, mach, n_lags, tau_max)
    else:
        starts = [np.asarray(initial_betas, dtype=float)]
    max_nfev = _MAX_NFEV_PER_LAG * (n_lags + 1)
    nfev_total = 0
    if len(starts) > _SCREEN_KEEP:
        # screen many starts with a short run each, then finish the most promising ones
        screened = []
        for start in starts:
            betas, _, cost, nfev = problem.solve(start, _SCREEN_NFEV_PER_LAG * (n_lags + 1))
            nfev_total += nfev
            screened.append((cost, betas))
        screened.sort(key=lambda item: item[0])
        starts = [betas for _, betas in screened[:_SCREEN_KEEP]]
    best = None
    for start in starts:
        betas, amps, cost, nfev = problem.solve(start, max_nfev)
        nfev_total += nfev
        if best is None or cost < best[2]:
            best = (betas, amps, cost)
    betas, amps, cost = best
    basis = np.exp(np.multiply.outer(-data.error_tau, betas))
    abs_err, rel_err = [], []
    for t, a in zip(targets, amps, strict=True):
        exact = data.error_values[t.name]
        err = float(np.abs(t.a0 + basis @ a - exact).max())
        peak = float(np.abs(exact).max())
        abs_err.append(err)
        rel_err.append(err / peak if peak > 0.0 else math.nan)
    logger.debug(
        "fit %s M=%.6g l=%d tau_max=%g: %d starts, %d evaluations, max errors %s",
        names, mach, n_lags, tau_max, len(starts), nfev_total, abs_err,
    )  # fmt: skip
    return _RawFit(
        betas=tuple(float(b) for b in betas),
        a0=tuple(t.a0 for t in targets),
        amplitudes=tuple(tuple(float(x) for x in a) for a in amps),
        max_abs_error=tuple(abs_err),
        max_rel_error=tuple(rel_err),
        cost=cost,
    )


_MAX_NFEV_PER_LAG = 30
# With more starts than _SCREEN_KEEP, each is first run for _SCREEN_NFEV_PER_LAG * (l + 1)
# evaluations and only the best _SCREEN_KEEP are run to convergence.
_SCREEN_KEEP = 3
_SCREEN_NFEV_PER_LAG = 3


def _check_initial_betas(
    initial_betas: tuple[float, ...] | None, n_lags: int
) -> tuple[float, ...] | None:
    if initial_betas is None:
        return None
    b = tuple(float(x) for x in initial_betas)
    if len(b) != n_lags or not all(math.isfinite(x) and x > 0.0 for x in b):
        raise ValueError(
            f"initial_betas must hold n_lags={n_lags} positive finite poles, got {initial_betas!r}"
        )
    return tuple(sorted(b))


def fit_indicial(
    name: str,
    mach: float,
    n_lags: int = 3,
    tau_max: float = 40.0,
    initial_betas: tuple[float, ...] | None = None,
) -> IndicialFit:
    """Fit ``A0 + sum_i A_i exp(-beta_i tau)`` to an exact indicial function, Eq. (15).

    Constraints (``docs/physics.md`` Sect. 6.1): ``A0`` is the exact steady (Ackeret) value, so
    the static limit is exact; ``A0 + sum A_i`` is the exact ``tau = 0+`` (piston) value; the
    poles are ordered with ``beta_{i+1}/beta_i >= MIN_POLE_RATIO`` (1.5) and lie in
    ``[0.05/tau_max, MAX_BETA]``; ``|A_i| <= AMPLITUDE_BOUND_FACTOR * max|Phi - A0|``. Without
    these the fits collapse into large cancelling amplitudes for little gain in accuracy.

    The fit minimises the L2 error on ``[0, tau_max]`` (trapezoidal weights on a grid that is
    dense at the kinks ``tau_1``, ``tau_2``) by variable projection: for given poles the
    amplitudes solve a constrained linear least-squares problem, and the poles are found by
    Levenberg-Marquardt (:func:`scipy.optimize.leastsq`) with an active set on their
    constraints. Results are cached per argument set (a warm start is part of the key);
    ``Phi_cq`` returns the fit of the identical function ``Phi_cM`` (flow reversal), with its
    own name.

    A 3-lag fit takes about 1 ms (2-core Xeon), cold or warm. The cold start interpolates
    poles tabulated against Mach number (near-global optima); along a Mach sweep its poles can
    jump where the best optimum switches family (e.g. ``psi_c`` near M = 2.2, ``psi_cM`` near
    M = 1.9, all functions below M = 1.15, where ``tau_2`` approaches ``tau_max``). Passing the
    poles of the previous Mach number as ``initial_betas`` keeps them continuous, but only
    refines them: the tracked family can be worse than the cold fit (up to ~3x in max error for
    ``Phi_cMq`` near M = 1.3 when sweeping *up* from M = 1.06; sweeping down from high Mach
    stays within ~1.4x above M = 1.15).

    Parameters
    ----------
    name : str
        One of :data:`FUNCTION_NAMES` or :data:`LEADING_EDGE_NAMES`.
    mach : float
        Mach number normal to the leading edge [-], > 1 (tabulated cold starts cover
        ``1.05 <= M <= 10``; outside they are clamped).
    n_lags : int, optional
        Number of lag terms ``l`` (the paper uses 3). Fits for ``l > 3`` start from the
        ``(l-1)``-term fit with a pole inserted, so the L2 error does not grow with ``l`` and the
        max error falls overall (not strictly from one ``l`` to the next).
    tau_max : float, optional
        End of the fit window [semichords]; default 40 (``docs/physics.md`` Sect. 6.1).
    initial_betas : tuple of float, optional
        Starting poles [1/tau] (a warm start, e.g. the ``betas`` of the fit at a neighbouring
        Mach number in a sweep); ``None`` uses the built-in cold start.

    Returns
    -------
    IndicialFit
        The fit, with its maximum absolute and relative errors on the fit window.

    Raises
    ------
    ValueError
        On an unknown ``name``, ``mach <= 1``, ``n_lags < 1``, ``tau_max <= 0`` or malformed
        ``initial_betas``.
    """
    _check_name(name)
    m = _check_mach(mach)
    n = _check_n_lags(n_lags)
    window = _check_tau_max(tau_max)
    start = _check_initial_betas(initial_betas, n)
    canonical = _CANONICAL_FIT_NAME.get(name, name)
    raw = _fit_cached((canonical,), m, n, window, start, (1.0,))
    return IndicialFit(
        name=name,
        mach=m,
        a0=raw.a0[0],
        amplitudes=raw.amplitudes[0],
        betas=raw.betas,
        max_abs_error=raw.max_abs_error[0],
        max_rel_error=raw.max_rel_error[0],
    )


def fit_indicial_group(
    names: tuple[str, ...],
    mach: float,
    n_lags: int = 3,
    tau_max: float = 40.0,
    initial_betas: tuple[float, ...] | None = None,
    weights: tuple[float, ...] | None = None,
) -> IndicialGroupFit:
    """Joint fit of several indicial functions with shared poles, Eq. (15).

    Each function keeps the constraints of :func:`fit_indicial` (exact ``A0`` and ``Phi(0+)``,
    bounded amplitudes); the poles (same constraints) are common. The cost is the sum of the
    weighted L2 errors.

    Parameters
    ----------
    names : tuple of str
        Functions to fit jointly, e.g. ``("Phi_c", "Phi_cM")`` (plunge input),
        ``("Phi_cq", "Phi_cMq")`` (pitch-rate input) or ``("psi_c", "psi_cM")`` (gust).
    mach : float
        Mach number [-], > 1.
    n_lags : int, optional
        Number of shared lag terms.
    tau_max : float, optional
        End of the fit window [semichords].
    initial_betas : tuple of float, optional
        Warm-start poles [1/tau]; ``None`` starts from each member's single fit.
    weights : tuple of float, optional
        Weight of each function's L2 error in the joint cost. ``None`` weights each function by
        ``1 / ||r_i||``, with ``r_i`` the residual of its own single :func:`fit_indicial` fit:
        the joint fit then minimises the sum of the cost ratios to the best single fits, so the
        small moment functions are not sacrificed to the lift functions (nor the reverse, as a
        weighting by ``1/max|Phi|`` would do).

    Returns
    -------
    IndicialGroupFit
        Shared poles, per-function ``A0`` and amplitudes and their errors.

    Raises
    ------
    ValueError
        On an empty or unknown ``names``, bad ``weights`` or any error of :func:`fit_indicial`.
    """
    names = tuple(names)
    if not names:
        raise ValueError("names must hold at least one indicial function name")
    for name in names:
        _check_name(name)
    m = _check_mach(mach)
    n = _check_n_lags(n_lags)
    window = _check_tau_max(tau_max)
    start = _check_initial_betas(initial_betas, n)
    canonical = tuple(_CANONICAL_FIT_NAME.get(name, name) for name in names)
    if weights is None:
        # balance the members: each error counts relative to that of the member's own best fit
        singles = [_fit_cached((c,), m, n, window, None, (1.0,)) for c in canonical]
        w = tuple(1.0 / math.sqrt(2.0 * s.cost) if s.cost > 0.0 else 1.0 for s in singles)
    else:
        w = tuple(float(x) for x in weights)
        if len(w) != len(names) or not all(math.isfinite(x) and x > 0.0 for x in w):
            raise ValueError(
                f"weights must hold one positive weight per name ({len(names)}), got {weights!r}"
            )
    raw = _fit_cached(canonical, m, n, window, start, w)
    return IndicialGroupFit(
        names=names,
        mach=m,
        betas=raw.betas,
        a0=raw.a0,
        amplitudes=raw.amplitudes,
        max_abs_error=raw.max_abs_error,
        max_rel_error=raw.max_rel_error,
    )


def fit_error_table(
    mach: float, n_lags_values: tuple[int, ...] = (3, 4, 5, 6, 7, 8)
) -> list[dict[str, float | int | str]]:
    """Fit errors of the distinct mid-chord functions for several numbers of lags.

    Parameters
    ----------
    mach : float
        Mach number [-], > 1.
    n_lags_values : tuple of int, optional
        Numbers of lag terms to tabulate.

    Returns
    -------
    list of dict
        One row per function of :data:`DISTINCT_FIT_NAMES` and ``n_lags``, with keys ``name``,
        ``mach``, ``n_lags``, ``max_abs_error`` and ``max_rel_error`` (default window
        ``tau_max = 40``). ``Phi_cq`` is omitted: its fit is that of ``Phi_cM``.
    """
    rows: list[dict[str, float | int | str]] = []
    for name in DISTINCT_FIT_NAMES:
        for n in n_lags_values:
            fit = fit_indicial(name, mach, n_lags=n)
            rows.append(
                {
                    "name": name,
                    "mach": fit.mach,
                    "n_lags": n,
                    "max_abs_error": fit.max_abs_error,
                    "max_rel_error": fit.max_rel_error,
                }
            )
    return rows


# --------------------------------------------------------------------------------------------
# Incompressible references (docs/physics.md Sect. 6.2)
# --------------------------------------------------------------------------------------------


def wagner_jones() -> IndicialFit:
    """R. T. Jones's approximation of the Wagner function (incompressible plunge step).

    ``phi(s) = 1 - 0.165 exp(-0.0455 s) - 0.335 exp(-0.3 s)``, ``s = U t / b`` [semichords]
    (R. T. Jones, NACA TN-682, 1939). It is *normalised*, ``phi(inf) = 1``: the circulatory lift is
    ``c_l = 2 pi phi(s) alpha`` (lift per unit dynamic pressure and chord), acting at the
    aerodynamic centre at the quarter chord; the apparent-mass impulse comes on top. Note the
    different normalisation from the supersonic functions here (per 2 pi, mid-chord), whose
    incompressible analogue is ``Phi_c -> phi``. Jones's fit is within about 0.006 of the exact
    Wagner function.

    Returns
    -------
    IndicialFit
        ``mach`` and the error fields are ``nan`` (no exact function is tabulated here).
    """
    return IndicialFit(
        name="wagner_jones",
        mach=math.nan,
        a0=1.0,
        amplitudes=(-0.165, -0.335),
        betas=(0.0455, 0.3),
        max_abs_error=math.nan,
        max_rel_error=math.nan,
    )


def kussner_sears_sparks() -> IndicialFit:
    """Sears-Sparks approximation of the Kuessner function (incompressible sharp-edged gust).

    ``psi(s) = 1 - 0.5 exp(-0.13 s) - 0.5 exp(-s)``, ``s = U t / b`` [semichords], with
    ``psi(0) = 0`` (Sears & Sparks, 1941). It is *normalised*, ``psi(inf) = 1``: the gust lift is
    ``c_l = 2 pi psi(s) w_g / U`` (per unit dynamic pressure and chord), acting at the quarter
    chord.

    Returns
    -------
    IndicialFit
        ``mach`` and the error fields are ``nan`` (no exact function is tabulated here).
    """
    return IndicialFit(
        name="kussner_sears_sparks",
        mach=math.nan,
        a0=1.0,
        amplitudes=(-0.5, -0.5),
        betas=(0.13, 1.0),
        max_abs_error=math.nan,
        max_rel_error=math.nan,
    )
