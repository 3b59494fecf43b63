"""Typed configuration of a wing, its flight condition and its loads.

Every block is a pydantic model with SI units (degrees only in keys ending ``_deg``), on the one
config core of :mod:`wing_env.config_core` (strict YAML, strict numbers: a bool or a string is not
a number, counts are integers, no NaN/inf). Unknown keys and out-of-range values raise
:class:`ConfigError`, whose message names the dotted key, the value and the allowed range.
The defaults are the paper's wing (Qin & Librescu 2003, Table 2 and the material data under it:
/45_6/, AR = 6, unswept, WR+TS, sea level), so ``WingConfig()`` is the default wing and
``configs/wings/paper.yaml`` writes the same values out.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from wing_env.config_core import (
    Block,
    ConfigError,
    apply_overrides_to,
    format_validation_error,
    read_yaml_mapping,
    set_dotted,
    validate_block,
)

__all__ = [
    "MACH_MIN_SUPERSONIC",
    "AeroConfig",
    "BeamPropertiesConfig",
    "BoomConfig",
    "ConfigError",
    "ControlConfig",
    "FlightConfig",
    "GustConfig",
    "MaterialConfig",
    "StructureConfig",
    "WingConfig",
    "WingGeometryConfig",
    "apply_overrides",
    "format_validation_error",
    "load_config",
    "read_yaml_mapping",
]

#: Lowest normal Mach number accepted by the supersonic theory. Strip theory carries the factor
#: 1/sqrt(M^2 - 1) and the indicial functions' last wave leaves the chord at tau_2 = 2M/(M - 1),
#: which grows without bound as M -> 1; below this limit neither is meaningful (docs/physics.md).
MACH_MIN_SUPERSONIC = 1.05

StructuralModel = Literal["WR+TS", "WR+NTS", "FW+TS", "FW+NTS"]
AeroTheory = Literal["supersonic", "incompressible", "piston"]


class MaterialConfig(Block):
    """Orthotropic ply material (in material axes; 1 = fibre direction)."""

    E11: float = Field(206.8e9, gt=0, le=1e13, description="fibre-direction modulus [Pa]")
    E22: float = Field(5.17e9, gt=0, le=1e13, description="transverse modulus [Pa]")
    G12: float = Field(3.10e9, gt=0, le=1e13, description="in-plane shear modulus [Pa]")
    G13: float = Field(2.55e9, gt=0, le=1e13, description="transverse shear modulus 1-3 [Pa]")
    G23: float = Field(2.55e9, gt=0, le=1e13, description="transverse shear modulus 2-3 [Pa]")
    nu12: float = Field(0.25, gt=-1.0, lt=1.0, description="major Poisson ratio [-]")
    rho: float = Field(1528.0, gt=0, le=1e5, description="density [kg/m^3]")

    @model_validator(mode="after")
    def _positive_definite(self) -> MaterialConfig:
        if self.nu12**2 * self.E22 / self.E11 >= 1.0:
            raise ValueError(
                f"nu12 = {self.nu12}: must satisfy nu12^2 < E11/E22 = {self.E11 / self.E22:.4g} "
                "for a positive-definite ply stiffness"
            )
        return self


class WingGeometryConfig(Block):
    """Wing planform and cross-section (midline dimensions, Table 2 footnote a)."""

    chord: float = Field(0.757, gt=0, le=100, description="midline chord 2b [m]")
    depth: float = Field(0.0997, gt=0, le=100, description="midline depth 2d [m]")
    wall_thickness: float = Field(0.0203, gt=0, le=10, description="wall thickness h [m]")
    n_plies: int = Field(6, ge=1, le=200, description="number of identical plies [-]")
    ply_angle_deg: float = Field(
        45.0, ge=-180.0, le=180.0, description="CAS ply angle theta, from +s toward +y [deg]"
    )
    aspect_ratio: float = Field(6.0, gt=0.5, le=100, description="AR = L/b (semispan/semichord)")
    sweep_deg: float = Field(
        0.0, gt=-75.0, lt=75.0, description="geometric sweep Lambda_g, negative forward [deg]"
    )
    section: Literal["biconvex", "box"] = Field("biconvex", description="midline shape")

    @model_validator(mode="after")
    def _thin_walled(self) -> WingGeometryConfig:
        if self.depth >= self.chord:
            raise ValueError(
                f"depth = {self.depth}: must be smaller than chord = {self.chord} (a wing section)"
            )
        if self.wall_thickness >= 0.5 * self.depth:
            raise ValueError(
                f"wall_thickness = {self.wall_thickness}: must be < depth/2 = {0.5 * self.depth} "
                "(thin-walled closed section)"
            )
        return self

    @property
    def semichord(self) -> float:
        """Semichord b [m]."""
        return 0.5 * self.chord

    @property
    def semispan(self) -> float:
        """Semispan L = AR b [m]."""
        return self.aspect_ratio * self.semichord

    @property
    def ply_angle_rad(self) -> float:
        """CAS ply angle [rad]."""
        return math.radians(self.ply_angle_deg)

    @property
    def sweep_rad(self) -> float:
        """Geometric sweep angle [rad]."""
        return math.radians(self.sweep_deg)


class BeamPropertiesConfig(Block):
    """A wing given by beam properties instead of a laminate (e.g. the Goland wing).

    The reference axis is the elastic axis, at ``elastic_axis_offset`` aft of mid-chord. Strain
    energy per unit span (unshearable): EI w''^2 + 2 K w'' phi' + GJ phi'^2 (+ E Gamma phi''^2),
    i.e. a33 = EI, a37 = -K, a77 = GJ, a66 = E Gamma in the thin-walled notation.
    """

    EI: float = Field(gt=0, le=1e14, description="bending stiffness [N m^2]")
    GJ: float = Field(gt=0, le=1e14, description="torsional stiffness [N m^2]")
    bending_twist_coupling: float = Field(
        0.0, ge=-1e14, le=1e14, description="K in 2U' = EI w''^2 + 2K w'' phi' + GJ phi'^2 [N m^2]"
    )
    warping_stiffness: float = Field(0.0, ge=0, le=1e14, description="E Gamma [N m^4]")
    shear_stiffness: float | None = Field(
        None, gt=0, le=1e16, description="transverse shear stiffness a55 [N]; None = rigid"
    )
    mass_per_length: float = Field(gt=0, le=1e6, description="mass per unit span [kg/m]")
    polar_inertia: float = Field(
        gt=0, le=1e6, description="mass polar moment of inertia about the elastic axis [kg m]"
    )
    rotary_inertia: float = Field(
        0.0, ge=0, le=1e6, description="rotary inertia of the section in bending [kg m]"
    )
    elastic_axis_offset: float = Field(
        0.0, ge=-100, le=100, description="elastic axis position aft of mid-chord [m]"
    )
    cg_offset: float = Field(
        0.0, ge=-100, le=100, description="mass centre position aft of the elastic axis [m]"
    )

    @model_validator(mode="after")
    def _coupling_bounded(self) -> BeamPropertiesConfig:
        if self.bending_twist_coupling**2 >= self.EI * self.GJ:
            raise ValueError(
                f"bending_twist_coupling = {self.bending_twist_coupling}: must satisfy "
                f"K^2 < EI*GJ = {self.EI * self.GJ:.4g} (positive-definite strain energy)"
            )
        if self.polar_inertia <= self.mass_per_length * self.cg_offset**2:
            raise ValueError(
                f"polar_inertia = {self.polar_inertia}: must exceed mass_per_length*cg_offset^2 = "
                f"{self.mass_per_length * self.cg_offset**2:.4g} (positive inertia about the CG)"
            )
        return self


class StructureConfig(Block):
    """Beam model variant and its Extended Galerkin discretisation."""

    model: StructuralModel = Field(
        "WR+TS", description="WR/FW = warping restraint / free warping, TS/NTS = (no) shear"
    )
    n_shape: int = Field(7, ge=2, le=20, description="shape functions per field N [-]")
    n_modes: int = Field(5, ge=1, le=40, description="structural modes kept m [-]")
    shear_correction: float = Field(
        1.0, gt=0.0, le=1.0, description="factor on the through-thickness shear A44 [-]"
    )
    structural_damping: float = Field(
        0.0, ge=0.0, lt=1.0, description="modal viscous damping ratio zeta [-]"
    )


class FlightConfig(Block):
    """Flight condition: normal Mach number and the atmosphere."""

    mach_normal: float = Field(2.5, gt=0.0, le=20.0, description="(M_Flight)_n = U_n/a [-]")
    air_density: float = Field(1.225, gt=0.0, le=10.0, description="rho_inf [kg/m^3]")
    speed_of_sound: float = Field(340.29, gt=1.0, le=2000.0, description="a_inf [m/s]")

    @property
    def speed(self) -> float:
        """Normal flight speed U_n = M_n a [m/s]."""
        return self.mach_normal * self.speed_of_sound


class AeroConfig(Block):
    """Aerodynamic theory and its indicial-function approximation."""

    theory: AeroTheory = Field("supersonic", description="indicial-function theory")
    sweep_kinematics: Literal["geometric", "effective"] = Field(
        "geometric", description="tan(Lambda) in the downwash: geometric or the paper's effective"
    )
    n_lags: int = Field(3, ge=1, le=8, description="exponential lag terms per function l [-]")
    pole_sharing: Literal["per_function", "by_input"] = Field(
        "per_function",
        description="fit poles per function, or shared by the functions of one input",
    )


class GustConfig(Block):
    """Sharp-edged gust, Eq. (16): w_G = V_G H(t) (optionally of finite length)."""

    velocity: float = Field(15.0, ge=-200.0, le=200.0, description="V_G, upward positive [m/s]")
    duration: float | None = Field(
        None, gt=0.0, le=1e4, description="gust length in time [s]; None = persistent"
    )


class BoomConfig(Block):
    """Sonic-boom / blast N-wave, Eq. (18)."""

    pressure_hat: float = Field(
        1e-3, ge=-1.0, le=1.0, description="P_m hat = b P_m / (2 b1 U_n^2) [-]"
    )
    tau_p: float = Field(40.0, gt=0.0, le=1e5, description="positive phase duration tau_p [-]")
    r: float = Field(2.0, ge=1.0, le=2.0, description="pulse length factor r (1 blast, 2 boom)")


class ControlConfig(Block):
    """Spanwise band of the trailing-edge actuator's distributed twist moment (and lift)."""

    span_start: float = Field(0.5, ge=0.0, lt=1.0, description="band start, eta = y/L [-]")
    span_end: float = Field(1.0, gt=0.0, le=1.0, description="band end, eta = y/L [-]")

    @model_validator(mode="after")
    def _ordered(self) -> ControlConfig:
        if self.span_end <= self.span_start:
            raise ValueError(
                f"span_end = {self.span_end}: must exceed span_start = {self.span_start}"
            )
        return self


