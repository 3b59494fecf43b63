"""Typed scenario configuration of the gust-alleviation environment, loaded from YAML.

A scenario fixes everything about an episode that is not the wing itself: the control interval
and episode length, the flight Mach number (fixed or drawn per episode from a grid), the
actuator, the random event schedule, the reward weights, the failure limit and the observation
options. The wing is a :class:`wing_env.config.WingConfig` given separately; a scenario may name
its own (``wing``: a shipped wing name from ``configs/wings`` or a YAML path, plus
``wing_overrides``), which the env uses when no ``config`` is passed
(:meth:`ScenarioConfig.wing_config`).

Units are SI (degrees only in keys ending ``_deg``), except the paper's nondimensional blast
parameters ``pressure_hat`` (P_m hat) and ``tau_p`` (positive-phase length in tau = U_n t / b),
which follow Eq. (18) and the ``boom`` block of the wing configuration. Ranges are pairs
``[low, high]`` from which a value is drawn uniformly per event. Errors raise
:class:`wing_env.config.ConfigError` naming the dotted key, the value and the allowed range
(unknown keys list the allowed ones), in the style of :mod:`wing_env.config`.

The shipped scenarios are the package files ``wing_env/configs/scenarios/*.yaml`` (the v0/v1
set, :func:`scenario_names`; the repository's ``configs/scenarios`` is the same folder) and
``wing_env/configs/scenarios/v2/*.yaml`` (the v2 set, ``scenario_names("v2")``: flight at
altitude, design gusts, structural limits; ``wing_env/GustAlleviation-v2`` resolves names
there). Each set has its own names, so ``gust`` of v1 and ``gust`` of v2 never mix.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, field_validator, model_serializer, model_validator

from wing_env.config import WingConfig, load_config
from wing_env.config_core import (
    Block,
    ConfigError,
    apply_overrides_to,
    read_yaml_mapping,
    short_repr,
    validate_block,
)
from wing_env.flight.atmosphere import ALTITUDE_MAX_M
from wing_env.flight.boom import BoomSource
from wing_env.flight.gusts import (
    GRADIENT_MAX_M,
    GRADIENT_MIN_M,
    FlightProfile,
    turbulence_scale_length,
)
from wing_env.resources import config_dir, config_file, config_names

__all__ = [
    "SCENARIO_DIR",
    "SCENARIO_SETS",
    "WING_DIR",
    "ActuatorConfig",
    "AltitudeRange",
    "BoomEvents",
    "BoomSourceConfig",
    "DiscreteGustEvents",
    "EventsConfig",
    "FailureConfig",
    "FlightProfileConfig",
    "GustEvents",
    "MachRange",
    "ObservationConfig",
    "RewardConfig",
    "ScenarioConfig",
    "TurbulenceEvents",
    "apply_scenario_overrides",
    "load_scenario",
    "scenario_names",
]

#: Folder of the shipped scenario files (package resource ``wing_env/configs/scenarios``).
SCENARIO_DIR = config_dir("scenarios")

#: Scenario sets: ``v1`` (also v0's) in ``configs/scenarios``, ``v2`` in ``configs/scenarios/v2``.
SCENARIO_SETS = ("v1", "v2")

#: Folder of the shipped wing files (package resource ``wing_env/configs/wings``), for the
#: scenario key ``wing``.
WING_DIR = config_dir("wings")

#: Largest number of plants of a scenario's flight grid (altitudes x Mach numbers): each needs a
#: plant built when the env is made.
MAX_FLIGHT_POINTS = 200

#: Largest number of events of one kind per episode (the active-event bookkeeping uses one bit
#: of a 64-bit integer per event).
MAX_EVENTS_PER_KIND = 20

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")
_PATH_SEP = re.compile(r"[/\\]")

ActuatorModel = Literal["moment", "flap"]
TurbulenceSpectrum = Literal["dryden", "von_karman"]


def _ordered(name: str, pair: tuple[float, float]) -> None:
    if pair[0] > pair[1]:
        raise ValueError(f"{name} = {list(pair)}: low must be <= high")


def _check_count(count: tuple[int, int]) -> None:
    lo, hi = count
    if lo < 0 or hi > MAX_EVENTS_PER_KIND or lo > hi:
        raise ValueError(f"count = {list(count)}: allowed 0 <= min <= max <= {MAX_EVENTS_PER_KIND}")


def _check_pair(
    name: str, pair: tuple[float, float], lo: float, hi: float, *, open_low: bool = False
) -> None:
    a, b = pair
    low_ok = a > lo if open_low else a >= lo
    if not (math.isfinite(a) and math.isfinite(b) and low_ok and b <= hi):
        sym = ">" if open_low else ">="
        raise ValueError(f"{name} = {list(pair)}: allowed range {sym} {lo} and <= {hi}")
    _ordered(name, pair)


class MachRange(Block):
    """Normal Mach number drawn per episode from the grid low, low + step, ..., <= high."""

    low: float = Field(gt=1.0, le=20.0, description="lowest normal Mach number [-]")
    high: float = Field(gt=1.0, le=20.0, description="highest normal Mach number [-]")
    step: float = Field(0.1, gt=0.0, le=10.0, description="grid spacing [-]")

    @model_validator(mode="after")
    def _check(self) -> MachRange:
        _ordered("range", (self.low, self.high))
        if (self.high - self.low) / self.step > 200:
            raise ValueError(
                f"step = {self.step}: gives more than 200 grid points between {self.low} and "
                f"{self.high} (each needs a plant)"
            )
        return self

    @property
    def grid(self) -> tuple[float, ...]:
        """Grid of normal Mach numbers [-] (plants are precomputed on it)."""
        n = int(math.floor((self.high - self.low) / self.step + 1e-9))
        return tuple(round(self.low + k * self.step, 10) for k in range(n + 1))


class AltitudeRange(Block):
    """Geometric altitude drawn per episode from the grid low, low + step, ..., <= high [m].

    Each grid altitude replaces the wing's ``flight.altitude_m`` (ICAO standard atmosphere,
    :mod:`wing_env.flight.atmosphere`); with a :class:`MachRange` the env's plants are every
    (altitude, Mach) pair of the two grids, one drawn uniformly per episode.
    """

    low: float = Field(ge=0.0, le=ALTITUDE_MAX_M, description="lowest altitude [m]")
    high: float = Field(ge=0.0, le=ALTITUDE_MAX_M, description="highest altitude [m]")
    step: float = Field(1000.0, gt=0.0, le=ALTITUDE_MAX_M, description="grid spacing [m]")

    @model_validator(mode="after")
    def _check(self) -> AltitudeRange:
        _ordered("range", (self.low, self.high))
        if (self.high - self.low) / self.step > MAX_FLIGHT_POINTS:
            raise ValueError(
                f"step = {self.step}: gives more than {MAX_FLIGHT_POINTS} grid points between "
                f"{self.low} and {self.high} (each needs a plant)"
            )
        return self

    @property
    def grid(self) -> tuple[float, ...]:
        """Grid of geometric altitudes [m] (plants are precomputed on it)."""
        n = int(math.floor((self.high - self.low) / self.step + 1e-9))
        return tuple(round(self.low + k * self.step, 6) for k in range(n + 1))


class ActuatorConfig(Block):
    """Trailing-edge flap that sets the actuator's authority (docs/env.md, "Actuator")."""

    model: ActuatorModel = Field(
        "moment", description="moment: the flap's twist moment only; flap: moment and lift"
    )
    flap_chord_fraction: float = Field(
        0.2, gt=0.0, lt=1.0, description="flap chord c_f as a fraction of the chord 2b [-]"
    )
    max_deflection_deg: float = Field(
        10.0, gt=0.0, le=45.0, description="flap deflection limit delta_max [deg]"
    )
    time_constant: float | None = Field(
        None, gt=0.0, le=10.0, description="first-order actuator lag T_a [s]; null = none"
    )
    rate_limit_deg_s: float | None = Field(
        None, gt=0.0, le=1e5, description="flap deflection rate limit [deg/s]; null = none"
    )

    @property
    def max_deflection(self) -> float:
        """delta_max [rad]."""
        return math.radians(self.max_deflection_deg)


