"""The LQG estimator and command of N wings at once (matrix products, no loop over the wings).

:class:`BatchLQG` runs, for every env of a batch, exactly the arithmetic of
:class:`agents.control.lqr.LQG` (same gains: :func:`agents.control.lqr.table_design` of the
env's grid point; same current-estimate form): with the estimates x_k|k-1 of all N envs as the
rows of one (N, n) array,

    x_k|k   = x_k|k-1 + (y_k - H x_k|k-1 - D_u a_k-1 - bias) M^T
    u_k     = sat(-K x_k|k)                 (:meth:`BatchLQG.command`)
    x_k+1|k = Phi x_k|k + Gamma_u a_k        (:meth:`BatchLQG.commit`, a_k the action sent)

Envs at different grid points (``mach-random``) are grouped by grid point, one product per
group (as the vector env steps them); plants of different state sizes are zero-padded to the
largest (the padded entries stay zero). Gains are designed lazily, the first time an env is
at a grid point. The results equal the single LQG's to rounding (the products sum in another
order); the residual controller's tests check both.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.control.lqr import table_design

__all__ = ["BatchLQG"]


class BatchLQG:
    """LQG estimates and commands of ``num_envs`` envs, gains per grid point.

    Parameters
    ----------
    tables : sequence of StepTable
        The env's step tables (``batch_spec().tables``, or the vector env's ``tables``).
    scenario : ScenarioConfig
        The scenario (the turbulence level of the noise model).
    num_envs : int
        Envs N.
    **lqg_kwargs
        ``gust_std``, ``blast_std``, ``sensor_floor`` of :class:`agents.control.lqr.LQG`.

    Attributes
    ----------
    action : ndarray (N,)
        The action each env was sent at the previous step (0 after a reset) [-].
    """

    def __init__(self, tables, scenario: Any, num_envs: int, **lqg_kwargs: Any) -> None:
        self.tables = tuple(tables)
        self.scenario = scenario
        self.num_envs = N = int(num_envs)
        self._kw = lqg_kwargs
        G = len(self.tables)
        n = max(t.plant.n_states for t in self.tables)
        m = int(self.tables[0].observation_model()["H"].shape[0])
        self.n, self.m = n, m
        self._K = np.zeros((G, n))
        self._MT = np.zeros((G, m, n))  # M^T: innovation rows @ M^T
        self._HT = np.zeros((G, n, m))
        self._Du = np.zeros((G, m))
        self._bias = np.zeros((G, m))
        self._PhiT = np.zeros((G, n, n))
        self._Gu = np.zeros((G, n))
        self._ready = np.zeros(G, dtype=bool)
        self.xp = np.zeros((N, n))  # x_k|k-1
        self.xf = np.zeros((N, n))  # x_k|k (after command)
        self.action = np.zeros(N)
        self.group = np.zeros(N, dtype=np.int64)
        self._members: list[tuple[int, Any]] = [(0, slice(None))]

    def _design(self, g: int) -> None:
        """Gains of grid point ``g``, zero-padded into the stacked arrays."""
        table = self.tables[g]
        K, M, om = table_design(table, self.scenario, **self._kw)
        plant = table.plant
        k = plant.n_states
        self._K[g, :k] = K[0]
        self._MT[g, :, :k] = M.T
        self._HT[g, :k, :] = om["H"].T
        self._Du[g] = om["D_u"]
        self._bias[g] = om["bias"]
        self._PhiT[g, :k, :k] = plant.Phi.T
        self._Gu[g, :k] = plant.Gamma_u[:, 0]
        self._ready[g] = True

    def reset(self, groups: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Zero the estimates (and last actions) of the envs in ``mask`` (None: all).

        ``groups`` (N,) is each env's grid point (index into ``tables``) for its new episode.
        """
        groups = np.asarray(groups, dtype=np.int64)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        self.xp[mask] = 0.0
        self.action[mask] = 0.0
        self.group[mask] = groups[mask]
        for g in np.unique(self.group).tolist():
            if not self._ready[g]:
                self._design(g)
        present = np.unique(self.group)
        if len(present) == 1:
            self._members = [(int(present[0]), slice(None))]
        else:
            self._members = [(int(g), np.flatnonzero(self.group == g)) for g in present]

    def _update(self, y: np.ndarray, xp: np.ndarray, a: np.ndarray, g: int):
        """Measurement update of rows at grid point ``g``: (x_k|k, u_k)."""
        innov = y - xp @ self._HT[g] - a[:, None] * self._Du[g] - self._bias[g]
        xf = xp + innov @ self._MT[g]
        u = np.clip(-(xf @ self._K[g]), -1.0, 1.0)
        return xf, u

    def command(self, obs: np.ndarray) -> np.ndarray:
        """Measurement update of every env with its observation; the commands (N,) [-]."""
        y = np.asarray(obs, dtype=np.float64)
        u = np.empty(self.num_envs)
        for g, rows in self._members:
            self.xf[rows], u[rows] = self._update(y[rows], self.xp[rows], self.action[rows], g)
        return u

    def peek(self, obs: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """The commands the envs ``rows`` would get for ``obs`` (their rows), nothing stored.

        For an episode's last observation (an autoreset's ``terminal_observation``).
        """
        y = np.asarray(obs, dtype=np.float64)
        rows = np.asarray(rows, dtype=np.int64)
        u = np.empty(len(rows))
        for g in np.unique(self.group[rows]).tolist():
            sel = self.group[rows] == g
            r = rows[sel]
            u[sel] = self._update(y[sel], self.xp[r], self.action[r], g)[1]
        return u

    def commit(self, actions: np.ndarray) -> None:
        """Time update of every env with the action (N,) it is sent this step."""
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs)
        for g, rows in self._members:
            self.xp[rows] = self.xf[rows] @ self._PhiT[g] + a[rows, None] * self._Gu[g]
        self.action[:] = a
