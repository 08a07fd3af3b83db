"""Baseline operating policies of ``bigend/BearingWear-v1`` (and v0: same spaces).

Every policy is a callable ``policy(obs, info) -> action`` that returns an action of the
env's action space (normalised ``[-1, 1]`` set-points, or a ``Discrete(9)`` index), plus a
``reset()`` that clears any per-episode memory; call it after every ``env.reset``.
:func:`make_policy` builds one by name against an env (wrapped or not), reading the
set-point ranges from ``env.unwrapped.physics``:

========== ==================================================================
name       behaviour
========== ==================================================================
constant   fixed ``speed_rpm`` [rpm] and ``load_nm`` [N m] (default 3000 / 110)
random     uniform in the action space, drawn from a passed ``numpy`` Generator
gentle     always the lowest speed and load of the ranges
harsh      always the highest speed and load of the ranges
threshold  condition-based: harsh until the knock indicator ``knock_ratio`` in the
           observation exceeds ``threshold`` [-], then gentle (latched by default)
duty       a daily duty cycle: set-points switched by the hour of the day
           (:data:`DEFAULT_DUTY_SCHEDULE`), the day's start phase drawn from ``rng``
========== ==================================================================

The knock indicator (``simulator.vibration.features``) is the peak of the cycle-averaged squared
envelope in the monitored cylinder's window over that of the other cylinders: about 1
for a healthy bearing, rising past 2-4 as the worn clearance makes the big end knock
(on v1 only in the last few per cent of a held set-point's life in hours, where the
wear runs away: :data:`DEFAULT_KNOCK_THRESHOLD`).
The latch matters: a worn bearing run gently knocks less, so an unlatched rule would
return to harsh operation and oscillate.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from simulator._validation import check_range
from simulator.vibration.features import FEATURE_NAMES

__all__ = [
    "POLICIES",
    "Policy",
    "ConstantPolicy",
    "RandomPolicy",
    "ThresholdPolicy",
    "DutyCyclePolicy",
    "DEFAULT_DUTY_SCHEDULE",
    "make_policy",
    "setpoint_to_action",
    "KNOCK_INDEX",
    "knock_index",
    "DEFAULT_KNOCK_THRESHOLD",
    "setpoint_grid_actions",
    "ResidualSetpointActions",
    "ServiceHoursObservation",
    "residual_actions",
    "hours_observation",
    "mission_hours",
    "BatchPipeline",
    "RESIDUAL_BASE",
    "RESIDUAL_SCALE",
    "residual_base",
    "SetpointGridActions",
    "ProbeThenCommit",
    "ProbeCommitBatch",
    "probe_mean",
    "ae_bin",
    "commit_observation",
    "PROBE_STEPS",
]

#: Index of the knock indicator in the ``features`` observation.
KNOCK_INDEX = FEATURE_NAMES.index("knock_ratio")

#: Default knock-ratio threshold of the ``threshold`` policy [-]. Measured on v1 (coarse
#: surrogate, the nominal unit of ``tests/agents/conftest.py``, stochastic process off,
#: 1 h steps to resolve the curve): healthy records read about 1 (1000 gentle-hold records
#: 0.70-1.34, 40 units at reset 0.80-1.24 as the 5-95 % range); at the harsh set-point the
#: median record passes 1.5 at 180-190 um (1.8x the initial clearance), at 538 h of a
#: 563 h life that ends in ``lining_wear_through`` at 250 um, so at v1's 25 h steps the
#: alarm fires about one step before the failure; at 2250 rpm / 80 N m the ratio rises
#: earlier (records' 90th percentile at 1.5 near 165 um). A lower level alarms on healthy
#: noise: 1.5 is above every healthy record measured.
DEFAULT_KNOCK_THRESHOLD = 1.5

#: Names accepted by :func:`make_policy`.
POLICIES = ("constant", "random", "gentle", "harsh", "threshold", "duty")

#: The default day of the ``duty`` policy: ``(hours, speed_rpm, load_nm)`` segments [h,
#: rpm, N m] in order, summing to 24 h. A genset or pump engine's day: light load at
#: night, a morning ramp, full load through the working day, part load in the evening.
#: Every set-point lies in the env's default ranges (1500-3000 rpm, 50-110 N m).
DEFAULT_DUTY_SCHEDULE = (
    (8.0, 1500.0, 50.0),
    (2.0, 2250.0, 80.0),
    (8.0, 3000.0, 110.0),
    (2.0, 2600.0, 95.0),
    (4.0, 2000.0, 65.0),
)


def knock_index(env):
    """Column of ``knock_ratio`` in ``env``'s observation, or None where the observation
    does not begin with the envelope features (``envs.bearing_wear.FEATURE_OBS_MODES``).
    A vector env or a wrapper is read through ``unwrapped``."""
    from envs.bearing_wear import FEATURE_OBS_MODES

    u = getattr(env, "unwrapped", env)
    return KNOCK_INDEX if getattr(u, "obs_mode", "features") in FEATURE_OBS_MODES else None


def _physics(env):
    u = getattr(env, "unwrapped", env)
    ph = getattr(u, "physics", None)
    if ph is None:
        raise TypeError(f"env {env!r} has no .unwrapped.physics; expected a BearingWearEnv")
    return u, ph


def setpoint_to_action(env, speed_rpm: float, load_nm: float):
    """Normalised action of the set-point (``speed_rpm`` [rpm], ``load_nm`` [N m]).

    The inverse of :meth:`envs.backend.EnvPhysics.action_to_setpoint`. With a discrete
    action space the nearest of the 9 grid set-points (in normalised units) is returned.

    Raises
    ------
    ValueError
        If a set-point is outside the env's ``speed_range_rpm`` / ``load_range_nm``.
    """
    u, ph = _physics(env)
    s0, s1 = ph.speed_range_rpm
    l0, l1 = ph.load_range_nm
    speed = check_range("speed_rpm", speed_rpm, s0, s1, unit="rpm")
    load = check_range("load_nm", load_nm, l0, l1, unit="N m")
    a = np.array(
        [2.0 * (speed - s0) / (s1 - s0) - 1.0, 2.0 * (load - l0) / (l1 - l0) - 1.0],
        dtype=np.float32,
    )
    if getattr(u, "action_type", "continuous") == "discrete":
        from envs.bearing_wear import DISCRETE_ACTIONS

        return int(np.argmin(np.sum((DISCRETE_ACTIONS - a) ** 2, axis=1)))
    return np.clip(a, -1.0, 1.0)


def _require_continuous(env, wrapper: str) -> None:
    """Refuse a ``wrapper`` over an env whose actions are not the continuous set-points."""
    kind = getattr(env.unwrapped, "action_type", "continuous")
    if kind != "continuous":
        raise ValueError(f"{wrapper} needs action_type='continuous', got {kind!r}")


def _require_1d_box(env, wrapper: str) -> spaces.Box:
    """``env``'s observation space, refused unless a 1-D ``Box``."""
    box = env.observation_space
    if not isinstance(box, spaces.Box) or len(box.shape) != 1:
        raise ValueError(f"{wrapper} needs a 1-D Box observation, got {box}")
    return box