class GustEvents(Block):
    """Sharp-edged gusts, Eq. (16): w_G = V_G [H(t - t_0) - H(t - t_0 - t_g)]."""

    count: tuple[int, int] = Field((1, 1), description="[min, max] gusts per episode")
    velocity: tuple[float, float] = Field(
        (5.0, 25.0), description="[low, high] of the gust intensity |V_G| [m/s]"
    )
    random_sign: bool = Field(True, description="upward or downward with equal probability")
    onset: tuple[float, float] = Field((0.0, 0.25), description="[low, high] onset time [s]")
    persistent_probability: float = Field(
        0.5, ge=0.0, le=1.0, description="probability that a gust never ends [-]"
    )
    length: tuple[float, float] = Field(
        (0.02, 0.2), description="[low, high] length of a finite gust [s]"
    )

    @model_validator(mode="after")
    def _check(self) -> GustEvents:
        _check_count(self.count)
        _check_pair("velocity", self.velocity, 0.0, 200.0)
        _check_pair("onset", self.onset, 0.0, 1e4)
        _check_pair("length", self.length, 0.0, 1e4, open_low=True)
        return self


class BoomSourceConfig(Block):
    """A supersonic aircraft whose sonic boom reaches the wing (:mod:`wing_env.flight.boom`).

    Per N-wave the distance r from its flight path is drawn uniformly from ``distance_m``; the
    overpressure dp and duration dt follow from Whitham's far-field law in Carlson's form at the
    wing's air (same altitude: dp ~ p (l / r)^(3/4), dt ~ r^(1/4) / a), and the load is Eq. (18)
    with P_m = dp 2b, tau_p = U_n (dt / 2) / b and r = 2.
    """

    distance_m: tuple[float, float] = Field(
        (1000.0, 10000.0), description="[low, high] of the distance from the source's path [m]"
    )
    mach: float = Field(2.0, gt=1.0, le=20.0, description="the source's flight Mach number [-]")
    length_m: float = Field(61.66, gt=0.0, le=1000.0, description="the source's length l [m]")
    shape_factor: float = Field(0.10, gt=0.0, le=1.0, description="Carlson's shape factor K_s")
    reflection_factor: float = Field(
        1.0, gt=0.0, le=2.0, description="K_r: 1 in free air, about 2 after a ground reflection"
    )

    @model_validator(mode="after")
    def _check(self) -> BoomSourceConfig:
        _check_pair("distance_m", self.distance_m, self.length_m, 1e6)
        return self

    def source(self) -> BoomSource:
        """The :class:`wing_env.flight.boom.BoomSource` of these parameters."""
        return BoomSource(self.mach, self.length_m, self.shape_factor)


