"""The benchmark's presets and its targets, as data.

A preset names the scenarios, the controllers, the episodes per scenario, the training budget
and seeds of the learned controllers and the bootstrap resamples (``wing-env benchmark``:
:data:`FULL`; ``--quick``: :data:`QUICK`; ``--name standard``: :data:`STANDARD`, the published
``results/standard/`` on v2; ``--name standard-v1``: :data:`STANDARD_V1`, the earlier v1 run in
``results/standard-v1/``). The targets of the learned controllers (:data:`TARGETS`) are judged on
the IQM efficacy's 95 % CI by :func:`agents.benchmark.summary.rl_targets`.
"""

from __future__ import annotations

from dataclasses import dataclass

from wing_env import ENV_ID_V1

__all__ = [
    "FULL",
    "MIN_CLAIM_EPISODES",
    "PLOT_METRICS",
    "PRESETS",
    "QUICK",
    "REFERENCES",
    "STANDARD",
    "STANDARD_V1",
    "TARGETS",
    "Target",
]

#: ``--quick``: the README's main job. PPO is trained (the shipped config, its full budget on
#: its batched envs) on ``gust`` only, from 2 seeds, one worker each; the other scenarios run
#: the model-based controllers. About two minutes on 2 cores.
QUICK = {
    "scenarios": ("gust", "mach-random", "servo", "flutter"),
    "controllers": ("openloop", "lqr", "lqr-fixed", "lqg", "mpc", "clairvoyant", "ppo"),
    "learned_scenarios": ("gust",),
    "episodes": 4,
    "timesteps": None,  # the agent config's n_timesteps: a trained policy
    "n_envs": None,
    "train_seeds": 2,
    "eval_episodes": 1,
    "resamples": 1000,
}
#: Every model-based controller, in report order.
_CLASSICAL = ("openloop", "lqr", "lqr-fixed", "lqg", "mpc", "mpc-lqg", "clairvoyant")
FULL = {
    "scenarios": (
        "gust",
        "saturated",
        "mach-random",
        "servo",
        "flutter",
        "boom",
        "turbulence",
        "mixed",
    ),
    "controllers": (*_CLASSICAL, "ppo"),
    "episodes": 40,
    "timesteps": None,  # the agent config's n_timesteps
    "n_envs": None,  # the agent config's
    "train_seeds": 5,
    "eval_episodes": 5,
    "resamples": 2000,
}
#: ``wing-env benchmark --name standard-v1``: the v1 benchmark (``results/standard-v1/``), kept
#: so it reproduces. Every learned controller trained from 5 seeds with the v1 blocks of
#: configs/agents/*.yaml (their n_timesteps and n_envs); 60 minutes on 2 cores.
STANDARD_V1 = {
    "env_id": ENV_ID_V1,  # pinned: results/standard-v1/ is a v1 run and reproduces unchanged
    "scenarios": ("gust", "mach-random", "servo", "flutter", "saturated"),
    "controllers": (*_CLASSICAL, "ppo", "sac", "td3"),
    "episodes": 30,
    "timesteps": None,  # each agent config's n_timesteps (the tuned budget)
    "n_envs": None,
    "train_seeds": 5,
    "eval_episodes": 3,
    "resamples": 2000,
    "workers": None,  # one process per core
}
#: ``wing-env benchmark --name standard``: the published benchmark on the v2 flight scenarios
#: (``results/standard/``, issue 21). Batched training (configs/agents/*.yaml, v2 blocks) to a
#: plateau: each run stops at the first callback evaluation (20 per cap, 10 episodes each) where
#: the last quarter of its training improved the best evaluation return by less than 2 % of
#: the open-loop -> LQR gap, no earlier than a quarter of its cap. The on-policy caps are twice
#: the config's n_timesteps (a run not plateaued at its budget trains on; one that plateaus
#: earlier stops); the off-policy caps are their budgets (1M env steps: an SAC run to 2M cost
#: more than six minutes of a core, and 25 of them would not fit the two hours). How each run
#: ended is in results.json. PPO from 10 training seeds, the others from 5; the residual
#: ``ppo+lqg`` on ``servo`` and ``saturated`` only.
STANDARD = {
    "scenarios": ("gust", "mach-random", "servo", "flutter", "saturated"),
    "controllers": (*_CLASSICAL, "ppo", "sac", "td3", "ppo+lqg"),
    # the residual is for the actuator-limited scenarios (issue 21 section 2)
    "controller_scenarios": {"ppo+lqg": ("servo", "saturated")},
    "episodes": 30,
    "timesteps": None,  # each agent config's n_timesteps, times cap_factor: the cap
    "cap_factor": {"ppo": 2, "ppo+lqg": 2},  # the others: their budget
    "n_envs": None,
    "train_seeds": 5,
    "train_seeds_per_algo": {"ppo": 10},
    "eval_episodes": 10,
    "evaluations": 20,
    "plateau_fraction": 0.02,
    "resamples": 2000,
    "workers": None,  # one process per core
}
#: Presets selected by ``--name`` (otherwise :data:`FULL`; ``--quick``: :data:`QUICK`).
PRESETS = {"standard": STANDARD, "standard-v1": STANDARD_V1}
MIN_CLAIM_EPISODES = 10  # fewer episodes: the bootstrap CI is not trusted to carry a claim
#: Paired differences and P(improvement) are against these (lqr-fixed only where it runs).
REFERENCES = ("lqr", "lqg", "lqr-fixed", "mpc")
PLOT_METRICS = (
    ("return", "return [-]"),
    ("peak_tip_deflection_m", "peak tip deflection [m]"),
    ("rms_tip_deflection_m", "RMS tip deflection [m]"),
    ("peak_tip_twist_rad", "peak tip twist [rad]"),
    ("peak_root_bending_moment_nm", "peak root bending moment [N m]"),
    ("efficacy", "efficacy (J_open - J)/(J_open - J_clairvoyant)"),
)


@dataclass(frozen=True)
class Target:
    """A target of a scenario's learned controllers, on their IQM efficacy's 95 % CI.

    Attributes
    ----------
    label : str
        The sentence in the report.
    scenario : str or None
        The scenario it applies to (None: every scenario).
    reference : str or None
        The controller whose IQM efficacy (point estimate) is the threshold; None: 0 (the
        open loop's efficacy by definition).
    margin : float
        Added to the reference's efficacy [-].
    strict : bool
        The CI's lower end must exceed the threshold (else reach it).
    each : bool
        Judged for every learned controller (else for the best: the highest IQM efficacy).
    """

    label: str
    scenario: str | None = None
    reference: str | None = None
    margin: float = 0.0
    strict: bool = False
    each: bool = False


#: The learned controllers' targets (issue 21 §3), in report order (per scenario: those that
#: apply, in this order). Met only where the lower end of the IQM efficacy's 95 % CI clears the
#: threshold, so a met target is a claim the CI carries.
TARGETS = (
    Target("best learned > LQG", scenario="gust", reference="lqg", strict=True),
    Target("best learned >= LQR", scenario="mach-random", reference="lqr"),
    Target(
        "best learned > lqr-fixed + 0.05",
        scenario="mach-random",
        reference="lqr-fixed",
        margin=0.05,
        strict=True,
    ),
    Target("best learned > MPC", scenario="servo", reference="mpc", strict=True),
    Target("best learned > MPC", scenario="saturated", reference="mpc", strict=True),
    Target("best learned >= LQR", scenario="flutter", reference="lqr"),
    Target("each algorithm above open loop (CI > 0)", strict=True, each=True),
)
