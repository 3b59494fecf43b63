"""Gust-load alleviation on a composite wing in supersonic flight (Gymnasium environment).

The class docstring of :class:`GustAlleviationEnv` is the specification. The environment steps
the exact sampled aeroelastic plant of :func:`wing_env.pipeline.build_plant`, augmented with the
actuator lag and the turbulence filter when a scenario asks for them, by one matrix product per
step; every event is pre-sampled into per-step disturbance columns at reset.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from wing_env.config import MACH_MIN_SUPERSONIC, ConfigError, WingConfig, load_config
from wing_env.envs.actuator import ActuatorAuthority, flap_authority, rate_limited
from wing_env.envs.events import (
    DiscreteFilter,
    Event,
    NWave,
    SharpEdgedGust,
    Turbulence,
    discretize_filter,
    on_grid,
    realise,
    sample_schedule,
    shaping_filter,
)
from wing_env.envs.scenario import (
    ActuatorConfig,
    ScenarioConfig,
    TurbulenceEvents,
    load_scenario,
)
from wing_env.model.discretize import DiscretePlant, discretize
from wing_env.model.response import gust_history, simulate
from wing_env.pipeline import build_beam, build_plant
from wing_env.structure.beam import field_matrices

__all__ = [
    "BatchSpec",
    "EnvPlant",
    "GustAlleviationEnv",
    "References",
    "env_plant",
    "reference_response",
]

logger = logging.getLogger(__name__)

OBS_MODES = ("sensors", "full")
RENDER_MODES = ("rgb_array",)
RESET_OPTIONS = ("events", "mach", "state")
#: Sensor channels: (plant output, observation name).
SENSORS = (
    ("w_hat_tip", "w_hat_tip"),
    ("phi_tip", "phi_tip"),
    ("theta_x_tip", "theta_x_tip"),
    ("w_hat_tip_rate", "w_hat_tip_rate"),
    ("phi_tip_rate", "phi_tip_rate"),
    ("theta_x_tip_rate", "theta_x_tip_rate"),
)
DISTURBANCE_NAMES = ("w_G", "p_b_right", "p_b_left_next", "turbulence_noise")


# --- the augmented plant --------------------------------------------------------------------


@dataclass(frozen=True)
class EnvPlant:
    """The discrete system the environment steps (plant + actuator lag + turbulence filter).

    x[k+1] = Phi x[k] + Gamma_u a[k] + Gamma_d d[k], with the action a in [-1, 1] (after
    saturation and rate limit) and the disturbances d = [w_G (ZOH, m/s), p_b^+[k] (N/m),
    p_b^-[k+1] (N/m), sigma_w e_k (m/s, the turbulence filter's held white noise)].

    Attributes
    ----------
    Phi : ndarray (n, n)
        Transition matrix over one step dt.
    Gamma_u : ndarray (n, 1)
        Input per unit action (the flap's moment, and lift for ``actuator.model: flap``).
    Gamma_d : ndarray (n, 4)
        Disturbance inputs, columns :data:`DISTURBANCE_NAMES` (zero columns when absent).
    C : ndarray (p, n)
        Outputs ``output_names``: the plant's eight outputs (w_hat = w/2b, rad, per-tau rates,
        N m), then ``turbulence_w_G`` [m/s] and ``actuator_state`` [-] when present.
    dt : float
        Step [s].
    dt_tau : float
        Step in tau = U_n t / b.
    state_names, output_names, disturbance_names : tuple of str
        Names.
    blocks : dict of str to slice
        ``modes``, ``modal_rates``, ``aero_lags``, ``gust_lags`` (the plant), ``actuator``
        (lag state, normalised moment) and ``turbulence`` (filter states, m/s) when present.
    base : DiscretePlant
        The sampled aeroelastic plant without augmentation.
    authority : ActuatorAuthority
        Moment and lift per unit action.
    mach : float
        Normal Mach number.
    A, B : ndarray
        Continuous system in seconds: x' = A x + B [a, w_G, p_b, sigma_w e] (inputs held).
    turbulence : DiscreteFilter or None
        The sampled shaping filter (its noise gain is in Gamma_d and B).
    """

    Phi: np.ndarray
    Gamma_u: np.ndarray
    Gamma_d: np.ndarray
    C: np.ndarray
    dt: float
    dt_tau: float
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    disturbance_names: tuple[str, ...]
    blocks: dict[str, slice]
    base: DiscretePlant
    authority: ActuatorAuthority
    mach: float
    A: np.ndarray
    B: np.ndarray
    turbulence: DiscreteFilter | None

    @property
    def n_states(self) -> int:
        """Number of states n."""
        return self.Phi.shape[0]

    def output(self, name: str) -> np.ndarray:
        """Row of C of a named output."""
        return self.C[self.output_names.index(name)]

    def to_control(self, continuous: bool = False):
        """python-control ``StateSpace`` of this system.

        Parameters
        ----------
        continuous : bool
            False: the discrete system (dt [s]) with inputs [action, w_G, p_b_right,
            p_b_left_next, turbulence_noise], states exactly the env's. True: the continuous
            system in seconds with inputs [action, w_G, p_b, turbulence_noise]; its ZOH sample
            with dt reproduces Phi and the action, w_G and noise columns.
        """
        import control

        states = list(self.state_names)
        outputs = list(self.output_names)
        if continuous:
            return control.ss(
                self.A,
                self.B,
                self.C,
                np.zeros((self.C.shape[0], self.B.shape[1])),
                inputs=["action", "w_G", "p_b", "turbulence_noise"],
                outputs=outputs,
                states=states,
            )
        B = np.hstack([self.Gamma_u, self.Gamma_d])
        return control.ss(
            self.Phi,
            B,
            self.C,
            np.zeros((self.C.shape[0], B.shape[1])),
            self.dt,
            inputs=["action", *self.disturbance_names],
            outputs=outputs,
            states=states,
        )


@functools.lru_cache(maxsize=256)
def _base_plant(cfg: WingConfig, dt: float, mach: float) -> DiscretePlant:
    return build_plant(cfg, dt, mach=mach)


def _flight_speed(cfg: WingConfig, mach: float) -> float:
    """Speed through the frozen turbulence, U_inf = U_n / cos(Lambda) [m/s]."""
    return mach * cfg.flight.speed_of_sound / math.cos(cfg.wing.sweep_rad)


@functools.lru_cache(maxsize=256)
def env_plant(
    cfg: WingConfig,
    dt: float,
    mach: float,
    actuator: ActuatorConfig,
    turbulence: TurbulenceEvents | None,
) -> EnvPlant:
    """Build (cached per argument set) the augmented plant the env steps.

    Parameters
    ----------
    cfg : WingConfig
        Wing.
    dt : float
        Step [s].
    mach : float
        Normal Mach number [-].
    actuator : ActuatorConfig
        Flap (authority), lag and model.
    turbulence : TurbulenceEvents or None
        Spectrum and length scale of the turbulence filter; None: no filter states.

    Returns
    -------
    EnvPlant
        Exact ZOH/FOH sample of the continuous augmented system.
    """
    base = _base_plant(cfg, dt, mach)
    cont = base.continuous
    sc = cont.scaling
    auth = flap_authority(
        actuator,
        theory=cfg.aero.theory,
        mach=mach,
        dynamic_pressure=sc.dynamic_pressure,
        semichord=sc.semichord,
    )
    g = np.array(auth.gains)
    tu = sc.time_unit
    n0 = base.n_states
    lag = actuator.time_constant
    dfilt = None
    filt = None
    if turbulence is not None:
        filt = shaping_filter(
            turbulence.spectrum, turbulence.length_scale, _flight_speed(cfg, mach)
        )
        dfilt = discretize_filter(filt, dt)
    n_lag = 1 if lag is not None else 0
    n_f = filt.n_states if filt is not None else 0
    n = n0 + n_lag + n_f
    blocks = dict(base.blocks)
    names = list(base.state_names)
    ia = n0
    fs = slice(n0 + n_lag, n)
    if n_lag:
        blocks["actuator"] = slice(ia, ia + 1)
        names.append("actuator_state")
    if n_f:
        blocks["turbulence"] = fs
        names += [f"turbulence_{i + 1}" for i in range(n_f)]
    # continuous system in tau
    A = np.zeros((n, n))
    A[:n0, :n0] = cont.A
    Bu = np.zeros((n, 1))
    Bg = np.zeros((n, 1))
    Bb = np.zeros((n, 1))
    Bn = np.zeros((n, 1))
    Bg[:n0] = cont.B_g
    Bb[:n0] = cont.B_b
    if n_lag:
        A[:n0, ia] = cont.B_u @ g
        A[ia, ia] = -tu / lag
        Bu[ia, 0] = tu / lag
    else:
        Bu[:n0, 0] = cont.B_u @ g
    if n_f:
        A[fs, fs] = filt.A * tu
        A[:n0, fs] = cont.B_g @ filt.C
        Bn[fs] = filt.B * (dfilt.gain * tu)
    C = np.zeros((cont.C.shape[0], n))
    C[:, :n0] = cont.C
    out_names = list(cont.output_names)
    extra = []
    if n_f:
        row = np.zeros(n)
        row[fs] = filt.C[0]
        extra.append(row)
        out_names.append("turbulence_w_G")
    if n_lag:
        row = np.zeros(n)
        row[ia] = 1.0
        extra.append(row)
        out_names.append("actuator_state")
    if extra:
        C = np.vstack([C, *extra])
    if not n_lag and not n_f:
        Phi = base.Phi
        Gamma_u = base.Gamma_u @ g[:, None]
        Gamma_d = np.hstack([base.Gamma_g, base.Gamma_b0, base.Gamma_b1, np.zeros((n, 1))])
    else:
        aug = dataclasses.replace(
            cont,
            A=A,
            B_u=np.hstack([Bu, Bn]),
            B_g=Bg,
            B_b=Bb,
            C=C,
            D_g=np.zeros((C.shape[0], 1)),
            state_names=tuple(names),
            blocks=blocks,
            output_names=tuple(out_names),
            control_names=("action", "turbulence_noise"),
        )
        d = discretize(aug, dt)
        Phi = d.Phi
        Gamma_u = d.Gamma_u[:, :1]
        Gamma_d = np.hstack([d.Gamma_g, d.Gamma_b0, d.Gamma_b1, d.Gamma_u[:, 1:]])
    for arr in (Phi, Gamma_u, Gamma_d, C):
        arr.flags.writeable = False
    return EnvPlant(
        Phi=Phi,
        Gamma_u=Gamma_u,
        Gamma_d=Gamma_d,
        C=C,
        dt=float(dt),
        dt_tau=base.dt_tau,
        state_names=tuple(names),
        output_names=tuple(out_names),
        disturbance_names=DISTURBANCE_NAMES,
        blocks=blocks,
        base=base,
        authority=auth,
        mach=float(mach),
        A=_readonly(A / tu),
        B=_readonly(np.hstack([Bu, Bg, Bb, Bn]) / tu),
        turbulence=dfilt,
    )


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


# --- references -----------------------------------------------------------------------------


@dataclass(frozen=True)
class References:
    """Open-loop peaks of the reference gust response (reward and observation scales).

    The reference gust is a persistent sharp-edged gust V_ref from t = 0, with zero action, at
    the episode's Mach number, sampled with the env's dt over one episode. The window stops at
    the first sample where |tip deflection| exceeds the failure limit (deterministic fallback
    for open-loop unstable plants above the divergence or flutter Mach, and for very soft ones).

    Attributes
    ----------
    outputs : dict of str to float
        Peak |y| of each plant output over the window (w_hat, rad, per-tau rates, N m).
    states : ndarray (n0,)
        Peak |x_i| of each plant state over the window.
    stable : bool
        Whether the open-loop plant is stable (all |eig(Phi)| < 1).
    window : int
        Samples in the window.
    reached_limit : bool
        Whether the window was cut at the failure limit.
    velocity : float
        V_ref [m/s].
    """

    outputs: dict[str, float]
    states: np.ndarray
    stable: bool
    window: int
    reached_limit: bool
    velocity: float


@functools.lru_cache(maxsize=256)
def reference_response(
    cfg: WingConfig, dt: float, mach: float, n_steps: int, velocity: float, limit: float
) -> References:
    """Open-loop peaks of the reference gust (see :class:`References`), cached.

    Parameters
    ----------
    cfg : WingConfig
        Wing.
    dt : float
        Step [s].
    mach : float
        Normal Mach number [-].
    n_steps : int
        Episode length in steps.
    velocity : float
        V_ref [m/s].
    limit : float
        Failure limit on |tip deflection| [m].
    """
    plant = _base_plant(cfg, dt, mach)
    tau = np.arange(n_steps + 1) * plant.dt_tau
    resp = simulate(plant, n_steps, gust=gust_history(tau, velocity, None))
    w = np.abs(resp["w_hat_tip"]) * plant.scaling.deflection_unit
    over = np.nonzero(w > limit)[0]
    stop = int(over[0]) + 1 if over.size else len(w)
    outputs = {
        name: float(np.max(np.abs(resp.outputs[:stop, j])))
        for j, name in enumerate(resp.output_names)
    }
    states = _readonly(np.max(np.abs(resp.states[:stop]), axis=0))
    stable = bool(np.max(np.abs(np.linalg.eigvals(plant.Phi))) < 1.0)
    return References(outputs, states, stable, stop, bool(over.size), float(velocity))


def _state_scales(plant: EnvPlant, refs: References, sigma_max: float) -> np.ndarray:
    """Scale of each state for the ``full`` observation (reference peaks, floored per block)."""
    n0 = plant.base.n_states
    scales = np.ones(plant.n_states)
    for name in ("modes", "modal_rates", "aero_lags", "gust_lags"):
        sl = plant.blocks[name]
        peaks = refs.states[sl]
        top = float(peaks.max()) if peaks.size else 0.0
        floor = max(1e-3 * top, 1e-12)
        scales[sl] = np.maximum(peaks, floor)
    scales[:n0] = np.where(scales[:n0] > 0, scales[:n0], 1.0)
    if "turbulence" in plant.blocks and plant.turbulence is not None:
        std = np.sqrt(np.diag(plant.turbulence.covariance))
        scales[plant.blocks["turbulence"]] = std * (sigma_max if sigma_max > 0 else 1.0)
    return scales


# --- per-Mach tables ------------------------------------------------------------------------


class _Table:
    """Everything a step needs at one Mach number, precomputed (matrices over the row z)."""

    def __init__(
        self,
        plant: EnvPlant,
        refs: References,
        scenario: ScenarioConfig,
        obs_mode: str,
        mach_span: tuple[float, float],
        limit: float,
    ) -> None:
        self.plant = plant
        self.refs = refs
        n = plant.n_states
        base = plant.base
        C = plant.C
        self.n = n
        ob = scenario.observation
        n_noise = len(SENSORS) if (ob.noise_std > 0 and obs_mode == "sensors") else 0
        # row z = [x (n) | u | w_G, p+, p-next, noise | 1 | sensor noise]
        self.iu = n
        self.iw, self.ip, self.il, self.ie = n + 1, n + 2, n + 3, n + 4
        self.ione = n + 5
        self.inoise = n + 6
        self.width = n + 6 + n_noise
        M = np.zeros((self.width, n))
        M[:n] = plant.Phi.T
        M[n] = plant.Gamma_u[:, 0]
        M[n + 1 : n + 5] = plant.Gamma_d.T
        self.M = M
        out = plant.output_names
        lag = "actuator" in plant.blocks
        turb = plant.turbulence is not None
        rows = {name: C[out.index(name)] for name in out}
        sc = base.scaling
        self.authority = plant.authority
        v_ref = refs.velocity
        p_ref = (
            plant.authority.lift_slope * sc.dynamic_pressure * 2 * sc.semichord * (v_ref / sc.speed)
        )
        self.w_ref = max(refs.outputs["w_hat_tip"], 1e-12)
        self.phi_ref = max(refs.outputs["phi_tip"], 1e-12)
        cols: list[np.ndarray] = []
        obs_names: list[str] = []

        def col() -> np.ndarray:
            c = np.zeros(self.width)
            cols.append(c)
            return c

        if obs_mode == "sensors":
            for j, (out_name, obs_name) in enumerate(SENSORS):
                c = col()
                c[:n] = rows[out_name] / max(refs.outputs[out_name], 1e-12)
                if n_noise:
                    c[self.inoise + j] = ob.noise_std
                obs_names.append(obs_name)
            c = col()
            if lag:
                c[plant.blocks["actuator"]] = 1.0
            else:
                c[self.iu] = 1.0
            obs_names.append("actuator")
        else:
            self.scales = _state_scales(plant, refs, scenario.events.turbulence.sigma[1])
            for i in range(n):
                c = col()
                c[i] = 1.0 / self.scales[i]
                obs_names.append(plant.state_names[i])
            c = col()
            c[self.iu] = 1.0
            obs_names.append("last_action")
        if ob.events:
            c = col()
            c[self.iw] = 1.0 / v_ref
            if turb:
                c[:n] += rows["turbulence_w_G"] / v_ref
            obs_names.append("w_G")
            c = col()
            c[self.ip] = 1.0 / p_ref
            obs_names.append("p_b")
        if ob.mach:
            c = col()
            lo, hi = mach_span
            c[self.ione] = 0.0 if hi <= lo else (2 * plant.mach - lo - hi) / (hi - lo)
            obs_names.append("mach")
        self.n_obs = len(cols)
        self.obs_names = tuple(obs_names)
        # reward rows (exact, no noise)
        c = col()
        c[:n] = rows["w_hat_tip"] / self.w_ref
        c = col()
        c[:n] = rows["phi_tip"] / self.phi_ref
        self.ir = self.n_obs
        # info rows: tip deflection [m], tip twist, root bending moment, root torque, control
        # moment, gust velocity, blast load; then the state sum (non-finite check)
        self.iinfo = len(cols)
        c = col()
        c[:n] = rows["w_hat_tip"] * sc.deflection_unit
        col()[:n] = rows["phi_tip"]
        col()[:n] = rows["root_bending_moment"]
        col()[:n] = rows["root_torque"]
        c = col()
        if lag:
            c[plant.blocks["actuator"]] = plant.authority.max_moment
        else:
            c[self.iu] = plant.authority.max_moment
        c = col()
        c[self.iw] = 1.0
        if turb:
            c[:n] = rows["turbulence_w_G"]
        col()[self.ip] = 1.0
        self.isum = len(cols)
        col()[:n] = 1.0
        self.Y = np.ascontiguousarray(np.column_stack(cols))
        # reward matrices over x (n) and a
        cw = rows["w_hat_tip"] / self.w_ref
        cp = rows["phi_tip"] / self.phi_ref
        rw = scenario.reward
        self.Q = rw.q_w * np.outer(cw, cw) + rw.q_phi * np.outer(cp, cp)
        self.R = np.array([[rw.r_u]])
        self.N = np.zeros((n, 1))
        self.penalty = (
            rw.q_w * (limit / (sc.deflection_unit * self.w_ref)) ** 2
            if scenario.failure.penalty
            else 0.0
        )
        self.blast_unit = sc.blast_force_per_span(1.0)
        self.chol = None
        if turb:
            P = plant.turbulence.covariance
            w, V = np.linalg.eigh(0.5 * (P + P.T))
            self.chol = V * np.sqrt(np.clip(w, 0.0, None))
        for arr in (self.M, self.Y, self.Q, self.R, self.N):
            arr.flags.writeable = False


class _Buffer:
    """The episode's rows z_k = [x_k, a_k, d_k, 1, noise_k], k = 0..n_steps, and views."""

    def __init__(self, n_steps: int, table: _Table) -> None:
        self.Z = np.zeros((n_steps + 1, table.width))
        self.Z[:, table.ione] = 1.0
        self.rows = list(self.Z)
        self.xs = [r[: table.n] for r in self.rows]
        self.gust_written = False
        self.blast_written = False


# --- the environment ------------------------------------------------------------------------


@dataclass(frozen=True)
class BatchSpec:
    """The per-episode tables and constants of a :class:`GustAlleviationEnv`, for batching.

    Attributes
    ----------
    tables : tuple
        Per-Mach step tables (one per grid point; internal layout, read by
        :class:`~wing_env.envs.vector.GustAlleviationVectorEnv`).
    failure_limit : float
        Limit on |tip deflection| [m].
    bound : float
        Observation clip bound [-].
    max_change : float or None
        Largest change of the applied action per step (rate limit) [-], None without.
    q_w, q_phi, r_u : float
        Reward weights (see the env's reward).
    sample_gust, sample_boom : bool
        Whether the scenario draws sharp-edged gusts / N-waves.
    """

    tables: tuple[Any, ...]
    failure_limit: float
    bound: float
    max_change: float | None
    q_w: float
    q_phi: float
    r_u: float
    sample_gust: bool
    sample_boom: bool


class GustAlleviationEnv(gym.Env[np.ndarray, np.ndarray]):
    r"""Alleviate gust and sonic-boom loads on a composite wing in supersonic flight.

    ## Description

    A cantilevered, thin-walled composite wing (Qin & Librescu 2003; default: the paper's
    /45_6/ CAS wing, AR = 6, unswept, WR+TS) flies at a normal Mach number M_n (default 2.5,
    below its divergence Mach 2.88) through sharp-edged gusts (Eq. 16), sonic-boom or blast
    N-waves (Eq. 18) and continuous turbulence (Dryden or von Karman). The agent commands a
    trailing-edge flap on the outboard half span that acts as a distributed twist moment (and,
    optionally, the flap's lift) to keep the tip deflection and twist small.

    The dynamics are linear and exact at the sample times: each step of dt seconds (default
    1 ms) is x[k+1] = Phi x[k] + Gamma_u a[k] + Gamma_d d[k] with the transition and input
    matrices of the exact zero-/first-order hold of the aeroelastic state-space model
    (``docs/physics.md``; tau = U_n t / b, converted once by the plant's ``Scaling``); the
    state x holds the structural modes, their rates, the aerodynamic and gust lag states and,
    when used, the actuator lag and the turbulence filter states (``env.unwrapped.plant``).
    Above the divergence or flutter Mach the open-loop plant is unstable; the env still works.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the flap command a, saturated to [-1, 1] (always), then
    rate-limited (``actuator.rate_limit_deg_s``) and, with ``actuator.time_constant``, passed
    through a first-order lag whose state is part of x.

    | Num | Action       | Min | Max | Unit                                                   |
    |-----|--------------|-----|-----|--------------------------------------------------------|
    | 0   | flap command | -1  | 1   | a: twist moment a * T_max, nose-up positive [N m/m]    |

    T_max = (4 q / B) c_f delta_max (b - c_f/2), B = sqrt(M_n^2 - 1), is the quasi-steady
    moment of the flap (default 20 % chord, +-10 deg) about mid-chord (``docs/env.md``): 6192
    N m/m at the default wing and M_n = 2.5 (q = 443 kPa). A positive action moves the trailing
    edge up; with ``actuator.model: flap`` it also adds the flap's lift -a (4 q / B) c_f
    delta_max (20.4 kN/m at full deflection). Float64 arrays are accepted; a NaN/inf action, a
    shape other than (1,) or a non-float dtype raises and leaves the state untouched.

    ## Observation Space

    ``obs_mode="sensors"`` (default), float32, each entry scaled by its open-loop peak under
    the reference gust (below), bounds +-``observation.bound`` (default 100, values clipped):

    | Num | Observation     | Scale                  | Unit of the raw value               |
    |-----|-----------------|------------------------|-------------------------------------|
    | 0   | w_hat_tip       | peak of w_tip / 2b     | tip deflection / chord 2b [-]       |
    | 1   | phi_tip         | peak of phi_tip        | tip twist, nose-up [rad]            |
    | 2   | theta_x_tip     | peak of theta_x_tip    | tip bending rotation [rad]          |
    | 3   | w_hat_tip_rate  | peak of d w_hat / dtau | per tau = U_n t / b [-]             |
    | 4   | phi_tip_rate    | peak of d phi / dtau   | [rad per tau]                       |
    | 5   | theta_x_rate    | peak of d theta_x/dtau | [rad per tau]                       |
    | 6   | actuator        | 1                      | lag state, or the last applied a [-]|

    with optional Gaussian sensor noise of std ``observation.noise_std`` on entries 0-5.
    ``obs_mode="full"``: the whole state x (n entries, each divided by its reference peak;
    turbulence states by their stationary std at the largest sigma_w), then the last applied
    action. Both modes may append ``observation.events`` (the disturbance about to act:
    w_G / V_ref and p_b / L_ref, L_ref = (4/B) q (2b) V_ref / U_n, for preview control) and
    ``observation.mach`` ((2 M - M_lo - M_hi) / (M_hi - M_lo)). The event signal is not
    observed by default.

    ## Rewards

    With the reward evaluated on the state x[k] at which a[k] is applied (a = the applied,
    saturated and rate-limited action):

        r_k = -(q_w (w_tip/w_ref)^2 + q_phi (phi_tip/phi_ref)^2 + r_u a^2)
            = -(x^T Q x + a^T R a + 2 x^T N a),
        Q = q_w c_w c_w^T / w_ref^2 + q_phi c_phi c_phi^T / phi_ref^2,  R = [[r_u]],  N = 0,

    c_w, c_phi the rows of ``plant.C`` for w_hat_tip and phi_tip, w_ref, phi_ref the open-loop
    peaks of the reference gust (``reward.reference_gust``, default 15 m/s, persistent, from
    t = 0, zero action, same Mach and dt, over one episode; the window stops where the tip
    deflection first exceeds the failure limit, the deterministic fallback for unstable
    plants). ``env.unwrapped.cost_matrices()`` returns (Q, R, N), so
    ``control.dlqr(plant.Phi, plant.Gamma_u, Q, R, N)`` solves exactly the reward's problem.
    On a failure step the remaining steps are charged at the cost of the limit deflection,
    (n_steps - k - 1) q_w (limit / 2b w_ref)^2 (``failure.penalty``), so failing never pays.
    Default weights q_w = q_phi = 1, r_u = 0.1.

    ## Starting State

    The wing at rest (x = 0, actuator at 0). With turbulence, the filter states are drawn from
    their stationary distribution, so w_G is stationary from t = 0. The events are drawn from
    the scenario's ranges with ``np_random`` (``env.unwrapped.schedule``); with a Mach range,
    M_n is drawn uniformly from its grid (plants precomputed).

    ## Episode End

    1. Termination: |tip deflection| > ``failure.tip_deflection`` (default half the semispan,
       1.14 m), ``info["failure"] = "tip_deflection"``.
    2. Termination: a non-finite state, ``info["failure"] = "non_finite"``.
    3. Truncation: the episode's physical length ``duration`` (default 0.5 s = 500 steps).

    Stepping an ended episode raises until ``reset``.

    ## Info

    Physical values at the new sample time, SI: ``time`` [s], ``tip_deflection`` [m],
    ``tip_twist`` [rad], ``root_bending_moment`` [N m], ``root_torque`` [N m],
    ``control_moment`` [N m/m], ``action_applied`` [-], ``gust_velocity`` [m/s] (sharp-edged
    plus turbulence), ``blast_load`` [N/m], ``events`` (the active events), ``failure``. The
    reset info adds ``mach`` and ``schedule``.

    ## Arguments

    ```python
    >>> import gymnasium as gym
    >>> import wing_env
    >>> env = gym.make("wing_env/GustAlleviation-v0", scenario="gust", obs_mode="sensors")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape
    (7,)

    ```

    | Parameter     | Type                         | Default     | Description                   |
    |---------------|------------------------------|-------------|-------------------------------|
    | `scenario`    | str, Path or ScenarioConfig  | `"gust"`    | a shipped name (gust, boom,   |
    |               |                              |             | turbulence, mixed, saturated, |
    |               |                              |             | mach-random) or a YAML file   |
    | `config`      | WingConfig, str/Path or None | scenario    | the wing (`configs/wings`);   |
    |               |                              |             | None: the scenario's `wing`   |
    |               |                              |             | (default the paper wing)      |
    | `obs_mode`    | str                          | `"sensors"` | `"sensors"` or `"full"`       |
    | `render_mode` | str or None                  | None        | `"rgb_array"`                 |
    | `overrides`   | sequence of str              | ()          | scenario `dotted.key=value`   |
    | `dt`          | float or None                | scenario    | control interval [s]          |
    | `duration`    | float or None                | scenario    | episode length [s]            |

    ``reset(options=...)`` accepts ``events`` (a sequence of SharpEdgedGust / NWave /
    Turbulence replacing the random schedule), ``mach`` (a grid value) and ``state`` (an
    initial state of the augmented plant). The registered ``max_episode_steps`` is 500 (the
    default 0.5 s at 1 ms); pass ``max_episode_steps`` to ``gymnasium.make`` for other lengths.

    ## Version History

    * v0: Initial version (sharp-edged gusts, N-waves, Dryden/von Karman turbulence; moment
      or flap actuator with lag and rate limit; sensors/full observations).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig = "gust",
        config: WingConfig | str | Path | None = None,
        *,
        obs_mode: str = "sensors",
        render_mode: str | None = None,
        overrides: Sequence[str] = (),
        dt: float | None = None,
        duration: float | None = None,
        **unknown: Any,
    ) -> None:
        if unknown:
            allowed = "scenario, config, obs_mode, render_mode, overrides, dt, duration"
            raise TypeError(
                f"GustAlleviationEnv: unknown option(s) {', '.join(map(repr, unknown))}; "
                f"allowed: {allowed}"
            )
        if obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode = {obs_mode!r}: allowed {', '.join(OBS_MODES)}")
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode = {render_mode!r}: allowed {', '.join(RENDER_MODES)} or None"
            )
        if isinstance(overrides, str):
            overrides = (overrides,)
        extra = list(overrides)
        if dt is not None:
            extra.append(f"dt={float(dt)!r}")
        if duration is not None:
            extra.append(f"duration={float(duration)!r}")
        sc = load_scenario(scenario, tuple(extra))
        if isinstance(config, WingConfig):
            cfg = config
        elif config is None:
            cfg = sc.wing_config()  # the scenario's wing (default: the paper's wing)
        elif isinstance(config, (str, Path)):
            cfg = load_config(config)
        else:
            raise ConfigError(
                f"config = {config!r}: allowed a WingConfig, a path to a YAML file, or None"
            )
        if sc.observation.noise_std > 0 and obs_mode != "sensors":
            raise ConfigError("observation.noise_std > 0: sensor noise needs obs_mode='sensors'")
        self.scenario = sc
        self.config = cfg
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self._n_steps = sc.n_steps
        if sc.mach is None:
            grid: tuple[float, ...] = (float(cfg.flight.mach_normal),)
        else:
            grid = sc.mach.grid
            if cfg.aero.theory == "supersonic" and grid[0] <= MACH_MIN_SUPERSONIC:
                raise ConfigError(
                    f"scenario error: mach.low = {sc.mach.low}: the supersonic theory needs "
                    f"> {MACH_MIN_SUPERSONIC}"
                )
        self.mach_grid = grid
        self._limit = (
            sc.failure.tip_deflection
            if sc.failure.tip_deflection is not None
            else 0.5 * cfg.wing.semispan
        )
        turb_cfg = sc.events.turbulence if sc.events.turbulence.probability > 0 else None
        span = (grid[0], grid[-1])
        tables = []
        for mach in grid:
            plant = env_plant(cfg, sc.dt, mach, sc.actuator, turb_cfg)
            refs = reference_response(
                cfg, sc.dt, mach, self._n_steps, sc.reward.reference_gust, self._limit
            )
            if not refs.stable:
                logger.info(
                    "open-loop plant unstable at M_n = %.4g (references: %d samples)",
                    mach,
                    refs.window,
                )
            tables.append(_Table(plant, refs, sc, obs_mode, span, self._limit))
        n_obs = {t.n_obs for t in tables}
        if len(n_obs) != 1:
            raise ConfigError(
                "obs_mode='full': the plant's state size changes over the Mach grid "
                f"{grid[0]}..{grid[-1]}; use obs_mode='sensors'"
            )
        self._tables = tuple(tables)
        self._buffers: dict[int, _Buffer] = {}
        bound = sc.observation.bound
        self._bound = float(bound)
        self.observation_space = spaces.Box(
            low=-bound, high=bound, shape=(tables[0].n_obs,), dtype=np.float32
        )
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(1,), dtype=np.float32)
        self.observation_names = tables[0].obs_names
        ac = sc.actuator
        self._max_change = (
            None
            if ac.rate_limit_deg_s is None
            else ac.rate_limit_deg_s * sc.dt / ac.max_deflection_deg
        )
        rw = sc.reward
        self._q_w, self._q_phi, self._r_u = rw.q_w, rw.q_phi, rw.r_u
        self._sample_gust = sc.events.gust.count[1] > 0
        self._sample_boom = sc.events.boom.count[1] > 0
        self._figure = None
        self._select(0)
        self.schedule: tuple[Event, ...] = ()
        self._changes: tuple[tuple[int, int], ...] = ((self._n_steps + 2, 0),)
        self._ci = 0
        self._next_k = self._n_steps + 2
        self._code = 0
        self._evs: tuple[Event, ...] = ()
        self._event_cache: dict[int, tuple[Event, ...]] = {0: ()}
        self._k = 0
        self._stop = -1  # no episode yet: step() needs reset() first
        self._u = 0.0
        self._cost_x = 0.0

    # -- public properties ------------------------------------------------------------------

    @property
    def dt(self) -> float:
        """Control interval [s]."""
        return self.scenario.dt

    @property
    def n_steps(self) -> int:
        """Steps per episode."""
        return self._n_steps

    @property
    def plant(self) -> EnvPlant:
        """The augmented discrete system stepped in this episode (its Mach)."""
        return self._tab.plant

    @property
    def mach(self) -> float:
        """Normal Mach number of this episode [-]."""
        return self._tab.plant.mach

    @property
    def references(self) -> References:
        """Open-loop reference peaks of this episode's Mach number."""
        return self._tab.refs

    @property
    def authority(self) -> ActuatorAuthority:
        """Actuator moment and lift per unit action at this episode's Mach number."""
        return self._tab.authority

    @property
    def failure_limit(self) -> float:
        """Limit on |tip deflection| [m]."""
        return self._limit

    def batch_spec(self) -> BatchSpec:
        """What a batched implementation of this env needs (the vector env's template)."""
        return BatchSpec(
            tables=self._tables,
            failure_limit=self._limit,
            bound=self._bound,
            max_change=self._max_change,
            q_w=self._q_w,
            q_phi=self._q_phi,
            r_u=self._r_u,
            sample_gust=self._sample_gust,
            sample_boom=self._sample_boom,
        )

    @property
    def state(self) -> np.ndarray:
        """Current state x_k of the augmented plant (a copy; ``plant.state_names``)."""
        return self._buf.xs[self._k].copy()

    @state.setter
    def state(self, value: np.ndarray) -> None:
        x = np.asarray(value, dtype=float)
        n = self._tab.n
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"state: expected {n} finite values, got shape {x.shape}")
        self._buf.xs[self._k][:] = x
        self._observe(self._k)

    def cost_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Q, R, N) with r_k = -(x^T Q x + a^T R a + 2 x^T N a) over the plant's state x."""
        t = self._tab
        return t.Q.copy(), t.R.copy(), t.N.copy()

    def disturbance_history(self) -> np.ndarray:
        """The episode's disturbances d_k, k = 0..n_steps-1, shape (n_steps, 4) (a copy).

        Columns :data:`DISTURBANCE_NAMES`; x[k+1] = Phi x[k] + Gamma_u a[k] + Gamma_d d[k].
        Known in advance only to a clairvoyant controller (``agents.lqr.Clairvoyant``).
        """
        t = self._tab
        return self._Z[: self._n_steps, t.iw : t.ie + 1].copy()

    def observation_model(self) -> dict[str, np.ndarray]:
        """Linear map of the observation: obs = H x + D_u a_prev + D_d d + diag(noise_std) e.

        Returns
        -------
        dict
            ``H`` (n_obs, n), ``D_u`` (n_obs,) on the last applied action, ``D_d`` (n_obs, 4)
            on the disturbances, ``noise_std`` (n_obs,) of the Gaussian sensor noise, ``bias``
            (n_obs,) constant terms (before clipping to the observation bounds).
        """
        t = self._tab
        Y = t.Y[:, : t.n_obs]
        noise = np.zeros(t.n_obs)
        if t.width > t.inoise:
            noise = np.abs(Y[t.inoise :]).max(axis=0)
        return {
            "H": Y[: t.n].T.copy(),
            "D_u": Y[t.iu].copy(),
            "D_d": Y[t.iw : t.ie + 1].T.copy(),
            "noise_std": noise,
            "bias": Y[t.ione].copy(),
        }

    # -- episode ------------------------------------------------------------------------------

    def _select(self, index: int) -> None:
        tab = self._tables[index]
        self._tab = tab
        buf = self._buffers.get(tab.width)
        if buf is None:
            buf = self._buffers[tab.width] = _Buffer(self._n_steps, tab)
        self._buf = buf
        self._Z = buf.Z
        self._rows = buf.rows
        self._xs = buf.xs
        self._M = tab.M
        self._Y = tab.Y

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: draw the Mach number and the events, put the wing at rest.

        Parameters
        ----------
        seed : int, optional
            Seeds ``np_random`` (the only source of randomness).
        options : dict, optional
            ``events`` (sequence of events replacing the random schedule), ``mach`` (a grid
            value), ``state`` (initial state of the augmented plant).

        Returns
        -------
        observation : ndarray
            First observation.
        info : dict
            Physical values (see the class docstring) plus ``mach`` and ``schedule``.
        """
        super().reset(seed=seed)
        rng = self.np_random
        events = mach = x0 = None
        if options:
            bad = set(options) - set(RESET_OPTIONS)
            if bad:
                raise ValueError(
                    f"reset options {sorted(bad)}: unknown; allowed: {', '.join(RESET_OPTIONS)}"
                )
            events, mach, x0 = options.get("events"), options.get("mach"), options.get("state")
        if mach is not None:
            diffs = [abs(m - float(mach)) for m in self.mach_grid]
            index = int(np.argmin(diffs))
            if diffs[index] > 1e-9:
                raise ValueError(
                    f"reset option mach = {mach}: allowed the grid values {list(self.mach_grid)}"
                )
            self._select(index)
        elif len(self._tables) > 1:
            self._select(int(rng.integers(len(self._tables))))
        tab = self._tab
        plant = tab.plant
        sc = self.scenario
        n_steps = self._n_steps
        if events is None:
            schedule = sample_schedule(rng, sc.events, n_steps, sc.dt, plant.dt_tau)
        else:
            schedule = tuple(events)
            for ev in schedule:
                if not isinstance(ev, (SharpEdgedGust, NWave, Turbulence)):
                    raise ValueError(
                        f"reset option events: {ev!r} is not an event; allowed "
                        "SharpEdgedGust, NWave, Turbulence"
                    )
                if isinstance(ev, Turbulence) and plant.turbulence is None:
                    raise ValueError(
                        "reset option events: Turbulence needs a scenario with "
                        "events.turbulence.probability > 0 (the filter states)"
                    )
            schedule = tuple(on_grid(ev, sc.dt, plant.dt_tau) for ev in schedule)
        dist = realise(schedule, n_steps, sc.dt, plant.dt_tau, tab.blast_unit)
        Z = self._Z
        n = tab.n
        buf = self._buf
        write = self._sample_gust or events is not None
        if write or buf.gust_written:  # columns left zero when no gust can occur
            Z[:, tab.iw] = dist.gust
            buf.gust_written = write
        write = self._sample_boom or events is not None
        if write or buf.blast_written:
            Z[:, tab.ip] = dist.blast_right
            Z[:-1, tab.il] = dist.blast_left[1:]
            buf.blast_written = write
        x = self._xs[0]
        x[:] = 0.0
        if plant.turbulence is not None:
            turb = dist.turbulence
            if turb is None:
                Z[:, tab.ie] = 0.0
            else:
                Z[:-1, tab.ie] = turb.sigma * rng.standard_normal(n_steps)
                x[plant.blocks["turbulence"]] = turb.sigma * (
                    tab.chol @ rng.standard_normal(tab.chol.shape[1])
                )
        if tab.width > tab.inoise:
            Z[:, tab.inoise :] = rng.standard_normal((n_steps + 1, tab.width - tab.inoise))
        if x0 is not None:
            x0 = np.asarray(x0, dtype=float)
            if x0.shape != (n,) or not np.all(np.isfinite(x0)):
                raise ValueError(f"reset option state: expected {n} finite values")
            x[:] = x0
        Z[0, tab.iu] = 0.0
        self.schedule = schedule
        self._changes = (*dist.changes, (n_steps + 2, 0))
        self._ci = 0
        self._next_k = 0
        self._code = 0
        self._evs: tuple[Event, ...] = ()
        self._event_cache = {0: ()}
        self._k = 0
        self._stop = n_steps
        self._u = 0.0
        obs, info = self._observe(0)
        info["mach"] = plant.mach
        info["schedule"] = schedule
        return obs, info

    def _advance(self, k: int) -> None:
        """Move the active-event set to sample k (called when k reaches the next change)."""
        changes = self._changes
        ci = self._ci
        while changes[ci][0] <= k:
            self._code = changes[ci][1]
            ci += 1
        self._ci = ci
        self._next_k = changes[ci][0]
        code = self._code
        evs = self._event_cache.get(code)
        if evs is None:
            evs = tuple(e for i, e in enumerate(self.schedule) if code >> i & 1)
            self._event_cache[code] = evs
        self._evs = evs

    def _observe(self, k: int) -> tuple[np.ndarray, dict[str, Any]]:
        tab = self._tab
        y = self._rows[k] @ tab.Y
        v = y.tolist()
        cw, cp = v[tab.ir], v[tab.ir + 1]
        self._cost_x = self._q_w * cw * cw + self._q_phi * cp * cp
        vo = v[: tab.n_obs]
        if max(vo) <= self._bound and min(vo) >= -self._bound:
            obs = y[: tab.n_obs].astype(np.float32)
        else:
            obs = self._clip(y[: tab.n_obs])
        if k >= self._next_k:
            self._advance(k)
        i = tab.iinfo
        info = {
            "time": k * self.scenario.dt,
            "tip_deflection": v[i],
            "tip_twist": v[i + 1],
            "root_bending_moment": v[i + 2],
            "root_torque": v[i + 3],
            "control_moment": v[i + 4],
            "action_applied": self._u,
            "gust_velocity": v[i + 5],
            "blast_load": v[i + 6],
            "events": self._evs,
            "failure": None,
        }
        return obs, info

    def _clip(self, y: np.ndarray) -> np.ndarray:
        b = self._bound
        return np.clip(np.nan_to_num(y, nan=0.0, posinf=b, neginf=-b), -b, b).astype(np.float32)

    def _action_error(self, action: Any) -> Exception:
        if not isinstance(action, np.ndarray):
            return TypeError(
                f"action must be a numpy array of shape (1,) and float dtype, got "
                f"{type(action).__name__} {action!r}"
            )
        if action.shape != (1,):
            return ValueError(f"action must have shape (1,), got {action.shape}")
        if action.dtype.kind != "f":
            return TypeError(f"action must have a float dtype (float32), got {action.dtype}")
        return ValueError(f"action must be finite, got {action!r}")

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the flap command for one interval dt and advance the plant exactly.

        Parameters
        ----------
        action : ndarray (1,), float32
            Flap command in [-1, 1] (saturated outside).

        Returns
        -------
        observation, reward, terminated, truncated, info
            See the class docstring.
        """
        if type(action) is not np.ndarray or action.shape != (1,) or action.dtype.kind != "f":
            raise self._action_error(action)
        a = float(action[0])
        if a - a != 0.0:
            raise self._action_error(action)
        k = self._k
        if k >= self._stop:
            raise RuntimeError(
                "step() called on an ended episode (or before reset()); call reset() first"
            )
        if a > 1.0:
            a = 1.0
        elif a < -1.0:
            a = -1.0
        if self._max_change is not None:
            a = rate_limited(self._u, a, self._max_change)
        tab = self._tab
        rows = self._rows
        row = rows[k]
        iu = tab.iu
        row[iu] = a
        nxt = rows[k + 1]
        np.matmul(row, self._M, out=self._xs[k + 1])
        nxt[iu] = a
        y = nxt @ self._Y
        v = y.tolist()
        reward = -(self._cost_x + self._r_u * a * a)
        cw, cp = v[tab.ir], v[tab.ir + 1]
        self._cost_x = self._q_w * cw * cw + self._q_phi * cp * cp
        k += 1
        self._k = k
        self._u = a
        i = tab.iinfo
        td = v[i]
        s = v[tab.isum]
        n_obs = tab.n_obs
        failure = None
        if -self._limit <= td <= self._limit and s - s == 0.0:
            vo = v[:n_obs]
            if max(vo) <= self._bound and min(vo) >= -self._bound:
                obs = y[:n_obs].astype(np.float32)
            else:
                obs = self._clip(y[:n_obs])
            terminated = False
        else:
            failure = "tip_deflection" if (s - s == 0.0 and td - td == 0.0) else "non_finite"
            terminated = True
            self._stop = k
            reward -= tab.penalty * (self._n_steps - k)
            obs = self._clip(y[:n_obs])
        if k >= self._next_k:
            self._advance(k)
        info = {
            "time": k * self.scenario.dt,
            "tip_deflection": td,
            "tip_twist": v[i + 1],
            "root_bending_moment": v[i + 2],
            "root_torque": v[i + 3],
            "control_moment": v[i + 4],
            "action_applied": a,
            "gust_velocity": v[i + 5],
            "blast_load": v[i + 6],
            "events": self._evs,
            "failure": failure,
        }
        return obs, reward, terminated, k == self._n_steps, info

    # -- rendering ----------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """RGB frame (H, W, 3) uint8 of the spanwise deflection and twist now (``rgb_array``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode (allowed: 'rgb_array')")
            return None
        if self._figure is None:
            self._figure = _WingFigure(
                _span_fields(self.config),
                semispan=self.config.wing.semispan,
                band=(self.config.control.span_start, self.config.control.span_end),
                limit=self._limit,
                twist_scale=max(2.0 * self._tab.phi_ref, 1e-3),
            )
        x = self._xs[self._k]
        xi = x[self._tab.plant.blocks["modes"]]
        labels = ", ".join(e.kind for e in self._evs) or "none"
        title = (
            f"t = {self._k * self.dt * 1e3:6.1f} ms   M = {self.mach:.2f}   "
            f"a = {self._u:+.2f}   events: {labels}"
        )
        return self._figure.draw(xi, title)

    def close(self) -> None:
        """Release the figure."""
        self._figure = None