class BoomEvents(Block):
    """Sonic-boom / blast N-waves, Eq. (18): L_b = P_m (1 - tau/tau_p) on [0, r tau_p).

    Either the nondimensional ranges ``pressure_hat``, ``tau_p`` and ``r`` (v1), or a ``source``
    (:class:`BoomSourceConfig`): N-waves from a stated distance, r = 2; a source replaces the
    three ranges (they are then unused).
    """

    count: tuple[int, int] = Field((0, 0), description="[min, max] N-waves per episode")
    pressure_hat: tuple[float, float] = Field(
        (2e-4, 1e-3), description="[low, high] of |P_m hat| = b P_m / (2 b1 U_n^2) [-]"
    )
    tau_p: tuple[float, float] = Field(
        (10.0, 50.0), description="[low, high] positive-phase duration tau_p [tau]"
    )
    r: tuple[float, float] = Field(
        (1.0, 2.0), description="[low, high] pulse length factor (1 blast, 2 sonic boom) [-]"
    )
    random_sign: bool = Field(False, description="upward (false) or either sign (true)")
    onset: tuple[float, float] = Field((0.0, 0.25), description="[low, high] onset time [s]")
    source: BoomSourceConfig | None = Field(
        None, description="N-waves from a source at a drawn distance; null = the ranges above"
    )

    @model_validator(mode="after")
    def _check(self) -> BoomEvents:
        _check_count(self.count)
        _check_pair("pressure_hat", self.pressure_hat, 0.0, 1.0)
        _check_pair("tau_p", self.tau_p, 0.0, 1e5, open_low=True)
        _check_pair("r", self.r, 1.0, 2.0)
        _check_pair("onset", self.onset, 0.0, 1e4)
        return self

    @model_serializer(mode="wrap")
    def _without_source(self, handler: Any) -> dict[str, Any]:
        # without a source the block dumps as before sources existed (same config hash)
        data = handler(self)
        if self.source is None and "source" not in self.model_fields_set:
            data.pop("source", None)
        return data