class WingConfig(Block):
    """The whole configuration: structure, flight condition, aerodynamics and loads."""

    material: MaterialConfig = MaterialConfig()
    wing: WingGeometryConfig = WingGeometryConfig()
    structure: StructureConfig = StructureConfig()
    flight: FlightConfig = FlightConfig()
    aero: AeroConfig = AeroConfig()
    beam: BeamPropertiesConfig | None = Field(
        None, description="beam properties; when given they replace the laminate route"
    )
    gust: GustConfig = GustConfig()
    boom: BoomConfig = BoomConfig()
    control: ControlConfig = ControlConfig()

    @model_validator(mode="after")
    def _consistent(self) -> WingConfig:
        if self.aero.theory == "supersonic" and self.flight.mach_normal <= MACH_MIN_SUPERSONIC:
            raise ValueError(
                f"flight.mach_normal = {self.flight.mach_normal}: the supersonic theory needs "
                f"mach_normal > {MACH_MIN_SUPERSONIC}"
            )
        if self.aero.theory == "piston" and self.flight.mach_normal <= 1.0:
            raise ValueError(
                f"flight.mach_normal = {self.flight.mach_normal}: piston theory needs > 1"
            )
        if (
            self.beam is not None
            and self.beam.shear_stiffness is None
            and self.structure.model.endswith("+TS")
        ):
            raise ValueError(
                f"structure.model = {self.structure.model}: a shear-deformable model needs "
                "beam.shear_stiffness (allowed without it: WR+NTS, FW+NTS)"
            )
        n_dof = self.structure.n_shape * (3 if self.structure.model.endswith("+TS") else 2)
        if self.structure.n_modes > n_dof:
            raise ValueError(
                f"structure.n_modes = {self.structure.n_modes}: must be <= the {n_dof} degrees "
                f"of freedom of {self.structure.model} with n_shape = {self.structure.n_shape}"
            )
        return self

    def with_updates(self, updates: dict[str, Any]) -> WingConfig:
        """Return a validated copy with dotted-key updates, e.g. ``{"wing.aspect_ratio": 7}``."""
        data = self.model_dump()
        for key, value in updates.items():
            set_dotted(data, key, value)
        return validate_block(WingConfig, data, source="updates")


