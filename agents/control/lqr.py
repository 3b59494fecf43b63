"""Model-based baselines on the env's own plant: LQR, LQG and fixed-gain LQR.

All of them read ``env.unwrapped.plant`` (the augmented discrete system the env steps) and
``env.unwrapped.cost_matrices()`` (the reward's exact quadratic form) at every reset, so a
Mach-randomised episode gets the gains of its own plant (perfect gain scheduling), except
:class:`LQRFixed`, designed once at the nominal Mach number (the clairvoyant bound is in
:mod:`agents.control.clairvoyant`). Sign convention: u = a = -K x, with
a in [-1, 1] (saturated like the env).
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
from scipy import linalg

__all__ = [
    "LQG",
    "LQR",
    "LQRFixed",
    "PlantCache",
    "lqg_design",
    "lqr_gain",
    "table_design",
    "turbulence_sigma",
]


def lqr_gain(
    Phi: np.ndarray, Gamma: np.ndarray, Q: np.ndarray, R: np.ndarray, N: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete LQR gain and Riccati solution of min sum x'Qx + u'Ru + 2x'Nu (``control.dlqr``).

    Q is symmetrised first: python-control rejects a floating-point C'WC as non-symmetric.

    Returns
    -------
    K : ndarray (m, n)
        u = -K x.
    S : ndarray (n, n)
        Solution of the discrete algebraic Riccati equation (cost-to-go x'Sx).
    """
    Qs = 0.5 * (Q + Q.T)
    K, S, _ = control.dlqr(Phi, Gamma, Qs, R, N)
    return np.asarray(K), np.asarray(S)


def turbulence_sigma(scenario: Any, plant: Any) -> float:
    """The turbulence filter's white-noise std sigma_w the LQG noise model assumes (0: none)."""
    if plant.turbulence is None:
        return 0.0
    return float(getattr(scenario.events.turbulence, "sigma", (1.0, 1.0))[1])