class FlightProfileConfig(Block):
    """Inputs of the CS-25.341(a)(6) flight-profile alleviation factor F_g (docs/physics.md)."""

    landing_weight_ratio: float = Field(
        0.6, gt=0.0, le=1.0, description="R_1 = max landing / max take-off weight [-]"
    )
    zero_fuel_weight_ratio: float = Field(
        0.5, gt=0.0, le=1.0, description="R_2 = max zero-fuel / max take-off weight [-]"
    )
    max_operating_altitude_m: float = Field(
        18288.0, ge=0.0, lt=76200.0, description="Z_mo, maximum operating altitude [m]"
    )

    def profile(self) -> FlightProfile:
        """The :class:`wing_env.flight.gusts.FlightProfile` of these inputs."""
        return FlightProfile(
            self.landing_weight_ratio, self.zero_fuel_weight_ratio, self.max_operating_altitude_m
        )


class DiscreteGustEvents(Block):
    """CS-25.341(a) / FAR 25.341(a) discrete "1 - cos" gusts (:mod:`wing_env.flight.gusts`).

    U(s) = (U_ds/2)(1 - cos(pi s/H)) over 0 <= s <= 2H of the distance flown into the gust, with
    U_ds = U_ref(h) F_g (H/107 m)^(1/6) in EAS at the wing's altitude h, flown as a true air
    velocity U_ds sqrt(rho_0/rho). H is drawn uniformly from ``gradient_distance`` per gust.
    """

    count: tuple[int, int] = Field((0, 0), description="[min, max] discrete gusts per episode")
    gradient_distance: tuple[float, float] = Field(
        (9.0, 107.0), description="[low, high] of the gust gradient H [m] (9-107 m)"
    )
    random_sign: bool = Field(True, description="upward or downward with equal probability")
    onset: tuple[float, float] = Field((0.0, 0.25), description="[low, high] onset time [s]")
    design_speed: Literal["cruise", "dive"] = Field(
        "cruise", description="U_ref between V_B and V_C (cruise) or at V_D (dive: half)"
    )
    flight_profile: FlightProfileConfig = FlightProfileConfig()

    @model_validator(mode="after")
    def _check(self) -> DiscreteGustEvents:
        _check_count(self.count)
        _check_pair("gradient_distance", self.gradient_distance, GRADIENT_MIN_M, GRADIENT_MAX_M)
        _check_pair("onset", self.onset, 0.0, 1e4)
        return self


class TurbulenceEvents(Block):
    """Continuous vertical turbulence: a Dryden or von Karman shaping filter on white noise.

    ``length_scale`` null takes the vertical scale length of MIL-F-8785C at the wing's altitude
    (:func:`wing_env.flight.gusts.turbulence_scale_length`: 533.4 m Dryden, 762 m von Karman
    above 2000 ft; the low-altitude form below); a number is used as given (v1).
    """

    probability: float = Field(
        0.0, ge=0.0, le=1.0, description="probability that an episode has turbulence [-]"
    )
    spectrum: TurbulenceSpectrum = Field("von_karman", description="vertical-gust spectrum")
    length_scale: float | None = Field(
        762.0,
        gt=0.0,
        le=1e5,
        description="turbulence scale length L_w [m]; null = MIL-F-8785C at the wing's altitude",
    )
    sigma: tuple[float, float] = Field(
        (1.0, 4.0), description="[low, high] of the rms vertical gust velocity sigma_w [m/s]"
    )

    @model_validator(mode="after")
    def _check(self) -> TurbulenceEvents:
        _check_pair("sigma", self.sigma, 0.0, 100.0)
        return self

    def scale_length(self, altitude_m: float) -> float:
        """L_w [m]: ``length_scale``, or MIL-F-8785C's at ``altitude_m`` [m] when it is null."""
        if self.length_scale is not None:
            return self.length_scale
        return turbulence_scale_length(altitude_m, self.spectrum)


class EventsConfig(Block):
    """The random event schedule of an episode."""

    gust: GustEvents = GustEvents()
    boom: BoomEvents = BoomEvents()
    turbulence: TurbulenceEvents = TurbulenceEvents()
    discrete_gust: DiscreteGustEvents = DiscreteGustEvents()

    @model_serializer(mode="wrap")
    def _without_unused(self, handler: Any) -> dict[str, Any]:
        # a scenario without discrete gusts dumps as before they existed (same config hash)
        data = handler(self)
        if "discrete_gust" not in self.model_fields_set and self.discrete_gust.count[1] == 0:
            data.pop("discrete_gust", None)
        return data