class Policy:
    """A fixed action, whatever the observation (the base of the open-loop baselines)."""

    name = "policy"

    def __init__(self, action, name: str | None = None):
        self._action = action
        if name is not None:
            self.name = name

    def reset(self) -> None:
        """Forget per-episode memory (none here)."""

    def __call__(self, obs, info=None):
        a = self._action
        return a.copy() if isinstance(a, np.ndarray) else a

    def __repr__(self):
        return f"{type(self).__name__}(name={self.name!r}, action={self._action!r})"


class ConstantPolicy(Policy):
    """Fixed set-point ``speed_rpm`` [rpm], ``load_nm`` [N m]."""

    name = "constant"

    def __init__(
        self, env, speed_rpm: float = 3000.0, load_nm: float = 110.0, name: str | None = None
    ):
        self.speed_rpm = float(speed_rpm)
        self.load_nm = float(load_nm)
        super().__init__(setpoint_to_action(env, speed_rpm, load_nm), name)


class RandomPolicy(Policy):
    """Uniform actions in the env's action space, drawn from ``rng`` (reproducible)."""

    name = "random"

    def __init__(self, env, rng: np.random.Generator | None = None, seed: int | None = None):
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        if rng is None:
            if seed is None:
                raise ValueError("the random policy needs rng (numpy Generator) or seed")
            check_range("seed", seed, 0, 2**63 - 1)
            rng = np.random.default_rng(int(seed))
        self.rng = rng
        u, _ = _physics(env)
        self._discrete = getattr(u, "action_type", "continuous") == "discrete"
        sp = u.action_space
        self._n = int(sp.n) if self._discrete else None
        self._shape = None if self._discrete else sp.shape

    def __call__(self, obs, info=None):
        if self._discrete:
            return int(self.rng.integers(self._n))
        return self.rng.uniform(-1.0, 1.0, self._shape).astype(np.float32)

    def __repr__(self):
        return f"RandomPolicy(rng={self.rng!r})"


class ThresholdPolicy:
    """Harsh until ``obs[knock_ratio] > threshold``, then gentle (condition-based).

    Parameters
    ----------
    env : gymnasium.Env
        A ``bigend/BearingWear`` env with ``obs_mode="features"`` or ``"features+ae"``
        (the knock indicator is read from the observation, never from ground truth).
    threshold : float
        Knock-ratio alarm level [-], in (0, 1e6].
    latch : bool
        Stay gentle for the rest of the episode once the alarm fired (default).
    """

    name = "threshold"

    def __init__(self, env, threshold: float = DEFAULT_KNOCK_THRESHOLD, latch: bool = True):
        u, _ = _physics(env)
        if knock_index(u) is None:
            from envs.bearing_wear import FEATURE_OBS_MODES

            raise ValueError(
                f"the threshold policy reads knock_ratio from the observation: it needs "
                f"obs_mode in {FEATURE_OBS_MODES}, got obs_mode={u.obs_mode!r}"
            )
        self.threshold = check_range("threshold", threshold, 0.0, 1e6, lo_open=True)
        self.latch = bool(latch)
        self._harsh = _extreme(env, high=True)
        self._gentle = _extreme(env, high=False)
        self.alarmed = False
        #: operating hours at which the alarm first fired (None until it does)
        self.alarm_hours = None

    def reset(self) -> None:
        self.alarmed = False
        self.alarm_hours = None

    def __call__(self, obs, info=None):
        obs = np.asarray(obs)
        if obs.ndim != 1 or obs.shape[0] not in (len(FEATURE_NAMES), len(FEATURE_NAMES) + 1):
            raise ValueError(
                f"threshold policy expects a features observation of shape "
                f"({len(FEATURE_NAMES)},) or ({len(FEATURE_NAMES) + 1},) (features+ae), "
                f"got {obs.shape}"
            )
        over = float(obs[KNOCK_INDEX]) > self.threshold
        if over and not self.alarmed:
            self.alarm_hours = None if info is None else info.get("operating_hours")
        self.alarmed = over or (self.latch and self.alarmed)
        a = self._gentle if self.alarmed else self._harsh
        return a.copy() if isinstance(a, np.ndarray) else a

    def __repr__(self):
        return f"ThresholdPolicy(threshold={self.threshold!r}, latch={self.latch!r})"


