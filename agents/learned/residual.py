"""Residual learned controllers: the LQG command plus a learned correction (``ppo+lqg``).

When a linear law is near-optimal but constraints bind (the actuator-limited ``servo`` and
``saturated`` scenarios), the control literature learns a correction to it rather than the
whole law (residual policy learning: Johannink et al. 2019, Silver et al. 2018). Here the
linear law is :class:`agents.control.lqr.LQG` (LQR on a steady-state Kalman estimate from the
sensor observations) and the action the env gets is

    a = clip(u_lqg + residual_scale * a_policy, -1, 1),

with a_policy in [-1, 1] the policy's output and ``residual_scale`` a key of the agent
config (default :data:`agents.learned.hyperparams.RESIDUAL_SCALE`, recorded in ``run.json``).
Sign convention as the env's: +1 = full nose-up command. The estimator is propagated with the
action actually sent (as LQG propagates its own), so with a_policy = 0 the controller *is* LQG,
action for action (a test).

What the policy sees: the env's observation (the sensors; with the v2 flap the applied flap
angle ``actuator``; ``mach``/``altitude`` where they vary) followed by
:data:`RESIDUAL_INPUTS`: the LQG command u_lqg of this step and the action sent at the
previous step (0 at an episode start), both in [-1, 1]. VecNormalize (and ``frame_stack``)
apply to this augmented observation as to any.

Two implementations of the same arithmetic:

- :class:`ResidualLQGVecEnv`, an SB3 ``VecEnvWrapper`` for training (and the training
  callback's evaluation): the estimator of all N envs runs at once
  (:class:`agents.control.lqg_batch.BatchLQG`); an env that autoresets (same-step,
  ``dones[i]``) gets a fresh estimate and its grid point's gains, and its
  ``terminal_observation`` is augmented with the command its estimator would give there.
- :class:`ResidualController`, the single-env controller the evaluator runs
  (:func:`load_residual` is the registry's factory): :class:`LQG` itself plus the trained
  policy (a run folder or an exported policy).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnvWrapper

from agents.learned.hyperparams import RESIDUAL_INPUTS, RESIDUAL_SCALE
from agents.registry import algo_spec
from wing_env.config_core import ConfigError

__all__ = [
    "RESIDUAL_INPUTS",
    "ResidualController",
    "ResidualLQGVecEnv",
    "augment",
    "load_residual",
    "residual_env",
    "residual_space",
]


def residual_space(space: spaces.Box) -> spaces.Box:
    """The env's observation Box with :data:`RESIDUAL_INPUTS` appended (bounds [-1, 1])."""
    k = len(RESIDUAL_INPUTS)
    low = np.concatenate([np.asarray(space.low, np.float32), -np.ones(k, np.float32)])
    high = np.concatenate([np.asarray(space.high, np.float32), np.ones(k, np.float32)])
    return spaces.Box(low=low, high=high, dtype=np.float32)


def augment(obs: np.ndarray, command: np.ndarray, last_action: np.ndarray) -> np.ndarray:
    """Observations (n, n_obs) with the commands and last actions (n,) appended (float32)."""
    o = np.asarray(obs, dtype=np.float32)
    extra = np.stack([command, last_action], axis=-1).astype(np.float32)
    return np.concatenate([o, extra], axis=-1)


def _design_source(venv):
    """(tables, scenario, grid points) of the envs under ``venv`` (wrappers walked through).

    The batched env (:class:`agents.learned.vec_adapter.GustAlleviationSB3VecEnv`) gives its
    vector env's tables and ``grid_index``; a ``DummyVecEnv`` of single envs the first env's
    tables and each env's grid point (the table of its current plant).
    """
    from agents.learned.vec_adapter import GustAlleviationSB3VecEnv

    inner = venv
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    if isinstance(inner, GustAlleviationSB3VecEnv):
        vec = inner.venv
        return vec.tables, vec.scenario, lambda: vec.grid_index
    envs = getattr(inner, "envs", None)
    if envs is None:
        raise TypeError(
            f"residual controller: cannot read the plants of a {type(inner).__name__} "
            "(expected the batched env's SB3 adapter or a DummyVecEnv)"
        )
    bases = [e.unwrapped for e in envs]

    def groups() -> np.ndarray:
        return np.array([_grid_point(b) for b in bases], dtype=np.int64)

    return bases[0].batch_spec().tables, bases[0].scenario, groups


