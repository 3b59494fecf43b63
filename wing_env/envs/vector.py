"""Batched gust-alleviation environment: N independent wings advanced by one product per step.

:class:`GustAlleviationVectorEnv` is a :class:`gymnasium.vector.VectorEnv` over N copies of
:class:`~wing_env.envs.gust_alleviation.GustAlleviationEnv` (same spaces, dynamics, reward,
episode end). It builds the single env's per-Mach tables (the same code, through a template env)
and steps all N states with one batched matrix product; the events of every sub-env are drawn
from that sub-env's own generator exactly as the single env draws them, so sub-env i seeded with
``seed + i`` reproduces a single env reset with ``seed + i`` (see the class docstring).
The batch is built from public specs only: the product's plan in
:mod:`wing_env.envs.vector_plan`, the per-env generators and pre-drawn episodes in
:mod:`wing_env.envs.vector_banks`, the per-env loops in :mod:`wing_env.envs.vector_kernels`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from wing_env.config import ConfigError, WingConfig
from wing_env.envs.events import realise_batch, variates_per_episode
from wing_env.envs.gust_alleviation import GustAlleviationEnv
from wing_env.envs.limits import LIMIT_NAMES
from wing_env.envs.scenario import ScenarioConfig
from wing_env.envs.tables import INFO_NAMES, BatchSpec, StepTable, grid_indices
from wing_env.envs.vector_banks import EpisodeBanks, seed_list
from wing_env.envs.vector_kernels import (
    activate,
    advance,
    clip_actions,
    ended_ids,
    outputs,
    sparse_rows,
)
from wing_env.envs.vector_plan import BatchPlan, BlasThreads, padded_width

__all__ = [
    "FAILURES",
    "INFO_NAMES",
    "GustAlleviationVectorEnv",
    "realise_batch",
    "variates_per_episode",
]

DTYPES = ("float64", "float32")
RESET_OPTIONS = ("mach", "reset_mask")
#: ``info["failure"]`` codes: FAILURES[code] is the single env's ``info["failure"]``.
FAILURES = (None, "tip_deflection", "non_finite", *LIMIT_NAMES)
_NATIVE = (np.dtype(np.float32), np.dtype(np.float64))  # action dtypes the kernels take
_DERIVED = ("_threads", "_Dflat", "_cal", "_cal_set", "_ready")  # rebuilt on copy and unpickling


# --- the vector environment -----------------------------------------------------------------


def _check_arguments(
    num_envs: int,
    dtype: str | np.dtype,
    threads: int | None,
    render_mode: str | None,
    autoreset_mode: AutoresetMode | str,
    max_episode_steps: int | None,
) -> tuple[str, AutoresetMode]:
    """Check the vector env's own arguments; return the dtype's name and the autoreset mode."""
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
        raise TypeError(f"num_envs = {num_envs!r}: expected an int >= 1")
    if num_envs < 1:
        raise ValueError(f"num_envs = {num_envs}: expected an int >= 1")
    name = dtype if isinstance(dtype, str) else np.dtype(dtype).name
    if name not in DTYPES:
        raise ValueError(f"dtype = {dtype!r}: allowed {', '.join(DTYPES)}")
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, int) or threads < 1
    ):
        raise ValueError(f"threads = {threads!r}: allowed an int >= 1 or None")
    if render_mode is not None:
        raise ValueError(
            f"render_mode = {render_mode!r}: the vector env does not render; allowed None "
            "(render a single env: gymnasium.make(..., render_mode='rgb_array'))"
        )
    try:
        mode = AutoresetMode(autoreset_mode)
    except ValueError:
        allowed = ", ".join(m.value for m in AutoresetMode)
        raise ValueError(f"autoreset_mode = {autoreset_mode!r}: allowed {allowed}") from None
    if max_episode_steps is not None:
        if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int):
            raise TypeError(f"max_episode_steps = {max_episode_steps!r}: expected an int")
        if max_episode_steps < 1:
            raise ValueError(f"max_episode_steps = {max_episode_steps}: expected >= 1")
    return name, mode


class GustAlleviationVectorEnv(VectorEnv):
    r"""N gust-alleviation wings stepped together by one batched matrix product per step.

    The sub-envs are exactly :class:`~wing_env.envs.gust_alleviation.GustAlleviationEnv`
    (whose docstring is the specification of the spaces, dynamics, reward, episode end and
    scenario arguments): the vector env builds the single env's per-Mach tables through a
    template single env, and for the same seeds (sub-env i seeded with ``seed + i``, as
    Gymnasium's vector envs do) its observations, rewards, flags and ``info`` values equal
    those of N single envs, across autoresets too (float64: to ~1e-14 relative; tested).

    ## Step

    Every env's state lives in a column of a preallocated array ``[rest | x | y]`` (one column
    per env); one product ``G @ [a_k; d_k; d_{k+1}; x_k]`` gives all next states x_{k+1} and
    the distinct output rows y_{k+1} (the single env's observation, reward and info columns
    of ``Y``, folded through the transition), straight into the other of two buffers
    (``np.matmul(..., out=...)``). The action enters as an input row of the product (no
    separate (N, 1) @ (1, n) product and no broadcast pass), the disturbances as input rows
    filled from pre-drawn per-episode data. Outputs that are copies or multiples of another
    row (the reward rows are the first observation rows; tip deflection and twist are scaled
    copies of them) or of one input (control moment, gust velocity) are formed by one scale
    each. Saturation, rate limit, the next disturbance entries, reward, termination,
    truncation and autoreset run in four compiled loops over the envs
    (:mod:`wing_env.envs.vector_kernels`, Numba; the same floating-point operations as the
    single env, in the env's dtype); no Python loop runs over the envs in a step (only over
    Mach groups, below). The rows of the per-env arrays are padded so that they are not a
    multiple of 4 KiB apart (at N = 4096 such rows made the per-env loops ~4 x slower).

    With a Mach range (``mach-random``) each env draws its grid point at reset like the single
    env; the envs are grouped by grid point and each group is advanced by one product with its
    own G (a gather and a scatter of the group's columns; at most one product per grid
    point). Plants of different state sizes are zero-padded to the largest.

    States that decay freely (the gust lags after a gust) are rounded to zero once below
    1e-165 (float64) / 3e-17 (float32) (``_flush``): as subnormal numbers they would make the
    product ~40 % slower; no state changes by more than that.

    ## Reset and events

    Each env has two episode banks: the running one and the next episode, drawn in advance.
    A reset (``reset``, or an autoreset) only copies the next episode's initial columns into
    place; the drawing is batched: when an env without a drawn next episode ends, the next
    episodes of all such envs are drawn at once. Every env draws its variates from its own
    ``np.random.Generator`` in the single env's order (grid point, the schedule's uniform
    block, turbulence noise and initial filter state, sensor noise), so sub-env i's stream is
    that of a single env seeded with ``seed + i`` (drawing ahead does not change a stream; a
    new seed or a ``mach`` option discards the drawn episode). The variates of all drawing
    envs are turned into disturbances at once by :func:`realise_batch` (the single env's
    ``sample_schedule`` + ``realise`` vectorised over the envs, equal bit for bit). The
    sharp-edged gust is kept as its changes, scheduled on a calendar of the coming steps; the
    blast and noise inputs as per-sample rows. ``schedule(i)`` rebuilds env i's events (the
    single env's ``info["schedule"]``) from the stored variates with ``sample_schedule``.

    ## Autoreset

    ``autoreset_mode`` (``metadata["autoreset_mode"]``):

    * ``NEXT_STEP`` (default, Gymnasium's default): the step after an env ended resets it and
      returns its first observation with reward 0 and both flags False; its action is ignored.
    * ``SAME_STEP``: an env that ends is reset in the same step; the returned observation is
      the new episode's first, the last one is in ``info["final_obs"]`` (an (N, n_obs) array,
      rows valid where ``info["_final_obs"]``) and its info in ``info["final_info"]``. The SB3
      adapter (:mod:`agents.learned.vec_adapter`) uses this mode.
    * ``DISABLED``: ended envs must be reset with ``reset(options={"reset_mask": mask})``;
      stepping while one has ended raises.

    Truncation is at ``min(n_steps, max_episode_steps)``: n_steps = duration / dt for v1
    (``gymnasium.make_vec`` passes no limit), 500 for v0 (its registered limit).

    ## Copy and pickle

    ``copy.deepcopy`` and ``pickle`` give an env that continues bit-identically (the BLAS
    thread controllers and the flat view of the episode data are rebuilt on unpickling).

    ## Returns

    ``step`` returns fresh arrays: observations (N, n_obs) float32 (the single env's, clipped
    the same way), rewards (N,) float64, terminations and truncations (N,) bool, and ``info``
    (with ``physical_info``): ``time`` [s], ``action_applied`` [-] and the single env's
    physical values (:data:`INFO_NAMES`, SI) as (N,) arrays of the env's dtype; when an env
    fails, ``failure`` (uint8 codes into :data:`FAILURES`) with mask ``_failure``. The active
    events are not in the step info (Python objects per env); use ``schedule(i)``. ``reset``
    adds ``mach`` (N,). With ``physical_info=False`` the step info holds only the autoreset
    keys.

    ## Arguments

    | Parameter           | Type                     | Default       | Description              |
    |---------------------|--------------------------|---------------|--------------------------|
    | `num_envs`          | int                      | required      | N >= 1                   |
    | `scenario`, `config`, `obs_mode`, `overrides`, `dt`, `duration`, | as the single env | | |
    | `penalty_mode`, `scenario_set` |               |               |                          |
    | `dtype`             | "float64" or "float32"   | "float64"     | arithmetic of the batch  |
    | `threads`           | int or None              | 1             | BLAS threads in step/reset|
    | `autoreset_mode`    | AutoresetMode or str     | NEXT_STEP     | see above                |
    | `max_episode_steps` | int or None              | None          | truncation length        |
    | `physical_info`     | bool                     | True          | the physical step info   |
    | `render_mode`       | None                     | None          | rendering: single env    |

    ``dtype="float64"`` is for validation and LQR (trajectories equal the single env's);
    ``"float32"`` halves the memory traffic for RL throughput (``docs/performance.md`` gives
    the accuracy over an episode: ~1e-5 relative on the tip deflection and the return).
    ``threads`` sets the BLAS (OpenBLAS) thread count with threadpoolctl for the duration of
    each ``step``/``reset`` and restores it afterwards; None leaves the pool alone. One thread
    is the default: on the 2-core development machine two threads are 1.5 x faster at
    N = 4096 only while the other core is idle; with one busy process beside them (the
    learner) they are 2 x slower, and ~30 x slower were seen next to a PPO run
    (``docs/performance.md``).

    ``reset(seed=..., options=...)``: ``seed`` an int (sub-env i gets ``seed + i``), a
    sequence of N ints or None, or None; ``options``: ``reset_mask`` (bool (N,), reset only
    those envs; the seeds apply to them) and ``mach`` (a grid value, or N of them). The single
    env's ``events`` and ``state`` options are not supported (use the single env).

    Bad actions (not an ndarray, shape other than (N, 1), non-float dtype, NaN/inf) raise
    before anything changes.
    """

    metadata: dict[str, Any] = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": [],
    }

    #: Steps between two flushes of subnormal states to zero (see ``_flush``).
    FLUSH_EVERY = 64

    def __init__(
        self,
        num_envs: int,
        scenario: str | Path | ScenarioConfig = "gust",
        config: WingConfig | str | Path | None = None,
        *,
        obs_mode: str = "sensors",
        overrides: Sequence[str] = (),
        dt: float | None = None,
        duration: float | None = None,
        penalty_mode: str | None = None,
        dtype: Literal["float64", "float32"] = "float64",
        threads: int | None = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        physical_info: bool = True,
        render_mode: str | None = None,
        scenario_set: str = "v1",
    ) -> None:
        name, mode = _check_arguments(
            num_envs, dtype, threads, render_mode, autoreset_mode, max_episode_steps
        )
        tpl = GustAlleviationEnv(
            scenario,
            config,
            obs_mode=obs_mode,
            overrides=overrides,
            dt=dt,
            duration=duration,
            penalty_mode=penalty_mode,
            scenario_set=scenario_set,
        )
        if tpl.scenario.observation.preview_distance is not None:
            raise ConfigError(
                f"scenario {tpl.scenario.name!r}: observation.preview_distance = "
                f"{tpl.scenario.observation.preview_distance}: the vector env has no preview "
                "sensor; use gymnasium.make (the single env) or null"
            )
        self._init_spaces(tpl, int(num_envs), name, mode, obs_mode, threads, max_episode_steps)
        self.physical_info = bool(physical_info)
        spec = tpl.batch_spec()
        self._init_reward(spec)
        active = self._init_plan(spec)
        self._init_state(active)

    def _init_spaces(
        self,
        tpl: GustAlleviationEnv,
        N: int,
        name: str,
        mode: AutoresetMode,
        obs_mode: str,
        threads: int | None,
        max_episode_steps: int | None,
    ) -> None:
        """Copy the single env's spaces, names and scenario; batch the spaces."""
        T = tpl.n_steps
        self.num_envs = N
        self.dtype = np.dtype(name)
        self.autoreset_mode = mode
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.render_mode = None
        self.scenario = tpl.scenario
        self.config = tpl.config
        self.obs_mode = obs_mode
        self.mach_grid = tpl.mach_grid
        self.altitude_grid = tpl.altitude_grid
        self.observation_names = tpl.observation_names
        self.single_observation_space = tpl.observation_space
        self.single_action_space = tpl.action_space
        self.observation_space = batch_space(tpl.observation_space, N)
        self.action_space = batch_space(tpl.action_space, N)
        self.horizon = T if max_episode_steps is None else min(T, max_episode_steps)
        self.threads = threads
        self._threads = BlasThreads(threads)
        self._n_steps = T

    def _init_reward(self, spec: BatchSpec) -> None:
        """Per-Mach tables, limits and reward weights of the batch (in the env's dtype)."""
        self._tables: tuple[StepTable, ...] = spec.tables
        self._limit = float(spec.failure_limit)
        self._max_change = spec.max_change
        self._q_w, self._q_phi, self._r_u = spec.q_w, spec.q_phi, spec.r_u
        self._remaining = bool(spec.penalty_remaining)
        # the per-env arithmetic of a step runs in the env's dtype (float64: as the single env)
        self._neg_r_u = self.dtype.type(-self._r_u)
        self._neg_q_w = self.dtype.type(-self._q_w)
        self._neg_q_phi = self.dtype.type(-self._q_phi)
        self._mc = self.dtype.type(0.0 if self._max_change is None else self._max_change)
        self._bound32 = np.float32(spec.bound)  # the observation clip, compared in float32

    def _init_plan(self, spec: BatchSpec) -> set[str]:
        """The batch plan of the active inputs and its output columns; the active inputs."""
        active = set()
        if spec.sample_gust:
            active.add("w")
        if spec.sample_boom:
            active |= {"p", "l"}
        tab0 = self._tables[0]
        if tab0.plant.turbulence is not None:
            active.add("e")
        self._plan = plan = BatchPlan(self._tables, active, self.dtype, tab0.n_obs)
        self._n_obs = tab0.n_obs
        lay = tab0.layout
        self._info_names = (*INFO_NAMES, *lay.extra_info)
        self._out = {"cw": lay.reward, "cp": lay.reward + 1, "sum": lay.state_sum} | {
            key: lay.info_column(key) for key in self._info_names
        }
        # the checked structural limits: their ratio columns and failure codes
        self._lim_cols = np.arange(lay.limit, lay.limit + len(lay.limits), dtype=np.int64)
        self._lim_codes = np.array([FAILURES.index(n) for n in lay.limits], np.uint8)
        self._flush_c = self.dtype.type(2.0**-600 if self.dtype == np.float64 else 2.0**-30)
        self._decoupled = plan.decoupled_rows()  # the gust lags: decay freely
        # per-table values, indexed by an env's grid point
        self._multi = len(self._tables) > 1
        self._penalty_t = np.array([t.penalty for t in self._tables])
        self._mach_t = np.array([t.plant.mach for t in self._tables])
        return active

    def _init_state(self, active: set[str]) -> None:
        """State buffers, episode banks and per-env episode values (all at rest)."""
        N = self.num_envs
        plan = self._plan
        sc = self.scenario
        # state: two buffers [rest | x | y] x N, the input one is self._Z[self._p]; the rows
        # of the per-env arrays are padded (columns >= N unused, zero) so that they are not a
        # multiple of 4 KiB apart: the per-env loops touch several rows at once, and rows at
        # such distances alias in the store buffer (4K aliasing, ~4x slower loops)
        L = self._L = plan.r + plan.rows
        Np = padded_width(N, self.dtype)
        self._Z = (np.zeros((L, Np), self.dtype), np.zeros((L, Np), self.dtype))
        self._p = 0
        # two episode banks per env: the running one and the next, pre-drawn
        self._banks = EpisodeBanks(plan, self._tables, sc, N, self.dtype, active)
        self._alias_banks()
        self._base = self._banks.bank_base[0].copy()  # sample 0 of each running episode
        self._clock = 0  # steps taken by the vector env
        # per-env episode values
        self._arange = np.arange(N)
        self._k = np.zeros(N, np.int64)
        self._u = np.zeros(N, self.dtype)  # the applied action
        self._cost = np.zeros(N, self.dtype)  # minus the state cost at the current sample
        self._td_limit = self.dtype.type(self._limit)
        self._group = np.zeros(N, np.int64)
        self._penalty = np.full(N, self._penalty_t[0])
        self._scale = (
            np.repeat(plan.scales[:, :1], N, axis=1).astype(self.dtype) if self._multi else None
        )
        self._members: list[tuple[int, np.ndarray]] = [(0, self._arange)]
        self._code, self._row = plan.recipes()
        self._scales = self._scale if self._multi else plan.scales[:, :1].astype(self.dtype)
        self._info_cols = np.array(
            [self._out[key] for key in self._info_names] if self.physical_info else [], np.int64
        )
        self._W = np.zeros((self._n_obs + 4, Np), self.dtype)  # scratch of the outputs kernel
        self._lim_W = np.zeros((len(self._lim_cols), Np), self.dtype)
        self._none = {  # empty stand-ins for the step-only arguments of the outputs kernel
            "v": np.zeros(0, self.dtype),
            "f": np.zeros(0),
            "b": np.zeros(0, bool),
            "u": np.zeros(0, np.uint8),
        }
        self._ended = np.zeros(N, dtype=bool)  # ended in the last step (autoreset / disabled)
        self._any_ended = False
        self._started = False

    # -- copy and pickle --------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """State without the BLAS controllers (ctypes handles) and the flat view of the data."""
        return {k: v for k, v in self.__dict__.items() if k not in _DERIVED}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._threads = BlasThreads(self.threads)
        self._alias_banks()

    def _alias_banks(self) -> None:
        """Shortcuts to the arrays of the episode banks that every step passes to the kernels."""
        b = self._banks
        self._Dflat, self._cal, self._cal_set, self._block = b.Dflat, b.cal, b.cal_set, b.block
        self._ready = b.ready  # whether each env's next episode is drawn

    # -- properties -------------------------------------------------------------------------

    @property
    def dt(self) -> float:
        """Control interval [s]."""
        return self.scenario.dt

    @property
    def n_steps(self) -> int:
        """Steps per episode of the scenario."""
        return self._n_steps

    @property
    def plants(self) -> tuple[Any, ...]:
        """The augmented plants (``EnvPlant``) of the Mach grid points."""
        return tuple(t.plant for t in self._tables)

    @property
    def tables(self) -> tuple[StepTable, ...]:
        """The step tables of the grid points (the template env's ``batch_spec().tables``)."""
        return self._tables

    @property
    def failure_limit(self) -> float:
        """Limit on |tip deflection| [m]."""
        return self._limit

    @property
    def machs(self) -> np.ndarray:
        """Normal Mach number of each env's episode (N,)."""
        return self._mach_t[self._group]

    @property
    def altitudes(self) -> np.ndarray:
        """Geometric altitude of each env's episode [m] (N,)."""
        return np.asarray(self.altitude_grid, dtype=float)[self._group]

    @property
    def grid_index(self) -> np.ndarray:
        """Index into ``mach_grid`` (and ``plants``) of each env's episode (N,)."""
        return self._group.copy()

    @property
    def elapsed_steps(self) -> np.ndarray:
        """Steps taken in each env's episode (N,)."""
        return self._k.copy()

    @property
    def states(self) -> np.ndarray:
        """Current states x_k (N, n), zero-padded to the largest plant of the Mach grid."""
        p = self._plan
        x = np.empty((self.num_envs, p.n), self.dtype)
        x[:, p.x_order] = self._Z[self._p][p.r : p.r + p.n, : self.num_envs].T
        return x

    def schedule(self, index: int) -> tuple[Any, ...]:
        """The events of env ``index``'s episode (the single env's ``schedule``)."""
        index = int(index)
        return self._banks.schedule(index, int(self._group[index]))

    def cost_matrices(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Q, R, N) of env ``index``'s episode (see the single env)."""
        t = self._tables[int(self._group[index])]
        return t.Q.copy(), t.R.copy(), t.N.copy()

    # -- reset ------------------------------------------------------------------------------

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all envs (or those of ``options["reset_mask"]``).

        Parameters
        ----------
        seed : int, sequence of int or None, optional
            int: env i is seeded with ``seed + i``; a sequence: one seed (or None) per env.
        options : dict, optional
            ``reset_mask`` (bool array (N,)), ``mach`` (a grid value or N of them).

        Returns
        -------
        observations : ndarray (N, n_obs) float32
        info : dict of arrays
            ``time``, ``action_applied``, the physical values and ``mach``.
        """
        N = self.num_envs
        mask = mach = None
        if options:
            bad = set(options) - set(RESET_OPTIONS)
            if bad:
                raise ValueError(
                    f"reset options {sorted(bad)}: unknown; allowed: {', '.join(RESET_OPTIONS)}"
                )
            mask = options.get("reset_mask")
            mach = options.get("mach")
        if mask is not None:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (N,):
                raise ValueError(f"reset option reset_mask: expected a bool array of shape ({N},)")
            if not mask.any():
                raise ValueError("reset option reset_mask: no env selected")
            if not self._started and not mask.all():
                raise ValueError("reset option reset_mask: the first reset must reset all envs")
            ids = np.flatnonzero(mask)
        else:
            ids = self._arange
        banks = self._banks
        seeds = seed_list(seed, N)
        if mach is not None and self.scenario.altitude is not None:
            raise ValueError(
                "reset option mach: the scenario draws the altitude too (altitude grid "
                f"{self.scenario.altitude.grid} m); choose a flight point with the single env"
            )
        groups = None if mach is None else grid_indices(self.mach_grid, mach, N)
        # a new seed, or a given Mach number, invalidates a pre-drawn episode
        banks.reseed(ids, seeds)
        if groups is not None:
            banks.undo_draws(ids)
        with self._threads, np.errstate(all="ignore"):
            need = ids[~banks.ready[ids]]
            banks.fill(need, None if groups is None else groups[need])
            Zin, Zalt = self._Z[self._p], self._Z[1 - self._p]
            self._activate(ids, Zin, Zalt)
            obs, info, _ = self._outputs(Zin, Zalt)
        self._ended[ids] = False
        self._any_ended = bool(self._ended.any())
        self._started = True
        info["action_applied"] = self._u.astype(self.dtype)
        info["mach"] = self._mach_t[self._group]
        return obs, info

    def _activate(self, ids: np.ndarray, Zin: np.ndarray, Zalt: np.ndarray) -> None:
        """Start the pre-drawn episodes of envs ``ids``.

        ``Zin`` (the next product's input) receives x_0, y_0, d_0 and the read-out entries at
        sample 1; the rest rows of ``Zalt`` the entries at sample 0 that the outputs read.
        """
        if not len(ids):
            return
        plan, b = self._plan, self._banks
        activate(
            ids, b.act, b.ready, Zin, Zalt, b.bank_in, b.bank_alt, self._k, self._u, self._base,
            b.bank_base, bool(plan.data_names), plan.segment, b.cal, b.cal_set, b.cal_slots,
            b.seg_at, b.seg_to, self._clock,
        )  # fmt: skip
        if self._multi:
            g = b.bank_group[b.act[ids], ids]
            self._group[ids] = g
            self._penalty[ids] = self._penalty_t[g]
            self._scale[:, ids] = plan.scales[:, g]
            order = np.argsort(self._group, kind="stable")
            counts = np.bincount(self._group, minlength=len(self._tables))
            parts = np.split(order, np.cumsum(counts)[:-1])
            self._members = [(g, idx) for g, idx in enumerate(parts) if idx.size]

    def _autoreset(self, mask: np.ndarray, Zin: np.ndarray, Zalt: np.ndarray) -> None:
        """Restart the envs of ``mask`` (drawing first if one has no next episode)."""
        ids, all_ready = ended_ids(mask, self._ready)
        if not all_ready:
            self._banks.fill(np.flatnonzero(~self._ready), None)  # all stale envs, in one batch
        self._activate(ids, Zin, Zalt)

    # -- step -------------------------------------------------------------------------------

    def _action_error(self, actions: Any) -> Exception:
        N = self.num_envs
        if not isinstance(actions, np.ndarray):
            return TypeError(
                f"actions must be a numpy array of shape ({N}, 1) and float dtype, got "
                f"{type(actions).__name__}"
            )
        if actions.shape != (N, 1):
            return ValueError(f"actions must have shape ({N}, 1), got {actions.shape}")
        if actions.dtype.kind != "f":
            return TypeError(f"actions must have a float dtype (float32), got {actions.dtype}")
        bad = np.flatnonzero(~np.isfinite(actions[:, 0]))
        shown = ", ".join(str(i) for i in bad[:8]) + (", ..." if len(bad) > 8 else "")
        return ValueError(
            f"actions must be finite: {len(bad)} non-finite (envs {shown}), e.g. "
            f"{actions[bad[0], 0]!r}"
        )

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Apply the flap commands of all envs for one interval dt.

        Parameters
        ----------
        actions : ndarray (N, 1), float
            Flap commands in [-1, 1] (saturated outside).

        Returns
        -------
        observations, rewards, terminations, truncations, info
            See the class docstring.
        """
        if (
            type(actions) is not np.ndarray
            or actions.shape != (self.num_envs, 1)
            or actions.dtype.kind != "f"
        ):
            raise self._action_error(actions)
        if actions.dtype not in _NATIVE:  # (float16, longdouble: NumPy's check and cast)
            if not np.isfinite(actions).all():
                raise self._action_error(actions)
            with np.errstate(all="ignore"):
                actions = actions.astype(np.float64)
        if not self._started:
            raise RuntimeError("step() called before reset(); call reset() first")
        any_ended = self._any_ended
        if any_ended and self.autoreset_mode is AutoresetMode.DISABLED:
            idx = np.flatnonzero(self._ended)
            raise RuntimeError(
                f"step(): envs {idx[:8].tolist()} have ended (autoreset_mode=DISABLED); reset "
                "them with reset(options={'reset_mask': mask})"
            )
        a = np.empty(self.num_envs, self.dtype)
        Zc = self._Z[self._p]
        if not clip_actions(actions, a, self._u, self._mc, self._max_change is not None, Zc[0]):
            raise self._action_error(actions)
        with self._threads, np.errstate(all="ignore"):
            return self._step(a, any_ended)

    def _step(
        self, a: np.ndarray, any_ended: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        plan = self._plan
        r, n = plan.r, plan.n
        Zc, Zn = self._Z[self._p], self._Z[1 - self._p]
        if self._multi:
            for g, idx in self._members:
                Zn[r:, idx] = plan.G[g] @ Zc[: r + n, idx]
        else:
            d = plan.dense
            np.matmul(plan.G_dense[0], Zc[: r + n], out=Zn[r + d.start : r + d.stop])
            if plan.sparse_rows.size:
                sparse_rows(
                    Zn, Zc, r, plan.sparse_rows, plan.sparse_cols, plan.sparse_vals[0],
                    self.num_envs,
                )  # fmt: skip
        self._clock += 1
        if self._clock % self.FLUSH_EVERY == 0:
            self._flush(Zn[r : r + n])
        elif self._clock % 4 == 0:
            if isinstance(self._decoupled, slice):
                self._flush(Zn[self._decoupled])
            elif self._decoupled.size:
                rows = Zn[self._decoupled]
                self._flush(rows)
                Zn[self._decoupled] = rows
        # the next product's entries, k + 1, and the reward's action and state-cost terms
        ended = self._ended
        restart = any_ended and self.autoreset_mode is AutoresetMode.NEXT_STEP
        reward = np.empty(self.num_envs, self.dtype)
        advance(
            Zn, Zc, self._k, self._base, self._Dflat, self._block, plan.n_cur, plan.next_start,
            plan.segment, self._cal, self._cal_set, self._clock % (len(self._cal) - 1), a,
            self._cost, self._neg_r_u, ended, restart, reward,
        )  # fmt: skip
        if restart:
            self._autoreset(ended, Zn, Zc)
        obs, info, (rewards, failed, trunc, failure, n_fail, n_done) = self._outputs(
            Zn, Zc, reward, restart
        )
        if n_fail and self.physical_info:
            info["failure"] = failure  # index into FAILURES
            info["_failure"] = failed
        self._u = a
        if self.physical_info:
            info["action_applied"] = a.copy()
        done = failed | trunc
        self._p = 1 - self._p
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            if n_done:
                final_obs = np.zeros_like(obs)
                final_obs[done] = obs[done]
                final = info
                self._autoreset(done, Zn, Zc)  # Zn is now the input buffer
                obs, info, _ = self._outputs(Zn, Zc)
                if self.physical_info:
                    info["action_applied"] = self._u.astype(self.dtype)
                info["final_obs"] = final_obs
                info["_final_obs"] = done
                info["final_info"] = final
                info["_final_info"] = done
        else:
            self._ended = done
            self._any_ended = n_done > 0
        return obs, rewards, failed, trunc, info

    def _flush(self, x: np.ndarray) -> None:
        """Zero the tiny states (no subnormal numbers in the product), in place: x <- (x + c) - c.

        With c = 2^-600 (float64) / 2^-30 (float32), values above c 2^25 (1e-173 / 0.03) are
        left exactly as they are, smaller ones are rounded to a multiple of ulp(c), i.e.
        changed by at most 1e-197 / 3e-17 (far below float32's resolution of the states), and
        those below ulp(c) / 2 become zero. Freely decaying states (the gust lags after a gust,
        decaying by up to 1e-7 per step) would otherwise pass through subnormal numbers, which
        make the product ~40 % slower on x86 (microcode assists). The rows without coupling to
        other states are rounded every fourth step (a state below ulp(c) / 2 stays above the
        subnormal range for 4 such steps), all rows every ``FLUSH_EVERY`` steps.
        """
        c = self._flush_c
        x += c
        x -= c

    # -- outputs ----------------------------------------------------------------------------

    def _outputs(
        self,
        Zs: np.ndarray,
        Zr: np.ndarray,
        reward: np.ndarray | None = None,
        restart: bool = False,
    ) -> tuple[np.ndarray, dict[str, Any], tuple[Any, ...]]:
        """Observations, info and the next state cost of the state buffer Zs and entries of Zr.

        With the step's ``reward`` (action and state terms, env dtype) also the step's
        (rewards float64, failed, trunc, failure codes, number failed, number ended).
        """
        N = self.num_envs
        obs = np.empty((N, self._n_obs), np.float32)
        values = np.empty((len(self._info_cols), N), self.dtype)
        o = self._out
        step = reward is not None
        if step:
            rewards, failed = np.empty(N), np.empty(N, bool)
            trunc, failure = np.empty(N, bool), np.empty(N, np.uint8)
        else:
            e = self._none
            reward, rewards, failed, trunc, failure = e["v"], e["f"], e["b"], e["b"], e["u"]
        time = np.empty(N) if self.physical_info else self._none["f"]
        n_fail, n_done = outputs(
            Zs, Zr, self._code, self._row, self._scales, self._bound32, obs, self._W,
            self._info_cols, values, o["cw"], o["cp"], o["sum"], o["tip_deflection"],
            self._neg_q_w, self._neg_q_phi, self._cost, step, reward, self._k, self.horizon,
            self._ended, restart, self._td_limit,
            self._penalty if self._multi else self._penalty_t, self._n_steps, self._remaining,
            rewards,
            failed, trunc, failure, time, self.scenario.dt, self._lim_cols, self._lim_codes,
            self._lim_W,
        )  # fmt: skip
        info: dict[str, Any] = {}
        if self.physical_info:
            info["time"] = time
            info.update(zip(self._info_names, values))
        return obs, info, (rewards, failed, trunc, failure, n_fail, n_done)

    def __repr__(self) -> str:
        return (
            f"GustAlleviationVectorEnv(num_envs={self.num_envs}, scenario={self.scenario.name!r}, "
            f"dtype={self.dtype.name}, autoreset_mode={self.autoreset_mode.name})"
        )