class DutyCyclePolicy:
    """A daily duty cycle: the set-point of the hour of the day, repeated every day.

    At an observation taken at ``operating_hours`` t [h] the policy commands the
    set-point of the schedule segment that contains the hour of the day
    ``(t + phase_h) mod period_h``, where ``period_h`` is the sum of the segment
    lengths (24 h by default) and ``phase_h`` the unit's start phase [h]: drawn
    uniformly in ``[0, period_h)`` from ``rng`` when one is given (units start their
    life at different times of day), else the ``phase_h`` argument. The set-point
    then holds for the step that follows. ``t`` is read from ``info["operating_hours"]``
    when the caller passes ``info``, else counted from the reset in steps of the env's
    ``hours_per_step``.

    Parameters
    ----------
    env : gymnasium.Env
        A ``bigend/BearingWear`` env (wrappers are looked through); the set-points must
        lie in its ``speed_range_rpm`` / ``load_range_nm``.
    schedule : sequence of (float, float, float)
        ``(hours, speed_rpm, load_nm)`` segments [h, rpm, N m]; each length in
        (0, 1e4] h. Default :data:`DEFAULT_DUTY_SCHEDULE`.
    rng : numpy.random.Generator, optional
        Draws the start phase (one uniform draw at construction).
    phase_h : float
        Start phase when no ``rng`` is given [h], in [0, period).
    """

    name = "duty"

    def __init__(self, env, schedule=DEFAULT_DUTY_SCHEDULE, rng=None, phase_h: float = 0.0):
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        _, ph = _physics(env)
        segs = [tuple(float(v) for v in seg) for seg in schedule]
        if not segs or any(len(seg) != 3 for seg in segs):
            raise ValueError(
                f"schedule must be a non-empty sequence of (hours, speed_rpm, load_nm), "
                f"got {schedule!r}"
            )
        for i, (h, _, _) in enumerate(segs):
            check_range(f"schedule[{i}] hours", h, 0.0, 1e4, lo_open=True, unit="h")
        self.schedule = tuple(segs)
        self.period_h = float(sum(h for h, _, _ in segs))
        self._ends = np.cumsum([h for h, _, _ in segs])
        self._actions = [setpoint_to_action(env, s, l) for _, s, l in segs]
        self._dt = float(ph.hours_per_step)
        if rng is not None:
            self.phase_h = float(rng.uniform(0.0, self.period_h))
        else:
            self.phase_h = check_range(
                "phase_h", phase_h, 0.0, self.period_h, hi_open=True, unit="h"
            )
        self._t = 0.0

    def reset(self) -> None:
        """Restart the hour count at 0 (the phase stays: it belongs to the unit)."""
        self._t = 0.0

    def segment(self, hours: float) -> int:
        """Index of the schedule segment in force at ``hours`` of operation [h]."""
        tod = (float(hours) + self.phase_h) % self.period_h
        return int(min(np.searchsorted(self._ends, tod, side="right"), len(self._ends) - 1))

    def __call__(self, obs, info=None):
        t = self._t
        if info is not None and "operating_hours" in info:
            t = float(info["operating_hours"])
        self._t = t + self._dt
        a = self._actions[self.segment(t)]
        return a.copy() if isinstance(a, np.ndarray) else a

    def __repr__(self):
        return f"DutyCyclePolicy(period_h={self.period_h!r}, phase_h={self.phase_h!r})"


def _extreme(env, *, high: bool):
    _, ph = _physics(env)
    i = 1 if high else 0
    return setpoint_to_action(env, ph.speed_range_rpm[i], ph.load_range_nm[i])


def make_policy(name: str, env, **kw):
    """Build the baseline policy ``name`` for ``env``.

    Parameters
    ----------
    name : str
        One of :data:`POLICIES`.
    env : gymnasium.Env
        The env the policy will act in (wrappers are looked through).
    **kw
        ``constant``: ``speed_rpm`` [rpm], ``load_nm`` [N m] (within the env's ranges);
        ``random``: ``rng`` (numpy Generator) or ``seed``; ``threshold``: ``threshold``
        [-], ``latch``; ``duty``: ``schedule``, ``rng`` or ``phase_h``. ``gentle`` and
        ``harsh`` take none.

    Returns
    -------
    callable
        ``policy(obs, info) -> action`` with a ``reset()`` method.
    """
    allowed = {
        "constant": {"speed_rpm", "load_nm"},
        "random": {"rng", "seed"},
        "gentle": set(),
        "harsh": set(),
        "threshold": {"threshold", "latch"},
        "duty": {"schedule", "rng", "phase_h"},
    }
    if name not in allowed:
        raise ValueError(f"policy={name!r} is not allowed; choose one of {list(POLICIES)}")
    bad = set(kw) - allowed[name]
    if bad:
        ok = sorted(allowed[name]) or "none"
        raise TypeError(f"policy {name!r} got unexpected argument(s) {sorted(bad)}; allowed: {ok}")
    if name == "constant":
        return ConstantPolicy(env, **kw)
    if name == "random":
        return RandomPolicy(env, **kw)
    if name == "gentle":
        return Policy(_extreme(env, high=False), name="gentle")
    if name == "harsh":
        return Policy(_extreme(env, high=True), name="harsh")
    if name == "duty":
        return DutyCyclePolicy(env, **kw)
    return ThresholdPolicy(env, **kw)