class RewardConfig(Block):
    """Reward r = -(q_w (w_tip/w_ref)^2 + q_phi (phi_tip/phi_ref)^2 + r_u a^2)."""

    q_w: float = Field(1.0, ge=0.0, le=1e6, description="weight of the tip deflection [-]")
    q_phi: float = Field(1.0, ge=0.0, le=1e6, description="weight of the tip twist [-]")
    r_u: float = Field(0.1, ge=0.0, le=1e6, description="weight of the action [-]")
    reference_gust: float = Field(
        15.0, gt=0.0, le=200.0, description="V_G of the reference gust (w_ref, phi_ref) [m/s]"
    )


class FailureConfig(Block):
    """Structural failure: a limit exceeded terminates the episode (:mod:`wing_env.envs.limits`).

    |tip deflection| is always limited; root strain, tip twist and root torque when set.
    """

    tip_deflection: float | None = Field(
        None, gt=0.0, le=1e3, description="limit on |w_tip| [m]; null = half the semispan"
    )
    root_strain: float | None = Field(
        None,
        gt=0.0,
        le=0.1,
        description="limit on |root surface strain| (kappa z_max) [-]; null = not checked "
        "(v2 scenarios: 0.004, a CFRP design allowable)",
    )
    tip_twist_deg: float | None = Field(
        None,
        gt=0.0,
        le=45.0,
        description="limit on |tip twist| [deg]; null = not checked (v2: within the linear "
        "aerodynamics, see wing_env.envs.limits.linear_twist_bound)",
    )
    root_torque: float | None = Field(
        None, gt=0.0, le=1e9, description="limit on |root torque| [N m]; null = not checked"
    )
    penalty: bool = Field(True, description="charge a failure step (see penalty_mode)")
    penalty_mode: Literal["episode", "remaining"] = Field(
        "episode",
        description="episode: a whole episode at the limit deflection (v1, Markov); "
        "remaining: the steps left at the limit deflection (v0)",
    )

    @model_serializer(mode="wrap")
    def _without_unused(self, handler: Any) -> dict[str, Any]:
        # without the structural limits the block dumps as before they existed (v1's hashes)
        return _drop_unset_defaults(self, handler(self), _V2_FAILURE_KEYS)


#: Keys added for v2 that a block leaves out of its dump when not given and at their default,
#: so that v1's scenarios dump (and hash) as before they existed.
_V2_FAILURE_KEYS = ("root_strain", "tip_twist_deg", "root_torque")
_V2_OBSERVATION_KEYS = ("altitude", "preview_distance", "preview_noise_std")


def _drop_unset_defaults(block: Block, data: dict[str, Any], keys: tuple[str, ...]) -> dict:
    """``data`` without those of ``keys`` not given in ``block`` and equal to their default."""
    fields = type(block).model_fields
    for key in keys:
        if key not in block.model_fields_set and getattr(block, key) == fields[key].default:
            data.pop(key, None)
    return data


class ObservationConfig(Block):
    """Observation options."""

    noise_std: float = Field(
        0.0, ge=0.0, le=100.0, description="Gaussian sensor noise, in scaled units [-]"
    )
    events: bool = Field(False, description="append the disturbance about to act (preview)")
    mach: bool = Field(False, description="append the episode's Mach number, scaled to [-1, 1]")
    altitude: bool = Field(
        False, description="append the episode's altitude, scaled to [-1, 1] (with altitude)"
    )
    preview_distance: float | None = Field(
        None,
        gt=0.0,
        le=1e4,
        description="append the vertical gust measured this far ahead of the wing (nose probe "
        "/ LIDAR; lead time = distance / flight speed) [m]; null = no preview",
    )
    preview_noise_std: float = Field(
        0.0, ge=0.0, le=100.0, description="Gaussian noise of the previewed gust [m/s]"
    )
    bound: float = Field(
        100.0, gt=1.0, le=1e6, description="observation bounds +-bound (values clipped) [-]"
    )

    @model_serializer(mode="wrap")
    def _without_unused(self, handler: Any) -> dict[str, Any]:
        # without the altitude and preview entries the block dumps as before they existed
        # (v1's config hashes, results/standard-v1/results.json)
        return _drop_unset_defaults(self, handler(self), _V2_OBSERVATION_KEYS)