def apply_overrides(config: WingConfig, overrides: list[str] | tuple[str, ...]) -> WingConfig:
    """Apply ``dotted.key=value`` overrides (values parsed as strict YAML) and re-validate.

    Parameters
    ----------
    config : WingConfig
        Base configuration (not modified).
    overrides : list of str
        Items ``a.b=v``; ``v`` is parsed by the strict YAML reader of
        :mod:`wing_env.config_core` (``7``, ``0.5``, ``1e-3``, ``WR+TS``, ``null``); a quoted
        ``'"2.5"'`` is a string, so it is an error for a numeric key.

    Returns
    -------
    WingConfig
        The validated new configuration.
    """
    return apply_overrides_to(WingConfig, config, overrides)


def load_config(path: str | Path | None = None, overrides: list[str] | None = None) -> WingConfig:
    """Load a YAML wing configuration (defaults: the paper's wing) and apply overrides.

    Parameters
    ----------
    path : str or Path, optional
        YAML file; ``None`` gives the paper's wing (``configs/wings/paper.yaml``).
    overrides : list of str, optional
        ``dotted.key=value`` items applied after the file.

    Returns
    -------
    WingConfig
        The validated configuration.

    Raises
    ------
    ConfigError
        Unreadable file, bad YAML, unknown key or out-of-range value (the message names it).
    """
    data: dict[str, Any] = {}
    source = ""
    if path is not None:
        source = str(path)
        data = read_yaml_mapping(path)
    config = validate_block(WingConfig, data, source=source)
    if overrides:
        config = apply_overrides(config, overrides)
    return config