# ---------------------------------------------------------------------- set-point grid
def setpoint_grid_actions(n_speed: int = 5, n_load: int = 5) -> np.ndarray:
    """Normalised actions of an evenly spaced speed x load grid, speed-major.

    Row ``i_speed * n_load + i_load`` is ``(linspace(-1, 1, n_speed)[i_speed],
    linspace(-1, 1, n_load)[i_load])`` (one point per axis takes the middle, 0): the
    same set-points, in the same order, as the protocol's
    ``agents.evaluation.baselines.SetpointGrid(n_speed, n_load).points``, so the 5 x 5
    grid holds the best constant set-point that the baselines select from it.

    Parameters
    ----------
    n_speed, n_load : int
        Points per axis, 1-101.

    Returns
    -------
    numpy.ndarray
        ``(n_speed * n_load, 2)`` float32 actions in ``[-1, 1]``.
    """
    n_speed = int(check_range("n_speed", n_speed, 1, 101))
    n_load = int(check_range("n_load", n_load, 1, 101))

    def axis(n):
        return np.zeros(1) if n == 1 else np.linspace(-1.0, 1.0, n)

    s, ld = axis(n_speed), axis(n_load)
    return np.array([[a, b] for a in s for b in ld], dtype=np.float32)


class SetpointGridActions(gym.ActionWrapper):
    """Discrete set-points over a continuous-action env: ``Discrete(n_speed * n_load)``.

    Action ``k`` is row ``k`` of :func:`setpoint_grid_actions` (``n_speed`` x
    ``n_load`` evenly spaced set-points over the env's speed and load ranges,
    speed-major), handed to the wrapped env as its normalised continuous action. The
    default 5 x 5 grid contains the protocol's best constant set-point, so "match the
    best constant" is a policy the agent can represent exactly (the env's own
    ``action_type="discrete"`` 3 x 3 grid does not hold 1875 rpm). Usable as
    rl-zoo3's ``env_wrapper: agents.policies.SetpointGridActions``.

    Parameters
    ----------
    env : gymnasium.Env
        A bigend env with ``action_type="continuous"``.
    n_speed, n_load : int
        Points per axis, 1-101.
    """

    def __init__(self, env, n_speed: int = 5, n_load: int = 5):
        super().__init__(env)
        _require_continuous(env, "SetpointGridActions")
        self.table = setpoint_grid_actions(n_speed, n_load)
        self.n_speed, self.n_load = int(n_speed), int(n_load)
        self.action_space = spaces.Discrete(len(self.table))

    def action(self, action):
        k = np.asarray(action).reshape(-1)
        if (
            k.size != 1
            or not np.issubdtype(k.dtype, np.integer)
            and not (np.issubdtype(k.dtype, np.floating) and float(k[0]).is_integer())
        ):
            raise ValueError(f"action={action!r} must be one integer index")
        k = int(k[0])
        if not 0 <= k < len(self.table):
            raise ValueError(f"action={k} is outside the allowed range [0, {len(self.table)})")
        return self.table[k].copy()


# ---------------------------------------------------------------------- residual actions
def residual_actions(action, base, scale) -> np.ndarray:
    """``clip(base + scale * action, -1, 1)``: the env action of a residual policy's output.

    Parameters
    ----------
    action : array_like
        ``(..., 2)`` policy outputs in ``[-1, 1]`` (SB3 clips them into the box).
    base : array_like
        ``(2,)`` normalised base set-point.
    scale : float
        Reach of the residual in normalised units.
    """
    a = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
    return np.clip(np.asarray(base, np.float32) + np.float32(scale) * a, -1.0, 1.0).astype(
        np.float32
    )


#: Default base set-point of the residual agents [rpm], [N m] and the residual's reach
#: [normalised units]: the best constant of the 5 x 5 grid on the training units (reset
#: seeds 10000-10099, ``experiments/results/rl/tuning_best_constant.csv``).
RESIDUAL_BASE = (1875.0, 80.0)
RESIDUAL_SCALE = 0.5


def residual_base(env, speed_rpm=RESIDUAL_BASE[0], load_nm=RESIDUAL_BASE[1],
                  scale=RESIDUAL_SCALE):  # fmt: skip
    """``(base, scale)`` of a residual map in ``env``: the normalised base action of the
    set-point (refused outside the env's ranges) and the reach, checked in (0, 2]."""
    base = np.asarray(setpoint_to_action(env, speed_rpm, load_nm), dtype=np.float32)
    return base, float(check_range("scale", scale, 0.0, 2.0, lo_open=True))


class ResidualSetpointActions(gym.ActionWrapper):
    """Residual set-points around a base set-point: env action = ``clip(base + scale a)``.

    Residual policy learning (Silver et al. 2018, "Residual policy learning",
    arXiv:1812.06298; Johannink et al. 2019, ICRA): the agent learns a correction to a
    fixed controller instead of a policy from scratch. Here the base is the protocol's
    best constant set-point (tuned on the training units), so a freshly initialised
    Gaussian policy (mean output 0) starts at the best constant schedule and its
    deterministic evaluation equals it before any learning; the agent has to find
    corrections that pay. ``scale`` bounds how far it may move (in normalised units: 1
    is half the speed or load range). Usable as rl-zoo3's ``env_wrapper``.

    Parameters
    ----------
    env : gymnasium.Env
        A bigend env with ``action_type="continuous"``.
    speed_rpm, load_nm : float
        Base set-point [rpm], [N m], inside the env's ranges (default 1875 rpm / 80 N m,
        the best constant of the 5 x 5 grid on the training units, reset seeds
        10000-10099: ``experiments/results/rl/tuning_best_constant.csv``).
    scale : float
        Reach of the residual, in (0, 2] normalised units (default 0.5).
    """

    def __init__(
        self, env, speed_rpm: float = RESIDUAL_BASE[0], load_nm: float = RESIDUAL_BASE[1],
        scale: float = RESIDUAL_SCALE,
    ):  # fmt: skip
        super().__init__(env)
        _require_continuous(env, "ResidualSetpointActions")
        self.base, self.scale = residual_base(env, speed_rpm, load_nm, scale)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

    def action(self, action):
        return residual_actions(action, self.base, self.scale)