def _grid_point(base) -> int:
    """Index of a single env's current plant in its step tables."""
    plant = base.plant
    return next(i for i, t in enumerate(base.batch_spec().tables) if t.plant is plant)


class ResidualLQGVecEnv(VecEnvWrapper):
    """The policy's action -> clip(u_lqg + scale * action, -1, 1) for every env of a VecEnv.

    Parameters
    ----------
    venv : VecEnv
        The batched env's adapter (possibly under ``VecMonitor``) or a ``DummyVecEnv`` of
        single envs; VecNormalize and VecFrameStack go outside this wrapper.
    scale : float
        ``residual_scale`` [-].

    Notes
    -----
    Observations are :func:`residual_space`'s (module notes). Actions (N, 1) or (N,) in
    [-1, 1]. Rewards, dones and infos are the env's; ``terminal_observation`` is augmented.
    """

    def __init__(self, venv, scale: float = RESIDUAL_SCALE) -> None:
        tables, scenario, self._groups = _design_source(venv)
        from agents.control.lqg_batch import BatchLQG  # python-control: only for a residual

        self.lqg = BatchLQG(tables, scenario, venv.num_envs)
        self.scale = float(scale)
        self._u = np.zeros(venv.num_envs)
        super().__init__(venv, observation_space=residual_space(venv.observation_space))

    def reset(self) -> np.ndarray:
        """Reset the envs and every estimate; the augmented first observations."""
        obs = self.venv.reset()
        self.lqg.reset(self._groups())
        self._u = self.lqg.command(obs)
        return augment(obs, self._u, self.lqg.action)

    def step_async(self, actions: np.ndarray) -> None:
        """Send clip(u_lqg + scale * actions) and propagate the estimates with it."""
        a_rl = np.asarray(actions, dtype=np.float64).reshape(self.num_envs)
        a = np.clip(self._u + self.scale * a_rl, -1.0, 1.0)
        self.lqg.commit(a)
        self.venv.step_async(a.astype(np.float32)[:, None])

    def step_wait(self):
        """Step; envs that ended get a fresh estimate (same-step autoreset)."""
        obs, rewards, dones, infos = self.venv.step_wait()
        if np.any(dones):
            rows = np.flatnonzero(dones)
            final = np.stack([infos[i]["terminal_observation"] for i in rows.tolist()])
            last = augment(final, self.lqg.peek(final, rows), self.lqg.action[rows])
            for j, i in enumerate(rows.tolist()):
                infos[i]["terminal_observation"] = last[j]
            self.lqg.reset(self._groups(), mask=np.asarray(dones, dtype=bool))
        self._u = self.lqg.command(obs)
        return augment(obs, self._u, self.lqg.action), rewards, dones, infos


def residual_env(venv, algo: str, scale: float | None = None):
    """``venv`` wrapped for ``algo``: :class:`ResidualLQGVecEnv` for a residual one, else itself.

    ``scale``: the config's ``residual_scale`` (None: :data:`RESIDUAL_SCALE`).
    """
    if algo_spec(algo).residual is None:
        return venv
    return ResidualLQGVecEnv(venv, RESIDUAL_SCALE if scale is None else scale)