class ScenarioConfig(Block):
    """A whole scenario (see the module docstring and ``configs/scenarios``)."""

    name: str = Field("custom", description="scenario name")
    description: str = Field("", description="one-line description")
    duration: float = Field(0.5, gt=0.0, le=3600.0, description="episode length [s]")
    dt: float = Field(1e-3, gt=0.0, le=1.0, description="control interval [s]")
    mach: MachRange | None = Field(
        None, description="Mach drawn per episode; null = the wing's flight.mach_normal"
    )
    altitude: AltitudeRange | None = Field(
        None, description="altitude drawn per episode [m]; null = the wing's flight.altitude_m"
    )
    actuator: ActuatorConfig = ActuatorConfig()
    events: EventsConfig = EventsConfig()
    reward: RewardConfig = RewardConfig()
    failure: FailureConfig = FailureConfig()
    observation: ObservationConfig = ObservationConfig()
    wing: str | None = Field(
        None,
        description="the scenario's wing: a shipped name (configs/wings/<name>.yaml) or a YAML "
        "path; null = the paper's wing. Used when the env gets no config",
    )
    wing_overrides: tuple[str, ...] = Field(
        (), description="dotted.key=value overrides applied to the scenario's wing"
    )

    def wing_config(self) -> WingConfig:
        """The scenario's wing: ``wing`` (or the paper's wing) with ``wing_overrides`` applied.

        Raises
        ------
        ConfigError
            Unknown shipped name (the message lists them), unreadable or invalid wing file, or
            an invalid override.
        """
        path: Any = None  # a file path or a shipped resource
        if self.wing is not None:
            if self.wing.endswith((".yaml", ".yml")):
                path = Path(self.wing)
            else:
                names = config_names("wings")
                if self.wing not in names:
                    raise ConfigError(
                        f"scenario error: wing = {short_repr(self.wing)}: unknown; allowed: "
                        f"{', '.join(names)} (or a path to a .yaml file)"
                    )
                path = config_file("wings", self.wing)
        return load_config(path, list(self.wing_overrides))

    @field_validator("name", "description")
    @classmethod
    def _one_line(cls, text: str, info) -> str:  # noqa: ANN001 (pydantic's ValidationInfo)
        limit = 64 if info.field_name == "name" else 500
        if len(text) > limit or _CONTROL.search(text):
            raise ValueError(f"must be at most {limit} characters without control characters")
        if info.field_name == "name" and (not text.strip() or _PATH_SEP.search(text)):
            raise ValueError("must be a non-blank name without a slash or backslash")
        return text

    @model_serializer(mode="wrap")
    def _without_altitude(self, handler: Any) -> dict[str, Any]:
        # a scenario without an altitude grid dumps as before it existed (same config hash)
        data = handler(self)
        if self.altitude is None and "altitude" not in self.model_fields_set:
            data.pop("altitude", None)
        return data

    @property
    def flight_grid(self) -> tuple[tuple[float | None, float | None], ...]:
        """The (altitude [m], normal Mach [-]) pairs of the env's plants, altitude-major.

        None stands for the wing's own value (``flight.altitude_m`` / ``flight.mach_normal``).
        """
        alts = (None,) if self.altitude is None else self.altitude.grid
        machs = (None,) if self.mach is None else self.mach.grid
        return tuple((h, m) for h in alts for m in machs)

    @model_validator(mode="after")
    def _consistent(self) -> ScenarioConfig:
        n_points = len(self.flight_grid)
        if n_points > MAX_FLIGHT_POINTS:
            raise ValueError(
                f"altitude = {self.altitude.model_dump()}: {n_points} (altitude, Mach) pairs "
                f"with the Mach grid; allowed at most {MAX_FLIGHT_POINTS} (each needs a plant)"
            )
        if self.observation.altitude and self.altitude is None:
            raise ValueError(
                "observation.altitude = True: needs an altitude grid (the key altitude)"
            )
        n = self.duration / self.dt
        if round(n) < 1 or abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ValueError(
                f"duration = {self.duration}: must be a whole number (>= 1) of dt = {self.dt} "
                f"steps (got {n:.6g})"
            )
        if round(n) > 10_000_000:
            raise ValueError(f"duration = {self.duration}: more than 1e7 steps of dt")
        if self.observation.preview_distance is not None and self.events.turbulence.probability:
            raise ValueError(
                f"observation.preview_distance = {self.observation.preview_distance}: a preview "
                "sensor measures the discrete gusts only; allowed with "
                "events.turbulence.probability = 0"
            )
        for kind in ("gust", "boom", "discrete_gust"):
            ev = getattr(self.events, kind)
            if ev.count[1] > 0 and ev.onset[0] >= self.duration:
                raise ValueError(
                    f"events.{kind}.onset = {list(ev.onset)}: low must be < duration = "
                    f"{self.duration} [s]"
                )
        return self

    @property
    def n_steps(self) -> int:
        """Steps per episode, duration / dt."""
        return int(round(self.duration / self.dt))