class ServiceHoursObservation(gym.Wrapper):
    """Append the service hours so far, as a fraction of the mission, to the observation.

    Episodes end at a time limit (v1: 1000 steps of 25 h, a 25,000 h mission), so the
    value of a state depends on the time left: without it the problem is not Markov in
    the observation (Pardo et al. 2018, "Time limits in reinforcement learning", ICML:
    time-aware agents). The appended entry is ``info["operating_hours"] / horizon_h``
    [-], in ``[0, 2]`` (clipped there), the env's own clock, not ground truth of the
    bearing. Usable as rl-zoo3's ``env_wrapper``.

    Parameters
    ----------
    env : gymnasium.Env
        A bigend env (features or state observation, a ``Box``).
    horizon_h : float, optional
        The mission [h]; default ``max_episode_steps x hours_per_step`` of the env
        (25,000 h for v1).
    """

    def __init__(self, env, horizon_h: float | None = None):
        super().__init__(env)
        if horizon_h is None:
            horizon_h = mission_hours(env)
        self.horizon_h = float(check_range("horizon_h", horizon_h, 0.0, 1e7, lo_open=True))
        box = _require_1d_box(env, "ServiceHoursObservation")
        self.observation_space = spaces.Box(
            np.append(box.low, 0.0).astype(box.dtype),
            np.append(box.high, 2.0).astype(box.dtype),
            dtype=box.dtype,
        )

    def _obs(self, obs, info):
        return hours_observation(np.asarray(obs)[None], info, self.horizon_h)[0]

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self._obs(obs, info), info

    def step(self, action):
        obs, reward, term, trunc, info = self.env.step(action)
        return self._obs(obs, info), reward, term, trunc, info


def mission_hours(env) -> float:
    """The mission of ``env`` [h]: its step limit x ``hours_per_step``.

    The limit is the vector env's own ``max_episode_steps`` or, for a single env, its
    spec's (the ``TimeLimit`` that ``gym.make`` adds, including a ``max_episode_steps``
    override); an env without one raises.
    """
    steps = getattr(getattr(env, "unwrapped", env), "max_episode_steps", None)
    if steps is None:
        spec = getattr(env, "spec", None)
        steps = getattr(spec, "max_episode_steps", None)
    if steps is None:
        raise ValueError(f"env {env!r} has no max_episode_steps: pass horizon_h")
    _, ph = _physics(env)
    return float(steps) * float(ph.hours_per_step)


def hours_observation(obs, info, horizon_h: float) -> np.ndarray:
    """``obs`` ``(n, d)`` with ``info["operating_hours"] / horizon_h`` appended, clipped
    to ``[0, 2]`` (:class:`ServiceHoursObservation` on a batch)."""
    obs = np.asarray(obs)
    hours = np.asarray(info["operating_hours"], dtype=np.float64).reshape(-1)
    if hours.shape[0] != obs.shape[0]:
        hours = np.broadcast_to(hours, (obs.shape[0],))
    frac = np.clip(hours / float(horizon_h), 0.0, 2.0).astype(obs.dtype)
    return np.concatenate([obs, frac[:, None]], axis=1)


# ---------------------------------------------------------------------- probe, then commit
#: Steps at the probe set-point of :class:`ProbeThenCommit` (the AE rule's, 100 h at v1's
#: 25 h steps: ``agents.evaluation.baselines.AEBinnedSetpoint``).
PROBE_STEPS = 4


