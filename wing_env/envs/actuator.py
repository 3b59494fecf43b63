"""Trailing-edge flap actuator: authority from quasi-steady strip theory, lag and rate limit.

Sign convention: a positive action is a **nose-up** twist moment, i.e. the flap's trailing edge
moves **up** (delta < 0 in the usual trailing-edge-down-positive flap convention).

Quasi-steady Ackeret strip theory at the normal Mach number M (B = sqrt(M^2 - 1)): a flap of
chord c_f deflected by delta (trailing edge down) sees the jump Delta p = 4 q delta / B over its
chord, so per unit span

    lift        L_f = (4 q / B) c_f delta                    at the flap's mid-chord,
    moment      T_f = -(4 q / B) c_f delta (b - c_f / 2)     about the wing's mid-chord,

nose-up positive (the flap's mid-chord lies b - c_f/2 aft of mid-chord). Piston theory replaces
4/B by 4/M. The actuator's maximum moment is T_max = (4 q / B) c_f delta_max (b - c_f / 2) and
the action a in [-1, 1] commands T = a T_max (``model: moment``) or, with ``model: flap``, also
the flap lift L = -a (4 q / B) c_f delta_max. Both act uniformly over the spanwise band
``control.span_start`` .. ``control.span_end`` of the wing configuration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from wing_env.envs.scenario import ActuatorConfig

__all__ = [
    "ActuatorAuthority",
    "flap_authority",
    "lift_curve_slope",
    "parse_command",
    "rate_limited",
]


@dataclass(frozen=True)
class ActuatorAuthority:
    """Generalised forces of the actuator per unit action at one flight condition.

    Attributes
    ----------
    max_moment : float
        Twist moment per unit span at a = +1, nose-up [N m/m].
    max_lift : float
        Lift per unit span at a = +1 [N/m] (negative: the trailing edge moves up); zero for the
        ``moment`` model.
    flap_lift : float
        Magnitude of the flap's lift per unit span at full deflection [N/m] (for either model).
    flap_chord : float
        c_f [m].
    arm : float
        Distance of the flap's mid-chord aft of the wing's mid-chord, b - c_f/2 [m].
    max_deflection : float
        delta_max [rad].
    lift_slope : float
        Quasi-steady lift-curve slope of the theory, 4/B (Ackeret) or 4/M (piston) [1/rad].
    dynamic_pressure : float
        q = rho U_n^2 / 2 [Pa].
    mach : float
        Normal Mach number [-].
    """

    max_moment: float
    max_lift: float
    flap_lift: float
    flap_chord: float
    arm: float
    max_deflection: float
    lift_slope: float
    dynamic_pressure: float
    mach: float

    @property
    def gains(self) -> tuple[float, float]:
        """(moment, lift) per unit action, the weights of the plant's two control columns."""
        return (self.max_moment, self.max_lift)


def lift_curve_slope(theory: str, mach: float) -> float:
    """Quasi-steady 2-D lift-curve slope used for the flap [1/rad].

    Parameters
    ----------
    theory : {"supersonic", "piston"}
        Ackeret 4/sqrt(M^2 - 1) or piston theory 4/M.
    mach : float
        Normal Mach number (> 1) [-].
    """
    if not mach > 1.0:
        raise ValueError(f"mach = {mach}: the flap authority needs supersonic flow (> 1)")
    if theory == "supersonic":
        return 4.0 / math.sqrt(mach * mach - 1.0)
    if theory == "piston":
        return 4.0 / mach
    raise ValueError(
        f"aero.theory = {theory!r}: the flap authority is derived for supersonic flow; "
        "allowed: supersonic, piston"
    )


def flap_authority(
    actuator: ActuatorConfig,
    *,
    theory: str,
    mach: float,
    dynamic_pressure: float,
    semichord: float,
) -> ActuatorAuthority:
    """Actuator authority of a trailing-edge flap (quasi-steady strip theory, module docstring).

    Parameters
    ----------
    actuator : ActuatorConfig
        Flap chord fraction, deflection limit and model (``moment`` or ``flap``).
    theory : str
        Aerodynamic theory of the wing (``supersonic`` or ``piston``).
    mach : float
        Normal Mach number [-].
    dynamic_pressure : float
        q = rho U_n^2 / 2 [Pa].
    semichord : float
        b [m].

    Returns
    -------
    ActuatorAuthority
        Moment and lift per unit action.
    """
    slope = lift_curve_slope(theory, mach)
    c_f = actuator.flap_chord_fraction * 2.0 * semichord
    delta = actuator.max_deflection
    lift = slope * dynamic_pressure * c_f * delta
    arm = semichord - 0.5 * c_f
    return ActuatorAuthority(
        max_moment=lift * arm,
        max_lift=-lift if actuator.model == "flap" else 0.0,
        flap_lift=lift,
        flap_chord=c_f,
        arm=arm,
        max_deflection=delta,
        lift_slope=slope,
        dynamic_pressure=dynamic_pressure,
        mach=mach,
    )


def rate_limited(previous: float, command: float, max_change: float) -> float:
    """One step of a rate limiter: move from ``previous`` toward ``command`` by <= max_change.

    Parameters
    ----------
    previous : float
        Command applied over the previous step (normalised) [-].
    command : float
        New (saturated) command [-].
    max_change : float
        Largest change per step, rate_limit * dt / delta_max [-].
    """
    change = command - previous
    if change > max_change:
        return previous + max_change
    if change < -max_change:
        return previous - max_change
    return command


def _short(value: Any, limit: int = 60) -> str:
    """One-line repr of a value, cut to ``limit`` characters."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def parse_command(action: Any) -> float:
    """The flap command of an action as a float, or a one-line TypeError/ValueError.

    Accepted: a real number (int or float, NumPy scalars too, not a bool), a list of one, or
    an array of shape (1,) or () of an int or float dtype; it must be finite.
    """
    if isinstance(action, (bool, np.bool_)):
        raise TypeError(f"action = {action!r}: expected a real number, not a bool")
    if isinstance(action, (int, float, np.integer, np.floating)):
        value = action
    else:
        try:
            arr = np.asarray(action)
        except (TypeError, ValueError):
            raise TypeError(
                f"action = {_short(action)}: expected a number, a list of 1 number or an "
                "array of shape (1,) or ()"
            ) from None
        if arr.dtype.kind not in "iuf":
            raise TypeError(
                f"action = {_short(action)}: expected real numbers (int or float dtype), "
                f"got dtype {arr.dtype}"
            )
        if arr.shape not in ((1,), ()):
            raise ValueError(f"action: expected shape (1,) or (), got shape {arr.shape}")
        value = arr.reshape(-1)[0]
    try:
        a = float(value)
    except OverflowError:
        a = math.inf
    if not math.isfinite(a):
        raise ValueError(f"action = {_short(action)}: must be finite (allowed [-1, 1])")
    return a
