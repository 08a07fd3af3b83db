"""``bigend/BearingWear-v0``: schedule engine speed and load against big-end bearing wear."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from simulator.vibration.features import FEATURE_NAMES, FEATURE_UNITS

from .backend import (
    EnvPhysics,
    Response,
    UnitParams,
    full_response,
    sample_unit,
)

__all__ = ["BearingWearEnv", "feature_bounds", "STATE_NAMES", "DISCRETE_ACTIONS"]

# the observation and action conventions are v1's, unchanged since v0
from ..bearing_wear import DISCRETE_ACTIONS, STATE_NAMES, feature_bounds  # noqa: E402


class BearingWearEnv(gym.Env):
    """Run an engine to extend the life of its worn big-end bearing.

    ## Description

    A four-cylinder 2.0 l petrol engine (the seed paper's Toyota 3S-FE) runs on a
    dynamometer. The big-end bearing of cylinder 2 has a clearance that grows by
    Archard wear under mixed lubrication (Greenwood-Tripp asperity contact): harsh
    operation (high speed and load) thins the oil film and wears the bearing fast,
    gentle operation delivers less energy. The agent sees only envelope features of
    the engine-block vibration (the bearing knocks once per cycle as the clearance
    grows) and the measured speed and load; the clearance is hidden. Each step is one
    operating interval: the simulator computes the periodic engine-bearing response at
    the current clearance, the wear law advances the clearance, and a fresh
    accelerometer window is synthesised. The physics is in ``docs/physics.md``.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: normalised set-points, mapped linearly to

    | index | set-point | range |
    |---|---|---|
    | 0 | engine speed | ``speed_range_rpm``, default 1500-3000 rpm |
    | 1 | brake torque (load) | ``load_range_nm``, default 50-110 N m |

    With ``action_type="discrete"``: ``Discrete(9)``, the 3 x 3 grid of
    :data:`DISCRETE_ACTIONS` (low/mid/high speed x low/mid/high load).

    ## Observation Space

    ``obs_mode="features"`` (default): ``Box(float32)`` of the 28 envelope features of
    :data:`simulator.vibration.features.FEATURE_NAMES`, with finite bounds (values clipped):

    | index | name | unit |
    |---|---|---|
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        obs_mode: str = "features",
        fidelity: str = "surrogate",
        action_type: str = "continuous",
        physics: EnvPhysics | Mapping | None = None,
        surrogate_grid: str = "default",
        surrogate_workers: int | None = None,
        structure: str = "sampled",
        record_signal: bool = False,
    ):
        if not isinstance(record_signal, bool):
            raise TypeError(f"record_signal must be a bool, got {record_signal!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r}; allowed: {self.metadata['render_modes']}"
            )
        if obs_mode not in ("features", "state", "signal"):
            raise ValueError(f"obs_mode={obs_mode!r}; allowed: 'features', 'state', 'signal'")
        if fidelity not in ("full", "surrogate"):
            raise ValueError(f"fidelity={fidelity!r}; allowed: 'full', 'surrogate'")
        if structure not in ("sampled", "nominal"):
            raise ValueError(f"structure={structure!r}; allowed: 'sampled', 'nominal'")
        if action_type not in ("continuous", "discrete"):
            raise ValueError(f"action_type={action_type!r}; allowed: 'continuous', 'discrete'")
        from ..surrogate import GRIDS

        if surrogate_grid not in GRIDS:
            raise ValueError(f"surrogate_grid={surrogate_grid!r}; allowed: {sorted(GRIDS)}")
        if physics is None:
            physics = EnvPhysics()
        elif isinstance(physics, Mapping):
            physics = EnvPhysics(**dict(physics))
        elif not isinstance(physics, EnvPhysics):
            raise TypeError(f"physics must be an EnvPhysics or a mapping, got {physics!r}")
        self.render_mode = render_mode
        self.obs_mode = obs_mode
        self.fidelity = fidelity
        self.action_type = action_type
        self.physics = physics
        self.surrogate_grid = surrogate_grid
        self.structure_mode = structure
        self._surrogate_workers = surrogate_workers
        self.record_signal = record_signal
        if action_type == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        else:
            self.action_space = spaces.Discrete(len(DISCRETE_ACTIONS))
        if obs_mode == "features":
            lo, hi = feature_bounds()
            self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        elif obs_mode == "state":
            self.observation_space = spaces.Box(0.0, 1e7, (len(STATE_NAMES),), dtype=np.float32)
        else:
            n = physics.signal_samples
            self.observation_space = spaces.Box(-1e6, 1e6, (n,), dtype=np.float32)
        from simulator.params import BearingParams

        bp = BearingParams()
        self._R, self._L = bp.radius, bp.length
        self._area = 2 * math.pi * self._R * self._L
        self._q = np.empty((1, 5))
        self._mult = np.empty(1)
        self._table = None
        self._structure = None
        self._band = None
        self.unit: UnitParams | None = None
        self._history: list = []
        self._last: Response | None = None
        self._closed = False

    # ------------------------------------------------------------------ helpers
    @property
    def table(self):
        """The surrogate response table (built and cached on first use)."""
        if self._table is None:
            from ..surrogate import GRIDS, ResponseTable

            self._table = ResponseTable.load_or_build(
                GRIDS[self.surrogate_grid], self.physics, workers=self._surrogate_workers
            )
        return self._table

    def _geometry(self):
        return self._R, self._L

    def _clearance(self):
        return self.unit.clearance0 + self.wear_volume / self._area

    def _respond(self, speed, load, want_signal=False) -> Response:
        c = self._clearance()
        if self.fidelity == "full":
            r = full_response(
                self.unit,
                c,
                speed,
                load,
                self.np_random,
                self._structure,
                self._band,
                self.physics,
                state=self._state_end,
                want_signal=want_signal,
            )
            self._state_end = r.state_end
            return r
        from ..response import surrogate_response

        table = self.table
        if not hasattr(table, "_packed"):
            table._pack()
        qq = self._q
        qq[0, 0] = speed
        qq[0, 1] = load
        qq[0, 2] = np.log(c)
        qq[0, 3] = self.unit.viscosity
        qq[0, 4] = np.log(self.unit.roughness)
        self._mult[0] = self.unit.wear_multiplier
        q = surrogate_response(table, qq, self._mult, [self.np_random])
        r = Response(
            wear_rate=float(q["wear_rate"][0]),
            hmin=float(q["hmin"][0]),
            hmin_shell_deg=float(q["hmin_shell_deg"][0]),
            eccentricity=float(q["eccentricity"][0]),
            features=q["features"][0],
            se_profile=q["se_profile"][0],
            mean_speed_rpm=speed,
            mean_brake_torque=load,
        )
        if want_signal:
            r.signal = self._surrogate_signal(speed, load, c)
        return r

    def _surrogate_signal(self, speed, load, c):
        from simulator.vibration.monitoring import observe

        rec = self.table.nearest_cycle(speed, load, c, self.unit.viscosity)
        _, sig = observe(
            rec,
            self._structure,
            self.np_random,
            band=self._band,
            n_cycles=self.physics.n_cycles,
            fs=self.physics.fs,
            return_signal=True,
        )
        n = self.physics.signal_samples
        out = np.zeros(n, dtype=np.float32)
        x = np.asarray(sig.x, dtype=np.float32)
        out[: min(n, x.size)] = x[:n]
        return out

    def _obs(self, r: Response, speed, load):
        if self.obs_mode == "features":
            lo, hi = self.observation_space.low, self.observation_space.high
            return np.clip(r.features, lo, hi).astype(np.float32)
        if self.obs_mode == "state":
            v = np.array(
                [
                    self._clearance() * 1e6,
                    self.wear_volume * 1e9,
                    r.hmin * 1e6,
                    r.wear_rate * 1e9 * 3600 * self.physics.wear_acceleration,
                    self.unit.viscosity * 1e3,
                    self.unit.roughness * 1e6,
                    self.unit.wear_multiplier,
                    self.unit.clearance0 * 1e6,
                    speed,
                    load,
                ]
            )
            return np.clip(v, 0.0, 1e7).astype(np.float32)
        return np.clip(r.signal, -1e6, 1e6).astype(np.float32)

    def _info(self, r: Response, speed, load, energy, penalty):
        c = self._clearance()
        climit = self.physics.clearance_limit_ratio * self.unit.clearance0
        rate_h = r.wear_rate * 3600.0 * self.physics.wear_acceleration  # m^3 per env hour
        remaining = max(climit - c, 0.0) * self._area
        rul = remaining / rate_h if rate_h > 0 else float("inf")
        es = 1.0 - (c - self.unit.clearance0) / (climit - self.unit.clearance0)
        return {
            "clearance_um": c * 1e6,
            "wear_volume_mm3": self.wear_volume * 1e9,
            "hmin_um": r.hmin * 1e6,
            "wear_rate_mm3_h": rate_h * 1e9,
            "operating_hours": self.hours,
            "energy_kwh": energy,
            "event_state": float(min(max(es, 0.0), 1.0)),
            "rul_h": float(min(rul, 1e9)),
            "speed_rpm": float(speed),
            "load_nm": float(load),
            "reward_energy": energy,
            "reward_failure": -penalty,
            "failure": self._failure,
            "unit": dict(self._unit_dict),
        }

    def _setpoint(self, action):
        if self.action_type == "discrete":
            a = DISCRETE_ACTIONS[int(action)]
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (2,):
                raise ValueError(f"action must have shape (2,), got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"action contains non-finite values: {a}")
        s, l = self.physics.action_to_setpoint(a)
        return float(s), float(l)

    @property
    def _want_signal(self):
        return self.obs_mode == "signal" or self.record_signal

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a mapping, got {type(options).__name__}")
        self.unit = sample_unit(self.np_random, dict(options) if options else None)
        self._unit_dict = asdict(self.unit)
        from simulator.vibration.structure import Structure

        if self.structure_mode == "nominal":
            self._structure = Structure.nominal()
        else:
            self._structure = Structure.sample(np.random.default_rng(self.unit.structure_seed))
        self.wear_volume = 0.0
        self.hours = float(options.get("operating_hours", 0.0)) if options else 0.0
        self._state_end = None
        self._failure = ""
        self._history = []
        if self.fidelity == "full" and self.structure_mode == "sampled":
            from simulator.vibration.monitoring import select_band

            sel = select_band(self._structure, np.random.default_rng(self.unit.structure_seed))
            self._band = tuple(float(v) for v in sel.band_hz)
        else:
            from ..surrogate import nominal_band

            self._band = nominal_band()
        # first observation: the engine idles in at mid set-point
        speed, load = self._setpoint(np.zeros(2) if self.action_type == "continuous" else 4)
        r = self._respond(speed, load, want_signal=self._want_signal)
        self._last = r
        self._history.append((self.hours, self._clearance() * 1e6, r.wear_rate, speed, load))
        info = self._info(r, speed, load, 0.0, 0.0)
        if self.record_signal:
            info["signal"] = r.signal
        return self._obs(r, speed, load), info

    def step(self, action):
        if self.unit is None:
            raise RuntimeError("call reset() before step()")
        speed, load = self._setpoint(action)
        r = self._respond(speed, load, want_signal=self._want_signal)
        ph = self.physics
        dt = ph.hours_per_step * 3600.0
        self.wear_volume += r.wear_rate * ph.wear_acceleration * dt
        self.hours += ph.hours_per_step
        energy = load * speed * math.pi / 30.0 * ph.hours_per_step / 1000.0  # kWh
        c = self._clearance()
        self._failure = ""
        if c >= ph.clearance_limit_ratio * self.unit.clearance0:
            self._failure = "clearance_limit"
        elif r.hmin < ph.seizure_hmin:
            self._failure = "film_collapse"
        terminated = bool(self._failure)
        penalty = ph.failure_penalty_kwh if terminated else 0.0
        reward = energy - penalty
        self._last = r
        self._history.append((self.hours, c * 1e6, r.wear_rate, speed, load))
        obs = self._obs(r, speed, load)
        info = self._info(r, speed, load, energy, penalty)
        if self.record_signal:
            info["signal"] = r.signal
        return obs, float(reward), terminated, False, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from ..render import render_frame

        return render_frame(self)

    def close(self):
        self._closed = True
        self._table = None


def _obs_table() -> str:
    rows = [f"| {i} | `{n}` | {FEATURE_UNITS[n]} |" for i, n in enumerate(FEATURE_NAMES)]
    return "\n".join(rows)


BearingWearEnv.__doc__ += (
    _obs_table()
    + """

    ``obs_mode="state"``: the ground truth ``Box(0, 1e7, (10,), float32)`` in the order of
    :data:`STATE_NAMES` (clearance [um], wear volume [mm^3], h_min [um], wear rate
    [mm^3/h], viscosity [mPa s], roughness [um], wear multiplier, initial clearance [um],
    speed [rpm], load [N m]). ``obs_mode="signal"``: the first ``signal_samples``
    (default 16384) samples of the raw accelerometer window [m/s^2] at ``fs`` (51.2 kHz).

    ## Rewards

    The energy delivered in the interval, brake power times time:
    ``load * omega * hours_per_step / 1000`` [kWh] (at most 34.6 kWh per 1 h step). At
    failure ``failure_penalty_kwh`` (default 1000 kWh) is subtracted. ``info`` carries
    the terms as ``reward_energy`` and ``reward_failure``.

    ## Starting State

    A new unit is drawn from ``self.np_random``: initial radial clearance U(90, 110) um,
    oil viscosity U(8, 15) mPa s (hot SAE 10W-30 to 15W-40), composite roughness
    U(0.25, 0.45) um, Archard-coefficient multiplier log-U(0.5, 2) on K = 7e-3, and a
    structural transfer function (per-unit modal variation). ``reset(options=...)``
    fixes any of ``clearance_um``, ``viscosity_pas``, ``roughness_um``,
    ``wear_multiplier``, ``structure_seed``, ``operating_hours``; unknown or out-of-range
    options raise ``ValueError``. The first observation is taken at the mid set-point.

    ## Episode End

    Termination: the clearance reaches ``clearance_limit_ratio`` (default 4) times the
    initial clearance (``info["failure"] == "clearance_limit"``), or the minimum film
    falls below ``seizure_hmin`` (0.2 um, ``"film_collapse"``). Truncation: by the
    ``TimeLimit`` wrapper of the registration (``max_episode_steps=1000``).

    ## Time scale

    One step is ``hours_per_step`` (default 1) real operating hours of energy. Wear is
    time-compressed as in accelerated life testing: the wear law's Archard coefficient
    K = 7e-3 (the paper's) is that of severe wear, about 7000 times that of a
    boundary-lubricated bearing alloy in service (K ~ 1e-6), so a 1-hour step stands for
    roughly 7000 service hours of wear; ``wear_acceleration`` (default 1) compresses it
    further. ``info["operating_hours"]`` and ``info["rul_h"]`` count env hours (steps
    times ``hours_per_step``); ``info["wear_rate_mm3_h"]`` is per env hour. Measured over 60
    random units (default surrogate): under a uniform random policy the median unit fails
    after 134 steps (quartiles 23 to beyond the 1000-step limit, 30 % reach it: units
    differ widely in oil, roughness and wear coefficient); held at 3000 rpm / 110 N m the
    median is 21 steps (quartiles 6-127), at the mid set-point half the units reach the
    limit, at 1500 rpm / 50 N m 98 %. Once the clearance passes about 2x the wear runs away
    within a few hours (hundreds of mm^3/h); set ``hours_per_step`` below 1 to resolve it.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | `obs_mode` | `"features"` | `"features"`, `"state"` or `"signal"` |
    | `fidelity` | `"surrogate"` | `"full"` (simulator every step) or `"surrogate"` |
    | `action_type` | `"continuous"` | or `"discrete"` (9 set-points) |
    | `physics` | `EnvPhysics()` | ranges, time scale, limits (a mapping is accepted) |
    | `surrogate_grid` | `"default"` | response-table grid (`"coarse"` for quick tests) |
    | `structure` | `"sampled"` | per-unit structure and band, or `"nominal"` (1) |
    | `record_signal` | `False` | also return the raw window as ``info["signal"]`` |
    | `render_mode` | `None` | `"rgb_array"` |

    (1) With full fidelity; the surrogate's features are always the nominal unit's.

    ## Fidelity

    ``"full"`` runs, every step, the coupled simulation at the unit's clearance (rtol 3e-4,
    dense output, warm-started 180 deg before the cycle from the previous step's state),
    the mixed wear law (:func:`simulator.bearing.wear.mixed_wear_rate`) and a fresh 16-cycle
    vibration window: 100-104 steps/s at a held set-point and about 70 with a new set-point
    every step on two cores. ``"surrogate"`` reads a response table the full simulator
    built (wear rate within 5 % of the full simulator off the nodes, features drawn from
    each node's run-to-run spread): about 30,000 steps/s, and about 300,000 summed over a
    64-env vector env.

    ## Version History

    * v0: initial version.
    """
)