class ProbeThenCommit(gym.Wrapper):
    """One decision per episode: probe, then commit to a set-point for the rest of life.

    :meth:`reset` resets the env and runs ``probe_steps`` steps at the probe set-point;
    its observation is the mean of the observations after those steps (the one after
    reset, taken at the env's mid set-point, is not counted), the same reading as the
    AE rule (:class:`agents.evaluation.baselines.AEBinnedSetpoint`) takes. :meth:`step`
    holds its action until the episode ends (failure or time limit) and returns the
    episode's whole return (the probe's rewards included), ``terminated=True`` always
    (the decision's episode is over either way: nothing is left to bootstrap),
    ``info["energy_kwh"]`` the whole episode's energy, and the last step's ``info``
    otherwise (the Monitor's ``episode``, ``failure``, ``operating_hours``).

    The wrapped problem is a contextual bandit (one context, one action, one reward per
    unit): the structure of the tuned AE rule, with the map from the probe reading to
    the set-point learned by the agent instead of binned and tabulated. Options over
    whole sub-trajectories are the usual way to give a learner such temporal structure
    (Sutton, Precup and Singh 1999, "Between MDPs and semi-MDPs", Artif. Intell. 112).
    A unit that fails during the probe returns its probe rewards at its one step.
    Usable as rl-zoo3's ``env_wrapper`` (first in the list: innermost); evaluation maps
    it onto a batch with :class:`BatchPipeline`.

    Parameters
    ----------
    env : gymnasium.Env
        A bigend env, ``action_type="continuous"``, a 1-D Box observation.
    speed_rpm, load_nm : float
        Probe set-point [rpm], [N m] (default the best constant, 1875 rpm / 80 N m).
    probe_steps : int
        Steps at the probe, in [1, 1000] (default :data:`PROBE_STEPS`).
    ae_bias_db, ae_noise_db : float
        A training-time error model of the probe's AE reading (``obs_mode="features+ae"``
        only; default 0, 0: none): each unit's mean reading (the observation's last
        column) is offset by a draw of ``Normal(ae_bias_db, ae_noise_db)`` [dB], in
        [-20, 20] dB and [0, 20] dB. The draw comes from
        ``numpy.random.default_rng([seed, PROBE_NOISE_KEY])`` for the ``seed`` of the
        unit's ``reset`` (:func:`probe_error_rng`), so the batched training env
        (:class:`agents.commit.CommitVecEnv`) gives the same reading; a reset without a
        seed continues the last seeded generator (the first reset must be seeded).
        Evaluation (:class:`BatchPipeline`) reads the clean mean: the error is a
        training perturbation (domain randomisation of the sensor between the
        surrogate and the full simulator; Tobin et al. 2017, "Domain randomization for
        transferring deep neural networks from simulation to the real world", IROS).
    failure_price_kwh : float
        A training-time price of a failure [kWh], in [0, 1e7] (default 0: none): the
        decision's reward is the episode's return less this much if the unit's life
        ended in a failure (``terminated``), on top of the env's own
        ``failure_penalty_kwh``. A risk-averse objective for a policy that will meet a
        model it was not trained on (the full simulator): it moves the commit map
        towards set-points that fail less often. ``info["energy_kwh"]`` is unchanged,
        and evaluation (:class:`BatchPipeline`) scores the env's own return.
    ae_bins_db : sequence of float, optional
        Bin edges of the AE reading [dB] (``obs_mode="features+ae"`` only; 1 to 20
        edges, each in [-200, 200] dB, increasing; default None: the whole mean observation). Where
        given, the decision's observation is the one-hot of the bin the mean AE reading
        falls in (:func:`ae_bin`, ``len(edges) + 1`` bins) and nothing else: the AE
        rule's information (:class:`agents.evaluation.baselines.AEBinnedSetpoint`), with
        the set-point of each bin learned instead of tabulated. A reading that moves
        between fidelities changes the decision only where it crosses an edge. Applied
        at training and at evaluation alike (after the training-time reading error).
    """

    def __init__(
        self, env, speed_rpm: float = RESIDUAL_BASE[0], load_nm: float = RESIDUAL_BASE[1],
        probe_steps: int = PROBE_STEPS, ae_bias_db: float = 0.0, ae_noise_db: float = 0.0,
        failure_price_kwh: float = 0.0, ae_bins_db=None,
    ):  # fmt: skip
        super().__init__(env)
        _require_continuous(env, "ProbeThenCommit")
        _require_1d_box(env, "ProbeThenCommit")
        self.probe_action, self.probe_steps = probe_spec(env, speed_rpm, load_nm, probe_steps)
        self.reading_error = probe_error_spec(env, ae_bias_db, ae_noise_db)
        self.failure_price = failure_price_spec(failure_price_kwh)
        self.ae_bins = ae_bins_spec(env, ae_bins_db)
        if self.ae_bins is not None:
            self.observation_space = commit_observation_space(self.ae_bins)
        self._error_rng = None
        self._obs = None
        self._end = None
        self._failed = False

    def reset(self, **kwargs):
        if self.reading_error is not None:
            seed = kwargs.get("seed")
            if seed is not None:
                self._error_rng = probe_error_rng(seed)
            elif self._error_rng is None:
                raise ValueError(
                    "ProbeThenCommit with a reading error (ae_bias_db, ae_noise_db) needs "
                    "its first reset seeded: reset(seed=...)"
                )
        obs, info = self.env.reset(**kwargs)
        self._reward, self._energy, self._end, self._failed = 0.0, 0.0, None, False
        acc = np.zeros(obs.shape, dtype=np.float64)
        n = 0
        for _ in range(self.probe_steps):
            obs, r, term, trunc, info = self.env.step(self.probe_action)
            self._reward += float(r)
            self._energy += float(info.get("energy_kwh", 0.0))
            acc += obs
            n += 1
            if term or trunc:
                self._end, self._failed = info, bool(term)
                break
        mean = acc / max(n, 1)
        if self.reading_error is not None:
            mean = add_reading_error(mean[None], [self._error_rng], self.reading_error)[0]
        self._obs = commit_observation(mean[None], self.ae_bins, self.observation_space.dtype)[0]
        return self._obs.copy(), info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("ProbeThenCommit.step before reset")
        info = self._end
        while info is None:
            _, r, term, trunc, step_info = self.env.step(action)
            self._reward += float(r)
            self._energy += float(step_info.get("energy_kwh", 0.0))
            if term or trunc:
                info, self._failed = step_info, bool(term)
        info = dict(info)
        info["energy_kwh"] = self._energy
        obs, self._obs = self._obs, None
        return obs, priced_return(self._reward, self._failed, self.failure_price), True, False, info


def probe_spec(env, speed_rpm=RESIDUAL_BASE[0], load_nm=RESIDUAL_BASE[1],
               probe_steps=PROBE_STEPS):  # fmt: skip
    """``(probe action, probe_steps)`` of a probe in ``env``: the normalised action of the
    set-point (refused outside the env's ranges, float32) and the steps, in [1, 1000]."""
    from simulator._validation import check_int

    a = np.asarray(setpoint_to_action(env, speed_rpm, load_nm), dtype=np.float32)
    return a, check_int("probe_steps", probe_steps, 1, 1000)