class _WingFigure:
    """Matplotlib (Agg) figure of the spanwise deflection and twist, redrawn per frame."""

    def __init__(
        self,
        fields: tuple[np.ndarray, np.ndarray, np.ndarray],
        *,
        semispan: float,
        band: tuple[float, float],
        limit: float,
        twist_scale: float,
    ) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        eta, self._w, self._phi = fields
        y = eta * semispan
        self._fig = Figure(figsize=(6.4, 4.0), dpi=80)
        self._canvas = FigureCanvasAgg(self._fig)
        ax_w, ax_p = self._fig.subplots(2, 1, sharex=True)
        for ax in (ax_w, ax_p):
            ax.axvspan(band[0] * semispan, band[1] * semispan, color="0.9", lw=0)
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.grid(True, lw=0.3)
        ax_w.axhline(limit, color="tab:red", ls="--", lw=0.8)
        ax_w.axhline(-limit, color="tab:red", ls="--", lw=0.8)
        ax_w.set_ylim(-1.2 * limit, 1.2 * limit)
        ax_w.set_ylabel("deflection w [m]")
        deg = math.degrees(twist_scale)
        ax_p.set_ylim(-deg, deg)
        ax_p.set_ylabel("twist phi [deg]")
        ax_p.set_xlabel("span y [m] (grey: actuator band)")
        ax_p.set_xlim(0.0, semispan)
        (self._line_w,) = ax_w.plot(y, np.zeros_like(y), color="tab:blue", lw=2)
        (self._line_p,) = ax_p.plot(y, np.zeros_like(y), color="tab:green", lw=2)
        self._title = self._fig.suptitle("", fontsize=9, family="monospace")
        self._fig.tight_layout()

    def draw(self, xi: np.ndarray, title: str) -> np.ndarray:
        self._line_w.set_ydata(self._w @ xi)
        self._line_p.set_ydata(np.degrees(self._phi @ xi))
        self._title.set_text(title)
        self._canvas.draw()
        return np.asarray(self._canvas.buffer_rgba())[..., :3].copy()


@functools.lru_cache(maxsize=16)
def _span_fields(cfg: WingConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(eta, w per modal coordinate [m], phi per modal coordinate [rad]) on 41 stations."""
    eta = np.linspace(0.0, 1.0, 41)
    f = field_matrices(build_beam(cfg), eta)
    return eta, f.w, f.phi