def lqg_design(
    plant: Any,
    cost: tuple[np.ndarray, np.ndarray, np.ndarray],
    om: dict[str, np.ndarray],
    sigma_t: float,
    *,
    gust_std: float = 1.0,
    blast_std: float | None = None,
    sensor_floor: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """LQR gain and steady-state Kalman gain of one plant (the noise model of :class:`LQG`).

    Parameters
    ----------
    plant : EnvPlant
        The augmented discrete plant.
    cost : (Q, R, N)
        The reward's quadratic form (``cost_matrices()``).
    om : dict
        The observation model (``observation_model()``).
    sigma_t : float
        Turbulence white-noise std (:func:`turbulence_sigma`).
    gust_std, blast_std, sensor_floor
        As :class:`LQG`.

    Returns
    -------
    K : ndarray (1, n)
        u = -K x_hat.
    M : ndarray (n, n_obs)
        Current-estimate Kalman gain.
    om : dict
        ``om`` itself.
    """
    Q, R, N = cost
    K, _ = lqr_gain(plant.Phi, plant.Gamma_u, Q, R, N)
    H = om["H"]
    blast = blast_std
    if blast is None:
        blast = 0.01 * plant.base.scaling.blast_force_per_span(1e-3)
    W = np.diag([gust_std**2, blast**2, blast**2, sigma_t**2])
    keep = np.flatnonzero(np.any(plant.Gamma_d != 0, axis=0) & (np.diag(W) > 0))
    G = plant.Gamma_d[:, keep]
    Wk = W[np.ix_(keep, keep)]
    V = np.diag(np.maximum(om["noise_std"], sensor_floor) ** 2)
    _, P, _ = control.dlqe(plant.Phi, G, H, Wk, V)
    P = np.asarray(P)
    S = H @ P @ H.T + V
    M = linalg.solve(S, H @ P, assume_a="pos").T
    return K, M, om


def table_design(
    table: Any,
    scenario: Any,
    *,
    gust_std: float = 1.0,
    blast_std: float | None = None,
    sensor_floor: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """:func:`lqg_design` of one step table (a grid point of ``env.batch_spec().tables``).

    The numbers :class:`LQG` designs for an episode at that grid point (the batched
    estimator :class:`agents.control.lqg_batch.BatchLQG` builds its gains with it).
    """
    cost = (table.Q.copy(), table.R.copy(), table.N.copy())
    return lqg_design(
        table.plant,
        cost,
        table.observation_model(),
        turbulence_sigma(scenario, table.plant),
        gust_std=gust_std,
        blast_std=blast_std,
        sensor_floor=sensor_floor,
    )


class PlantCache:
    """Per-plant (per Mach) cache of gains, keyed by the plant object."""

    def __init__(self, env: Any) -> None:
        self.env = env.unwrapped
        self._cache: dict[int, Any] = {}

    def get(self, build):
        """The cached ``build(plant)`` of the env's current plant (built on first use)."""
        plant = self.env.plant
        key = id(plant)
        hit = self._cache.get(key)
        if hit is None or hit[0] is not plant:
            hit = (plant, build(plant))
            self._cache[key] = hit
        return hit[1]


class LQR:
    """Full-state LQR on exactly the reward's (Q, R, N), saturated to the action bounds.

    Parameters
    ----------
    env : gymnasium.Env
        A ``wing_env/GustAlleviation-v1`` env (wrapped or not).
    """

    name = "lqr"
    needs_state = True

    def __init__(self, env: Any) -> None:
        self._plants = PlantCache(env)
        self._x: np.ndarray | None = None
        self.K: np.ndarray | None = None

    def _build(self, plant) -> np.ndarray:
        Q, R, N = self._plants.env.cost_matrices()
        return lqr_gain(plant.Phi, plant.Gamma_u, Q, R, N)[0]

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Take the gain of the episode's plant."""
        self.K = self._plants.get(self._build)
        self._x = None

    def observe_state(self, x: np.ndarray) -> None:
        """The true state x_k."""
        self._x = x

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Action sat(-K x)."""
        if self._x is None or self.K is None:
            raise RuntimeError("LQR: call reset() and observe_state() before act()")
        a = float(-(self.K @ self._x)[0])
        return np.array([min(1.0, max(-1.0, a))], dtype=np.float32)


class LQG:
    """LQR on a steady-state Kalman estimate from the sensor observations (``control.dlqe``).

    Noise model (documented in docs/benchmark.md): process noise enters through the plant's
    disturbance inputs Gamma_d with variances per step ``gust_std``^2 on w_G [m/s] (the sharp-
    edged gusts treated as white), ``blast_std``^2 on the two blast columns [N/m] and, with a
    turbulence filter, its exact white-noise variance sigma_w^2; sensor noise is the env's
    ``observation.noise_std`` plus a floor ``sensor_floor`` (in observation units) so the
    measurement covariance is positive definite. The estimator is the current-estimate form:
    x_k|k = x_k|k-1 + M (y_k - H x_k|k-1 - D_u a_k-1 - bias).

    Parameters
    ----------
    env : gymnasium.Env
        The env (must use ``obs_mode="sensors"`` or ``"full"``; linear observation).
    gust_std : float
        Assumed per-step std of w_G [m/s].
    blast_std : float or None
        Assumed per-step std of the blast load [N/m]; None: 1 % of P_m for P_hat = 1e-3.
    sensor_floor : float
        Minimum sensor noise std [observation units].
    """

    name = "lqg"
    needs_state = False

    def __init__(
        self,
        env: Any,
        gust_std: float = 1.0,
        blast_std: float | None = None,
        sensor_floor: float = 1e-3,
    ) -> None:
        self._plants = PlantCache(env)
        self.gust_std = gust_std
        self.blast_std = blast_std
        self.sensor_floor = sensor_floor

    def _build(self, plant):
        env = self._plants.env
        return lqg_design(
            plant,
            env.cost_matrices(),
            env.observation_model(),
            turbulence_sigma(env.scenario, plant),
            gust_std=self.gust_std,
            blast_std=self.blast_std,
            sensor_floor=self.sensor_floor,
        )

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Zero estimate at rest (the env starts the wing at rest)."""
        self.K, self.M, self._om = self._plants.get(self._build)
        plant = self._plants.env.plant
        self._plant = plant
        self._xp = np.zeros(plant.n_states)
        self._a = 0.0

    def observe_state(self, x: np.ndarray) -> None:
        """Not used (output feedback)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Update the estimate with the observation, then a = sat(-K x_hat)."""
        a = self.command(obs)
        self.commit(a)
        return np.array([a], dtype=np.float32)

    def command(self, obs: np.ndarray) -> float:
        """Measurement update with ``obs``; the LQG command sat(-K x_k|k) (not yet applied).

        :meth:`act` is ``command`` then :meth:`commit` of that command; a residual controller
        (:mod:`agents.learned.residual`) commits the action it actually sends instead.
        """
        om = self._om
        y = np.asarray(obs, dtype=float)
        innov = y - om["H"] @ self._xp - om["D_u"] * self._a - om["bias"]
        self._xf = self._xp + self.M @ innov
        a = float(-(self.K @ self._xf)[0])
        return min(1.0, max(-1.0, a))

    def commit(self, a: float) -> None:
        """Time update with the action sent this step: x_k+1|k = Phi x_k|k + Gamma_u a."""
        self._xp = self._plant.Phi @ self._xf + self._plant.Gamma_u[:, 0] * a
        self._a = a

    @property
    def last_action(self) -> float:
        """The action committed at the previous step (0 at an episode start)."""
        return self._a


class LQRFixed(LQR):
    """LQR designed once at the nominal Mach number and applied at every episode's Mach.

    The gain is the LQR of the plant and reward at the grid Mach number nearest to the wing's
    ``flight.mach_normal`` (or ``mach``) and, when the scenario draws the altitude too, the grid
    altitude nearest to the wing's ``flight.altitude_m``: the unscheduled design a real flight
    controller faces when the flight condition varies (``mach-random``). On a single-point
    scenario it is :class:`LQR`.

    Parameters
    ----------
    env : gymnasium.Env
        A ``wing_env/GustAlleviation-v1`` env (wrapped or not).
    mach : float, optional
        Design Mach number [-] (the nearest grid value is used); None: ``flight.mach_normal``.
    """

    name = "lqr-fixed"
    needs_state = True

    def __init__(self, env: Any, mach: float | None = None) -> None:
        super().__init__(env)
        base = self._plants.env
        grid = np.asarray(base.mach_grid, dtype=float)
        target = float(base.config.flight.mach_normal if mach is None else mach)
        dm = np.abs(grid - target)
        # nearest grid Mach; with an altitude grid, of those the nearest to the wing's altitude
        dh = np.abs(np.asarray(base.altitude_grid, dtype=float) - base.config.flight.altitude_m)
        dh = np.where(np.isfinite(dh), dh, 0.0)
        index = int(np.lexsort((dh, dm))[0])
        self.design_altitude_m = float(base.altitude_grid[index])
        table = base.batch_spec().tables[index]
        self.design_mach = float(grid[index])
        self.K_fixed = lqr_gain(table.plant.Phi, table.plant.Gamma_u, table.Q, table.R, table.N)[0]

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Keep the nominal gain whatever the episode's Mach number."""
        n = self._plants.env.plant.n_states
        if self.K_fixed.shape[1] != n:
            raise ValueError(
                f"lqr-fixed: the plant at M_n = {self._plants.env.mach} has {n} states, the "
                f"design at M_n = {self.design_mach} has {self.K_fixed.shape[1]}"
            )
        self.K = self.K_fixed
        self._x = None