#: Second word of the seed of a unit's probe-reading error generator
#: (:func:`probe_error_rng`): ``default_rng([unit_seed, PROBE_NOISE_KEY])`` is apart from
#: the env's own generator of the unit (seeded by ``unit_seed`` alone).
PROBE_NOISE_KEY = 0x41455F44  # "AE_D"


def probe_error_spec(env, ae_bias_db=0.0, ae_noise_db=0.0):
    """``(bias, sd)`` [dB] of a probe-reading error model in ``env`` (validated; refused
    unless ``env`` has the AE column, ``obs_mode="features+ae"``), None if both 0."""
    b = check_range("ae_bias_db", ae_bias_db, -20.0, 20.0, unit="dB")
    sd = check_range("ae_noise_db", ae_noise_db, 0.0, 20.0, unit="dB")
    if b == 0.0 and sd == 0.0:
        return None
    _require_ae_column(env, "ProbeThenCommit(ae_bias_db, ae_noise_db) offsets")
    return b, sd


def _require_ae_column(env, what: str) -> None:
    """Refuse an ``env`` without the AE column (``obs_mode="features+ae"``) for an option
    of the probe that reads it; ``what`` names the option and what it does to the column."""
    mode = getattr(env.unwrapped, "obs_mode", None)
    if mode != "features+ae":
        raise ValueError(f'{what} the AE column: needs obs_mode="features+ae", got {mode!r}')


def failure_price_spec(failure_price_kwh=0.0) -> float:
    """A commit run's training-time price of a failure [kWh], validated: [0, 1e7]."""
    return float(check_range("failure_price_kwh", failure_price_kwh, 0.0, 1e7, unit="kWh"))


def ae_bin(edges, levels) -> np.ndarray:
    """The bin of each AE reading: ``searchsorted(edges, levels, side="right")`` (a
    reading equal to an edge goes to the upper bin; ``len(edges) + 1`` bins)."""
    return np.searchsorted(np.asarray(edges, dtype=np.float64), levels, side="right")


def ae_bins_spec(env, ae_bins_db=None):
    """The AE bin edges of a commit run [dB], validated (1 to 20 edges, each in
    [-200, 200] dB, increasing; refused unless ``env`` has the AE column), as a float64
    array; None if not given."""
    from simulator._validation import ValidationError

    if ae_bins_db is None:
        return None
    if isinstance(ae_bins_db, (str, bytes)) or not hasattr(ae_bins_db, "__len__"):
        raise ValidationError(f"ae_bins_db={ae_bins_db!r} must be a sequence of 1 to 20 edges [dB]")
    if not 1 <= len(ae_bins_db) <= 20:
        raise ValidationError(f"ae_bins_db has {len(ae_bins_db)} edges; allowed 1 to 20")
    edges = np.array(
        [check_range(f"ae_bins_db[{i}]", e, -200.0, 200.0, unit="dB")
         for i, e in enumerate(ae_bins_db)],
        dtype=np.float64,
    )  # fmt: skip
    if np.any(np.diff(edges) <= 0):
        raise ValidationError(f"ae_bins_db={list(edges)} must be increasing [dB]")
    _require_ae_column(env, "ProbeThenCommit(ae_bins_db) bins")
    return edges


def commit_observation_space(edges) -> spaces.Box:
    """The decision's observation space of a binned commit run: a one-hot of
    ``len(edges) + 1`` bins."""
    return spaces.Box(0.0, 1.0, (len(edges) + 1,), dtype=np.float32)


def commit_observation(mean, edges, dtype=np.float32) -> np.ndarray:
    """The decision's observations of a commit run from ``(n, d)`` float64 probe means:
    the means as ``dtype`` (:func:`probe_mean`), or, with AE bin ``edges``, the one-hot
    of each row's AE bin (the last column; float32). One function for the wrapper, the
    batched training env and evaluation."""
    mean = np.asarray(mean, dtype=np.float64)
    if edges is None:
        return probe_mean(mean, 1, dtype)
    k = ae_bin(edges, mean[:, -1])
    out = np.zeros((mean.shape[0], len(edges) + 1), dtype=np.float32)
    out[np.arange(mean.shape[0]), k] = 1.0
    return out


def priced_return(ret, failed, price):
    """The training reward of a commit decision: the return ``ret`` [kWh] less ``price``
    where the life ``failed``; one function for the wrapper and the batched training env
    (arrays or scalars)."""
    return ret - price * failed if price else ret


def probe_error_rng(unit_seed) -> np.random.Generator:
    """The generator of a unit's probe-reading error, keyed on its reset seed."""
    return np.random.default_rng([int(unit_seed), PROBE_NOISE_KEY])


def add_reading_error(mean, rngs, error) -> np.ndarray:
    """``mean`` (``(n, d)`` float64 probe means) with the last (AE) column of row ``i``
    offset by one ``Normal(*error)`` draw of ``rngs[i]``: one function for the wrapper
    and the batched training env (bit-identical readings)."""
    out = np.array(mean, dtype=np.float64, copy=True)
    bias, sd = error
    out[:, -1] += np.array([bias + sd * g.standard_normal() for g in rngs], dtype=np.float64)
    return out


def probe_mean(total, n, dtype) -> np.ndarray:
    """The probe observation: ``total / n`` (float64 sums of the readings) as ``dtype``;
    one function for the wrapper and the batch (bit-identical means)."""
    return (np.asarray(total, dtype=np.float64) / max(int(n), 1)).astype(dtype)