class _GridPoint:
    """The surface of an env :class:`LQG` reads, at the grid point a reset's ``info`` names.

    The evaluator loads a learned controller once and runs it on a fresh env per episode
    (:func:`agents.evaluate.run_chunk`); the LQG inside must design for each episode's plant,
    not the first env's. The step tables are the same for every env of the scenario, so the
    gains are the ones :class:`LQG` on the episode's own env designs (bitwise: the same inputs).
    """

    def __init__(self, env: Any) -> None:
        base = env.unwrapped
        self.tables = base.batch_spec().tables
        self.scenario = base.scenario
        self.table = self.tables[_grid_point(base)]

    @property
    def unwrapped(self) -> _GridPoint:
        return self

    @property
    def plant(self):
        """The plant of the selected grid point."""
        return self.table.plant

    def cost_matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Q, R, N) of the selected grid point (as the env's)."""
        t = self.table
        return t.Q.copy(), t.R.copy(), t.N.copy()

    def observation_model(self) -> dict[str, np.ndarray]:
        """The observation model of the selected grid point (as the env's)."""
        return self.table.observation_model()

    def select(self, info: dict[str, Any] | None) -> None:
        """The grid point of the episode whose reset ``info`` this is (``mach``, ``altitude_m``)."""
        if len(self.tables) == 1:
            return
        if not info or "mach" not in info:
            raise ValueError("residual controller: reset(seed, info) needs the env's reset info")
        hits = [
            t
            for t in self.tables
            if t.plant.mach == info["mach"]
            and ("altitude_m" not in info or t.altitude_m == info["altitude_m"])
        ]
        if len(hits) != 1:
            raise ValueError(
                f"residual controller: {len(hits)} grid points match mach = {info['mach']}"
                f"{', altitude ' + str(info['altitude_m']) if 'altitude_m' in info else ''}"
            )
        self.table = hits[0]


class ResidualController:
    """A residual controller on one env: :class:`LQG` plus a trained policy's correction.

    Parameters
    ----------
    policy : controller
        The trained policy on the augmented observation (:class:`agents.learned.policy.
        SB3Policy` or :class:`agents.learned.exported.ExportedPolicy`), or any object with
        ``reset`` and ``act``.
    env : gymnasium.Env
        An env of the scenario it runs on (its step tables; each episode's grid point is read
        from the reset ``info``, so the controller may run on other envs of the scenario).
    scale : float
        ``residual_scale`` [-].
    name : str
        The controller's name (``ppo+lqg``).
    """

    needs_state = False

    def __init__(self, policy: Any, env: Any, scale: float, name: str = "ppo+lqg") -> None:
        self.policy = policy
        self._point = _GridPoint(env)
        from agents.control.lqr import LQG

        self.lqg = LQG(self._point)
        self.scale = float(scale)
        self.name = name

    def reset(self, seed: int | None = None, info: dict[str, Any] | None = None) -> None:
        """Start an episode: its grid point's gains, a fresh estimate, no policy history."""
        self._point.select(info)
        self.lqg.reset(seed, info)
        self.policy.reset(seed, info)

    def observe_state(self, x: np.ndarray) -> None:
        """Not used (output feedback)."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action clip(u_lqg + scale * policy(obs, u_lqg, a_prev), -1, 1): (1,) float32."""
        last = self.lqg.last_action
        u = self.lqg.command(obs)
        z = augment(np.asarray(obs).reshape(1, -1), np.array([u]), np.array([last]))[0]
        correction = float(np.asarray(self.policy.act(z)).reshape(-1)[0])
        a = min(1.0, max(-1.0, u + self.scale * correction))
        self.lqg.commit(a)
        return np.array([a], dtype=np.float32)


def load_residual(
    model: str | Path,
    algo: str,
    *,
    env: Any = None,
    trust_pickle: bool = False,
    scenario: str | None = None,
    allow_other_scenario: bool = False,
) -> ResidualController:
    """The registry's factory of a residual controller: the model's policy plus LQG on ``env``.

    ``model`` is a training run folder (``residual_scale`` from its ``run.json``) or an
    exported policy (from its ``policy.json``); the other arguments as
    :func:`agents.learned.load.load_policy`.
    """
    from agents.learned.load import load_policy, residual_scale

    if algo_spec(algo).residual is None:
        raise ConfigError(f"controller = {algo}: not a residual controller")
    if env is None:
        raise ConfigError(f"controller = {algo}: needs the env it runs on")
    policy = load_policy(
        model,
        algo,
        env=env,
        trust_pickle=trust_pickle,
        scenario=scenario,
        allow_other_scenario=allow_other_scenario,
        observation_space=residual_space(env.observation_space),
    )
    return ResidualController(policy, env, residual_scale(model), algo)