def _check_set(scenario_set: str) -> None:
    if scenario_set not in SCENARIO_SETS:
        raise ConfigError(
            f"scenario_set = {short_repr(scenario_set)}: allowed {', '.join(SCENARIO_SETS)}"
        )


def _set_dir(scenario_set: str) -> Any:
    folder = config_dir("scenarios")
    return folder if scenario_set == "v1" else folder / scenario_set


def scenario_names(scenario_set: str = "v1") -> tuple[str, ...]:
    """Names of the shipped scenarios of a set.

    Parameters
    ----------
    scenario_set : {"v1", "v2"}
        ``v1``: ``wing_env/configs/scenarios/<name>.yaml`` (the v0/v1 env's); ``v2``:
        ``wing_env/configs/scenarios/v2/<name>.yaml``.
    """
    _check_set(scenario_set)
    if scenario_set == "v1":
        return config_names("scenarios")
    folder = _set_dir(scenario_set)
    return tuple(
        sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))
    )


def scenario_file(name: str, scenario_set: str = "v1") -> Any:
    """The shipped file of a scenario name in a set (a readable resource).

    Raises
    ------
    ConfigError
        Unknown set or name (the message lists the set's names).
    """
    names = scenario_names(scenario_set)
    if name not in names:
        extra = "" if scenario_set == "v1" else f" (set {scenario_set})"
        raise ConfigError(
            f"scenario = {short_repr(name)}: unknown{extra}; allowed: {', '.join(names)} "
            "(or a path to a .yaml file)"
        )
    return _set_dir(scenario_set) / f"{name}.yaml"


def apply_scenario_overrides(
    scenario: ScenarioConfig, overrides: list[str] | tuple[str, ...]
) -> ScenarioConfig:
    """Apply ``dotted.key=value`` overrides (values parsed as YAML) and re-validate.

    Parameters
    ----------
    scenario : ScenarioConfig
        Base scenario (not modified).
    overrides : sequence of str
        Items such as ``events.gust.count=[2, 3]`` or ``actuator.time_constant=0.005``.

    Returns
    -------
    ScenarioConfig
        The validated new scenario.
    """
    return apply_overrides_to(ScenarioConfig, scenario, overrides, "scenario")


def load_scenario(
    scenario: str | Path | ScenarioConfig = "gust",
    overrides: list[str] | tuple[str, ...] = (),
    scenario_set: str = "v1",
) -> ScenarioConfig:
    """Load a scenario by name, from a YAML file, or pass one through, then apply overrides.

    Parameters
    ----------
    scenario : str, Path or ScenarioConfig
        A shipped name (:func:`scenario_names`), a path to a YAML file, or a config.
    overrides : sequence of str
        ``dotted.key=value`` items applied afterwards.
    scenario_set : {"v1", "v2"}
        The set a name is looked up in (:func:`scenario_names`).

    Returns
    -------
    ScenarioConfig
        The validated scenario.

    Raises
    ------
    ConfigError
        Unknown name (the message lists the shipped ones), unreadable file, bad YAML, unknown
        key or out-of-range value.
    """
    if isinstance(scenario, ScenarioConfig):
        cfg = scenario
    else:
        path = Path(scenario)
        if not (isinstance(scenario, Path) or str(scenario).endswith((".yaml", ".yml"))):
            path = scenario_file(str(scenario), scenario_set)
        data = read_yaml_mapping(path, "scenario")
        data.setdefault("name", path.stem)
        cfg = validate_block(ScenarioConfig, data, what="scenario", source=str(path))
    if overrides:
        cfg = apply_scenario_overrides(cfg, tuple(overrides))
    return cfg