class ProbeCommitBatch:
    """Probe, then commit, on a batch of units: :class:`ProbeThenCommit`'s timing.

    Each unit takes the ``probe`` action ``probe_steps`` times; the observations after
    those actions (not the one after reset) are summed in float64, and at the unit's
    next action ``decide(index, mean)`` (the units' rows in the batch and their mean
    observations, float64) gives the actions they hold from then on.

    Parameters
    ----------
    probe : array_like
        ``(2,)`` normalised probe action.
    probe_steps : int
        Actions at the probe, >= 1.
    decide : callable
        ``decide(index, mean) -> (len(index), 2)`` env actions.
    """

    def __init__(self, probe, probe_steps: int, decide):
        self.probe = np.asarray(probe, dtype=np.float32)
        self.probe_steps = int(probe_steps)
        self.decide = decide
        #: each unit's mean probe observation (NaN until its probe ends)
        self.mean = None

    def start(self, n: int) -> None:
        self._k = np.zeros(int(n), dtype=np.int64)  # actions taken
        self._sum = None
        self._held = np.tile(self.probe, (int(n), 1))
        self.mean = None

    @property
    def held(self) -> np.ndarray:
        """``(n, 2)`` each unit's current action (the probe until it commits)."""
        return self._held.copy()

    def act(self, obs) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float64)
        if self._sum is None:
            self._sum = np.zeros(x.shape)
            self.mean = np.full(x.shape, np.nan)
        probing = (self._k >= 1) & (self._k <= self.probe_steps)
        self._sum[probing] += x[probing]
        due = self._k == self.probe_steps
        if due.any():
            idx = np.flatnonzero(due)
            self.mean[idx] = self._sum[idx] / self.probe_steps
            self._held[idx] = self.decide(idx, self.mean[idx])
        self._k += 1
        return self._held.copy()


class BatchPipeline:
    """The observation and action maps of a run's env wrappers, on batches of units.

    Training wraps each env with rl-zoo3's ``env_wrapper`` list; evaluation steps the
    unwrapped (vector) env and must map observations and actions the same way. Built
    from the ``[(path, kwargs), ...]`` list of :func:`agents.train.load_hyperparams`;
    :meth:`bind` reads the env's ranges.
    """

    def __init__(self, wrappers=()):
        self.wrappers = [(str(p), dict(kw or {})) for p, kw in wrappers]
        self.action_table = None
        #: ``(probe action, probe_steps)`` of a :class:`ProbeThenCommit` run (after
        #: :meth:`bind`), else None: the policy probes, then acts once per unit
        self.commit = None
        #: the run's training-time probe-reading error ``(bias, sd)`` [dB] or None; read
        #: by the batched training env only (evaluation reads the clean mean)
        self.reading_error = None
        #: the run's training-time price of a failure [kWh] (0: none); read by the
        #: batched training env only (evaluation scores the env's return)
        self.failure_price = 0.0
        #: the run's AE bin edges [dB] (:func:`ae_bins_spec`) or None: the decision sees
        #: the one-hot of the probe reading's bin (:func:`commit_observation`)
        self.ae_bins = None
        self._obs_maps = []
        self._act_maps = []
        for k, (path, kw) in enumerate(self.wrappers):
            if path == "agents.policies.SetpointGridActions":
                self.action_table = setpoint_grid_actions(**kw)
            elif path == "agents.policies.ProbeThenCommit":
                names = [p for p, _ in self.wrappers]
                if k != 0 or "agents.policies.ServiceHoursObservation" in names:
                    raise ValueError(
                        "agents.policies.ProbeThenCommit must be the first (innermost) "
                        f"env_wrapper, with no observation wrapper; got {names}"
                    )

    def bind(self, env) -> BatchPipeline:
        """Resolve the maps against ``env`` (a bigend env or vector env); returns self."""
        self._obs_maps, self._act_maps = [], []
        for path, kw in self.wrappers:
            if path == "agents.policies.SetpointGridActions":
                table = setpoint_grid_actions(**kw)
                self._act_maps.append(
                    lambda a, t=table: t[np.asarray(a, dtype=np.int64).reshape(-1)]
                )
            elif path == "agents.policies.ResidualSetpointActions":
                base, scale = residual_base(env, **kw)
                self._act_maps.append(lambda a, b=base, s=scale: residual_actions(a, b, s))
            elif path == "agents.policies.ServiceHoursObservation":
                h = kw.get("horizon_h")
                if h is None:
                    h = mission_hours(env)
                self._obs_maps.append(lambda o, i, h=float(h): hours_observation(o, i, h))
            elif path == "agents.policies.ProbeThenCommit":
                kw = dict(kw)
                err = {k: kw.pop(k) for k in ("ae_bias_db", "ae_noise_db") if k in kw}
                self.failure_price = failure_price_spec(kw.pop("failure_price_kwh", 0.0))
                self.ae_bins = ae_bins_spec(env, kw.pop("ae_bins_db", None))
                self.commit = probe_spec(env, **kw)
                self.reading_error = probe_error_spec(env, **err)
            else:
                raise ValueError(f"env_wrapper {path!r} has no batch map")
        return self

    @property
    def empty(self) -> bool:
        return not self.wrappers

    def observation(self, obs, info):
        """The wrapped observation of a batch (wrappers in order)."""
        for f in self._obs_maps:
            if info is None:
                raise ValueError("this run's observation wrapper needs the env's info")
            obs = f(obs, info)
        return obs

    def action(self, action):
        """The env action of the model's batch of actions (outermost wrapper first)."""
        for f in reversed(self._act_maps):
            action = f(action)
        return action
