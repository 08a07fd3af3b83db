"""``bigend/BearingWear-v1``: schedule engine speed and load against big-end bearing wear."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from simulator._validation import check_bool, check_choice, check_int
from simulator.vibration.features import FEATURE_NAMES, FEATURE_UNITS

from .backend import (
    N_FEATURES,
    EnvPhysics,
    Response,
    UnitParams,
    check_actions,
    full_response,
    physics_from,
    reset_hours_stochastic,
    sample_unit,
)
from .batch import FAILURE_NAMES, N_UNIFORMS, UnitBatch
from .degradation import (
    O_C,
    O_DT,
    O_ES,
    O_FACTOR,
    O_FAIL,
    O_HOURS,
    O_LAYER,
    O_NEXT,
    O_RATE,
    O_RATE_MIX,
    O_RUL,
    O_SCAR,
    O_X,
    S_C,
    S_HOURS,
    U_C0,
    U_STOCH,
)
from .response import N_DRAWS, surrogate_response
from .sensors import AE_BOUNDS_DB, AESensor, ae_sensor_from

__all__ = [
    "BearingWearEnv",
    "feature_bounds",
    "STATE_NAMES",
    "DISCRETE_ACTIONS",
    "OBS_MODES",
    "FEATURE_OBS_MODES",
]

#: The observation modes of the single env.
OBS_MODES = ("features", "features+ae", "state", "signal")
#: The modes whose observation begins with the 28 envelope features (in their order).
FEATURE_OBS_MODES = ("features", "features+ae")

try:  # the ufunc that np.clip calls, without np.clip's Python wrapper (numpy >= 2)
    from numpy._core.umath import clip as _clip
except ImportError:  # pragma: no cover - older layouts
    _clip = np.clip

#: Names of the ``state`` observation (ground truth, for oracles and debugging).
STATE_NAMES = (
    "clearance_um",
    "wear_volume_mm3",
    "hmin_um",
    "wear_rate_mm3_h",
    "viscosity_mpas",
    "roughness_um",
    "wear_multiplier",
    "clearance0_um",
    "speed_rpm",
    "load_nm",
)

#: The discrete action set (``action_type="discrete"``): a 3 x 3 grid of set-points in
#: normalised units, index = 3 * speed_level + load_level.
DISCRETE_ACTIONS = np.array(
    [[s, l] for s in (-1.0, 0.0, 1.0) for l in (-1.0, 0.0, 1.0)], dtype=np.float32
)


def feature_bounds():
    """Finite float32 bounds of each envelope feature (values are clipped into them)."""
    lo = np.zeros(N_FEATURES, dtype=np.float32)
    hi = np.full(N_FEATURES, 1e6, dtype=np.float32)
    for i, name in enumerate(FEATURE_NAMES):
        if name == "skewness":
            lo[i], hi[i] = -1e3, 1e3
        elif name.startswith("se_peak"):
            hi[i] = 1e12
        elif name == "speed_rpm":
            hi[i] = 10000.0
        elif name == "load_nm":
            hi[i] = 500.0
    return lo, hi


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

    An action outside ``[-1, 1]`` (or not finite) raises
    :class:`~simulator._validation.ValidationError` naming it and the allowed range; it
    is not clipped (Stable-Baselines3 clips its policies' actions into the box before
    stepping). With ``action_type="discrete"``: ``Discrete(9)``, the 3 x 3 grid of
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
        ae_sensor: AESensor | Mapping | None = None,
    ):
        check_bool("record_signal", record_signal)
        if render_mode is not None:
            check_choice("render_mode", render_mode, self.metadata["render_modes"])
        check_choice("obs_mode", obs_mode, OBS_MODES)
        self.ae_sensor = ae_sensor_from(ae_sensor)
        check_choice("fidelity", fidelity, ("full", "surrogate"))
        check_choice("structure", structure, ("sampled", "nominal"))
        check_choice("action_type", action_type, ("continuous", "discrete"))
        from .surrogate import GRIDS

        check_choice("surrogate_grid", surrogate_grid, sorted(GRIDS))
        if surrogate_workers is not None:
            surrogate_workers = check_int("surrogate_workers", surrogate_workers, 1, 1024)
        physics = physics_from(physics)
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
        elif obs_mode == "features+ae":
            lo, hi = feature_bounds()
            lo = np.append(lo, np.float32(AE_BOUNDS_DB[0]))
            hi = np.append(hi, np.float32(AE_BOUNDS_DB[1]))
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
        # the lean step's uniforms, drawn in one call: the response's, then the kernel's
        self._u = np.empty((1, N_DRAWS + N_UNIFORMS))
        self._u_resp = self._u[:, :N_DRAWS]
        self._u_step = self._u[:, N_DRAWS:]
        self._mult = np.empty(1)
        self._sidx = np.zeros(1, dtype=np.int64)
        self._table = None
        self._batch = None
        self._sp = np.zeros(1)
        self._ld = np.zeros(1)
        self._done = False
        self._structure = None
        self._band = None
        self.unit: UnitParams | None = None
        self._history: list = []
        self._last_r: Response | None = None
        self._last_q: dict | None = None
        self._closed = False
        # the surrogate's step without a raw window takes the lean path (_step_surrogate)
        self._lean = fidelity == "surrogate" and not (obs_mode == "signal" or record_signal)
        self._obs_lo, self._obs_hi = self.observation_space.low, self.observation_space.high
        self._feat_lo, self._feat_hi = self._obs_lo[:N_FEATURES], self._obs_hi[:N_FEATURES]
        self._o_last = None  # the kernel's last output row (the AE channel reads it)

    # ------------------------------------------------------------------ helpers
    @property
    def _last(self) -> Response | None:
        """The last step's :class:`Response` (the lean surrogate step builds it only when
        asked, for rendering)."""
        if self._last_r is None and self._last_q is not None:
            self._last_r = _surrogate_r(self._last_q, *self._last_sl)
        return self._last_r

    @_last.setter
    def _last(self, r: Response | None):
        self._last_r = r
        self._last_q = None

    @property
    def table(self):
        """The surrogate response table (built and cached on first use)."""
        if self._table is None:
            from .surrogate import GRIDS, ResponseTable

            self._table = ResponseTable.load_or_build(
                GRIDS[self.surrogate_grid], self.physics, workers=self._surrogate_workers
            )
        return self._table

    def _geometry(self):
        return self._R, self._L

    def _clearance(self):
        return float(self._batch.S[0, S_C])

    @property
    def wear_volume(self):
        """Wear volume so far [m^3] (uniform-growth equivalent of the clearance rise)."""
        return (self._batch.S[0, S_C] - self._batch.U[0, U_C0]) * self._area

    @property
    def hours(self):
        """Service hours so far [h]."""
        return float(self._batch.S[0, S_HOURS])

    def _get_batch(self) -> UnitBatch:
        if self._batch is None:
            from simulator.params import default_preset

            sf = default_preset().surface
            self._batch = UnitBatch(
                1, self.physics, self.table, self._R, self._L, sf.wear_coefficient,
                sf.hardness_hv,
            )  # fmt: skip
        return self._batch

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
        q = surrogate_response(table, qq, self._mult, [self.np_random], self._sidx)
        r = _surrogate_r(q, speed, load)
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

    def _ae_level(self, o):
        """The AE channel's reading [dB] for the kernel's output row ``o``
        (:mod:`envs.sensors`), its noise drawn from ``np_random`` now."""
        return self._batch.ae_reading(
            self.ae_sensor, 0, o[O_RATE_MIX], o[O_LAYER], self.np_random
        )

    def _features_ae(self, features):
        """The ``features+ae`` observation: the clipped features, then the AE reading."""
        obs = np.empty(N_FEATURES + 1, dtype=np.float32)
        obs[:N_FEATURES] = _clip(features, self._feat_lo, self._feat_hi)
        obs[N_FEATURES] = self._ae_level(self._o_last)
        return obs

    def _obs(self, r: Response, speed, load):
        if self.obs_mode == "features":
            return _clip(r.features, self._obs_lo, self._obs_hi).astype(np.float32)
        if self.obs_mode == "features+ae":
            return self._features_ae(r.features)
        if self.obs_mode == "state":
            v = np.array(
                [
                    self._clearance() * 1e6,
                    self.wear_volume * 1e9,
                    r.hmin * 1e6,
                    self._rate_now * 1e9,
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

    def _info(self, r: Response, speed, load, energy, penalty, out):
        o = self._o_last = out[0]
        b = self._batch
        c = float(o[O_C])
        c0 = self._c0
        self._rate_now = float(o[O_RATE]) * float(o[O_FACTOR])  # [m^3/h], with m(t)
        ph = self.physics
        h = float(o[O_HOURS])
        return {
            "operating_hours": h,
            "step_hours": float(o[O_DT]),
            "speed_rpm": float(speed),
            "load_nm": float(load),
            "clearance_um": c * 1e6,
            "wear_volume_mm3": (c - c0) * self._area * 1e9,
            "wear_depth_um": (c - c0) * 1e6,
            "scar_depth_um": float(o[O_SCAR]) * 1e6,
            "layer": b.layer_names[int(o[O_LAYER])],
            "hmin_um": r.hmin * 1e6,
            "wear_rate_mm3_h": self._rate_now * 1e9,
            "wear_factor": float(o[O_FACTOR]),
            "contamination": float(o[O_X]),
            "oil_age_h": h % ph.oil_drain_h,
            "event_state": float(o[O_ES]),
            "rul_h": float(o[O_RUL]),
            "failure_mode_next": FAILURE_NAMES[int(o[O_NEXT])],
            "failure": self._failure,
            "energy_kwh": energy,
            "reward_energy": energy,
            "reward_failure": -penalty,
            "wear_acceleration": ph.wear_acceleration,
            "stochastic": self._stochastic,
            "unit": dict(self._unit_dict),
        }

    def _setpoint(self, action):
        # the usual case first: a float (2,) array of finite values (what SB3 and
        # action_space.sample() give), mapped with scalar arithmetic
        if (
            self.action_type == "continuous"
            and type(action) is np.ndarray
            and action.shape == (2,)
            and action.dtype.kind == "f"
        ):
            a0, a1 = float(action[0]), float(action[1])
            if -1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0:  # (False for NaN)
                s0, s1 = self.physics.speed_range_rpm
                l0, l1 = self.physics.load_range_nm
                return s0 + 0.5 * (a0 + 1.0) * (s1 - s0), l0 + 0.5 * (a1 + 1.0) * (l1 - l0)
        # everything else through the one checker of the single and the vector env
        # (envs.backend.check_actions), which names what is wrong (outside [-1, 1] and
        # non-finite actions included: refused, not clipped)
        a = check_actions(action, self.action_type, (), len(DISCRETE_ACTIONS))
        if self.action_type == "discrete":
            a = DISCRETE_ACTIONS[int(a)]
        s, l = self.physics.action_to_setpoint(a)
        return float(s), float(l)

    @property
    def _want_signal(self):
        return self.obs_mode == "signal" or self.record_signal

    # ------------------------------------------------------------------ API
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            # Gymnasium takes a Python int >= 0 only: numpy integers are converted, anything
            # else is refused with the project's error (not gymnasium.error.Error)
            seed = check_int("seed", seed, 0)
        super().reset(seed=seed)
        if self._closed:
            raise RuntimeError("the environment is closed")
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(f"options must be a mapping, got {type(options).__name__}")
        opts = dict(options) if options else {}
        hours, stochastic = reset_hours_stochastic(opts)
        self.unit = sample_unit(self.np_random, opts or None)
        self._unit_dict = asdict(self.unit)
        from simulator.vibration.structure import Structure

        if self.structure_mode == "nominal":
            self._structure = Structure.nominal()
        else:
            self._structure = Structure.sample(np.random.default_rng(self.unit.structure_seed))
        batch = self._get_batch()
        batch.set_unit(0, self.unit, hours, stochastic)
        self._sidx[0] = self._structure_index()
        self._c0 = float(batch.U[0, U_C0])
        self._stochastic = bool(batch.U[0, U_STOCH] > 0.5)
        self._state_end = None
        self._failure = None
        self._done = False
        self._history = []
        if self.fidelity == "full" and self.structure_mode == "sampled":
            from simulator.vibration.monitoring import select_band

            sel = select_band(self._structure, np.random.default_rng(self.unit.structure_seed))
            self._band = tuple(float(v) for v in sel.band_hz)
        else:
            from .surrogate import nominal_band

            self._band = nominal_band()
        # first observation: the engine idles in at mid set-point
        speed, load = self._setpoint(np.zeros(2) if self.action_type == "continuous" else 4)
        r = self._respond(speed, load, want_signal=self._want_signal)
        self._last = r
        self._sp[0], self._ld[0] = speed, load
        out = batch.advance(
            None, self._sp, self._ld, None, self._anchors(r, speed, load), dt=0.0, commit=False
        )
        self._history.append((self.hours, self._clearance() * 1e6, r.wear_rate, speed, load))
        info = self._info(r, speed, load, 0.0, 0.0, out)
        if self.record_signal:
            info["signal"] = r.signal
        return self._obs(r, speed, load), info

    def _structure_index(self):
        """The unit's structure in the surrogate's feature bank (0: the nominal unit)."""
        if self.structure_mode == "nominal":
            return 0
        from .surrogate import structure_index

        return structure_index(self.unit.structure_seed, self.table.n_structures)

    def _anchors(self, r: Response, speed, load):
        """Full fidelity: the simulator's rate and h_min over the table's at c now."""
        if self.fidelity != "full":
            return None
        q = self.table.query(
            [speed], [load], [self._clearance()],
            [self.unit.viscosity], [self.unit.roughness],
        )  # fmt: skip
        rt, ht = float(q["wear_rate"][0]), float(q["hmin"][0])
        # the simulator's rate is for the unit's own wear multiplier: the table's is not
        rf = r.wear_rate / self.unit.wear_multiplier
        ar = rf / rt if rt > 1e-30 else 1.0
        ah = r.hmin / ht if ht > 0 else 1.0
        return np.array([[ar, ah]])

    def step(self, action):
        if self.unit is None:
            raise RuntimeError("call reset() before step()")
        if self._closed:
            raise RuntimeError("the environment is closed")
        if self._done:
            raise RuntimeError(
                f"the episode has terminated ({self._failure}); call reset() before step()"
            )
        speed, load = self._setpoint(action)
        if self._lean:
            return self._step_surrogate(speed, load)
        r = self._respond(speed, load, want_signal=self._want_signal)
        ph = self.physics
        u = self.np_random.random(N_UNIFORMS)
        self._sp[0], self._ld[0] = speed, load
        out = self._batch.advance(
            None, self._sp, self._ld, u.reshape(1, -1), self._anchors(r, speed, load)
        )
        t_el = float(out[0, O_DT])
        energy = load * speed * math.pi / 30.0 * t_el / 1000.0  # kWh
        code = int(out[0, O_FAIL])
        self._failure = FAILURE_NAMES[code]
        terminated = code > 0
        self._done = terminated
        penalty = ph.failure_penalty_kwh if terminated else 0.0
        reward = energy - penalty
        self._last = r
        self._history.append((self.hours, self._clearance() * 1e6, r.wear_rate, speed, load))
        info = self._info(r, speed, load, energy, penalty, out)
        obs = self._obs(r, speed, load)
        if self.record_signal:
            info["signal"] = r.signal
        return obs, float(reward), terminated, False, info

    def _step_surrogate(self, speed, load):
        """:meth:`step` of the surrogate without a raw window: the same numbers in the same
        order as the general path (the response's uniforms, then the step's, from
        ``np_random``, in one call: the same numbers), with less Python around them. The
        response's arrays are kept as they come (:attr:`_last` builds the
        :class:`Response` when asked), the query row keeps the unit's viscosity,
        roughness and multiplier that :meth:`reset` wrote (:meth:`_respond`), the kernel
        runs on preallocated arrays, and ``info`` is built from one list of its outputs."""
        b = self._batch
        table = self._table
        qq = self._q
        qq[0, 0] = speed
        qq[0, 1] = load
        qq[0, 2] = np.log(float(b.S[0, S_C]))
        self.np_random.random(out=self._u[0])
        q = surrogate_response(table, qq, self._mult, None, self._sidx, self._u_resp)
        self._sp[0] = speed
        self._ld[0] = load
        o = b.advance_all(self._sp, self._ld, self._u_step)[0].tolist()
        t_el = o[O_DT]
        energy = load * speed * math.pi / 30.0 * t_el / 1000.0  # kWh
        code = int(o[O_FAIL])
        failure = self._failure = FAILURE_NAMES[code]
        terminated = code > 0
        self._done = terminated
        ph = self.physics
        penalty = ph.failure_penalty_kwh if terminated else 0.0
        reward = energy - penalty
        self._last_r = None
        self._last_q = q
        self._last_sl = (speed, load)
        wear_rate = float(q["wear_rate"][0])
        hmin = float(q["hmin"][0])
        h = o[O_HOURS]
        c = o[O_C]
        self._history.append((h, c * 1e6, wear_rate, speed, load))
        rate_now = self._rate_now = o[O_RATE] * o[O_FACTOR]  # [m^3/h], with m(t)
        c0 = self._c0
        info = {
            "operating_hours": h,
            "step_hours": t_el,
            "speed_rpm": float(speed),
            "load_nm": float(load),
            "clearance_um": c * 1e6,
            "wear_volume_mm3": (c - c0) * self._area * 1e9,
            "wear_depth_um": (c - c0) * 1e6,
            "scar_depth_um": o[O_SCAR] * 1e6,
            "layer": b.layer_names[int(o[O_LAYER])],
            "hmin_um": hmin * 1e6,
            "wear_rate_mm3_h": rate_now * 1e9,
            "wear_factor": o[O_FACTOR],
            "contamination": o[O_X],
            "oil_age_h": h % ph.oil_drain_h,
            "event_state": o[O_ES],
            "rul_h": o[O_RUL],
            "failure_mode_next": FAILURE_NAMES[int(o[O_NEXT])],
            "failure": failure,
            "energy_kwh": energy,
            "reward_energy": energy,
            "reward_failure": -penalty,
            "wear_acceleration": ph.wear_acceleration,
            "stochastic": self._stochastic,
            "unit": dict(self._unit_dict),
        }
        if self.obs_mode == "features":
            obs = _clip(q["features"][0], self._obs_lo, self._obs_hi).astype(np.float32)
        elif self.obs_mode == "features+ae":
            self._o_last = o
            obs = self._features_ae(q["features"][0])
        else:
            obs = self._obs(self._last, speed, load)
        return obs, float(reward), terminated, False, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .render import render_frame

        return render_frame(self)

    def close(self):
        self._closed = True
        self._table = None
        self._batch = None


def _surrogate_r(q, speed, load) -> Response:
    """The :class:`Response` of a one-row :func:`envs.response.surrogate_response`."""
    return Response(
        wear_rate=float(q["wear_rate"][0]),
        hmin=float(q["hmin"][0]),
        hmin_shell_deg=float(q["hmin_shell_deg"][0]),
        eccentricity=float(q["eccentricity"][0]),
        features=q["features"][0],
        se_profile=q["se_profile"][0],
        mean_speed_rpm=speed,
        mean_brake_torque=load,
    )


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

    ``obs_mode="features+ae"``: the 28 features, then an acoustic-emission reading
    [dB above the sensor's background], ``Box`` bounds -30 to 300 dB: ``10 log10(1 +
    P_asp / P_ref) + sigma z`` with ``P_asp`` the bearing's asperity friction power at
    the state the step ends in, ``z`` one standard normal from ``np_random`` (the step's
    last draw). ``ae_sensor`` sets ``P_ref`` (default 1e-6 W), ``sigma`` (1 dB) and the
    boundary friction (0.1): :mod:`envs.sensors`, where the model and its sources are.
    The envelope features carry no information on the unit's viscosity and roughness;
    this channel does (``docs/evaluation.md``).

    ## Rewards

    The energy delivered in the interval, brake power times time:
    ``load * omega * hours_per_step / 1000`` [kWh] (at most 864 kWh per 25 h step, at
    3000 rpm / 110 N m). At failure ``failure_penalty_kwh`` (default 20,000 kWh) is
    subtracted. ``info`` carries
    the terms as ``reward_energy`` and ``reward_failure``.

    ## Starting State

    A new unit is drawn from ``self.np_random``: initial radial clearance U(90, 110) um,
    oil viscosity U(8, 15) mPa s (hot SAE 10W-30 to 15W-40), composite roughness
    U(0.25, 0.45) um, a multiplier log-U(0.5, 2) on the wear coefficient
    ``EnvPhysics.wear_coefficient`` (7e-5), and a structural transfer function.
    ``reset(options=...)`` fixes any of ``clearance_um``, ``viscosity_pas``,
    ``roughness_um``, ``wear_multiplier``, ``structure_seed``, ``operating_hours`` [h],
    and ``stochastic`` (default True; False replaces the random wear coefficient by its
    expectation); unknown, mistyped or out-of-range options (the table's box) raise. The
    first observation is taken at the mid set-point.

    ## Episode End

    Termination at the first of the terminal events (``info["failure"]`` names it; None
    before): ``lining_wear_through`` (the conformal scar's depth reaches the lining,
    0.25 mm of AlSn20Cu in the default bimetal shell), ``overlay_wear_through`` (trimetal
    shell), ``film_collapse`` (minimum film below 0.5 x the composite roughness) and
    ``clearance_limit`` (the operator's service limit, 2.5 x the initial clearance). The
    failing step ends at the crossing time (``info["step_hours"]``). Stepping a
    terminated episode raises. Truncation: by the ``TimeLimit`` wrapper of the
    registration (``max_episode_steps=1000``, 25,000 service hours at the defaults).

    ## Time scale and degradation

    One step is ``hours_per_step`` (default 25) **service hours**. Wear is integrated
    exactly within the step (the life integral of the wear law at the held set-point, the
    random wear coefficient in closed form between its jumps): no step overshoots a limit,
    and the result does not depend on the step length. The wear coefficient varies in
    time: oil ageing (+50 % over a 500 h drain interval), contamination events (Poisson,
    1 per 1000 h, exponential jumps of mean 4, decaying in 50 h). ``info["rul_h"]`` is the
    hours to the first terminal event if the set-point is held from the true state, with
    the coefficient on its expected path (inf if the hold never fails);
    ``info["failure_mode_next"]`` the event it ends in; ``info["event_state"]`` a health
    index falling linearly with clearance towards the nearest clearance-defined event,
    never rising, exactly 0 at failure. All of it is in :mod:`envs.degradation`.

    Measured on the default table (``experiments/decision_problem.py``, results in
    ``experiments/results/v1/``): the nominal unit (100 um, 11.5 mPa s, 0.35 um,
    multiplier 1) held at the mid set-point lives 6,124 h (245 steps) to lining
    wear-through (``nominal_life_h`` in the benchmark). Over 100 drawn units, a uniform random
    policy's episodes last 35 steps at the median (quartiles 9-186, 17 % reach the time
    limit), the harsh hold (3000 rpm / 110 N m) 5 (2-27), the gentle hold (1500 rpm /
    50 N m) reaches the 1000-step limit in 99 % of units; failures split between lining
    wear-through, the service limit and film collapse. The best constant set-point over
    48 units (1875 rpm / 80 N m) delivers 260,316 kWh on average, the per-unit best
    constant (an oracle) 416,149 kWh (+59.9 %).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | `obs_mode` | `"features"` | `"features"`, `"features+ae"`, `"state"` or `"signal"` |
    | `ae_sensor` | `AESensor()` | the AE channel of `"features+ae"` (a mapping is accepted) |
    | `fidelity` | `"surrogate"` | `"full"` (simulator every step) or `"surrogate"` |
    | `action_type` | `"continuous"` | or `"discrete"` (9 set-points) |
    | `physics` | `EnvPhysics()` | ranges, time scale, limits (a mapping is accepted) |
    | `surrogate_grid` | `"default"` | response-table grid (`"coarse"` for quick tests) |
    | `structure` | `"sampled"` | per-unit structure and band, or `"nominal"` (1) |
    | `record_signal` | `False` | also return the raw window as ``info["signal"]`` |
    | `render_mode` | `None` | `"rgb_array"` |

    (1) The surrogate's unit carries a structure index into the table's feature bank,
    drawn from its ``structure_seed`` (``"nominal"``: index 0, the nominal unit).

    ## Fidelity

    ``"full"`` runs, every step, the coupled simulation at the unit's clearance (rtol 3e-4,
    dense output, warm-started 180 deg before the cycle from the previous step's state),
    the mixed wear law (:func:`simulator.bearing.wear.mixed_wear_rate`) and a fresh 16-cycle
    vibration window: 100-104 steps/s at a held set-point and about 70 with a new set-point
    every step on two cores. ``"surrogate"`` reads a response table the full simulator
    built (wear rate within 5 % of the full simulator off the nodes; features drawn as
    whole full-pipeline vectors from each node's bank of structures and windows, in log
    space, :mod:`envs._nodes`; the bank is simulated at the table's nominal roughness):
    33,000-38,000 steps/s at a held set-point, and 278,000-316,000 summed over a 64-env
    vector env with numba's threads (230,000 serial; ``experiments/results/
    bench-v1-env-2core.json``, a quiet 2-core host, medians of 5 runs; a busy host gives
    less).

    ## Version History

    * v2: v1 with ``EnvPhysics(wear_growth="run-in")`` (issue 10 item 6 with item 1): the
      worn profile is carried as a running-in factor ``exp(-(delta / d_r)^2)`` of the mean
      wear depth on the mixed-lubrication rate (d_r = 2 um, fitted on the FD film's
      profile-growth runs), and three-body abrasion by the oil's particles larger than the
      film, ``a (n / 2250 rpm) (1 um / h_min)^2.5`` times the oil factor, is the wear-out
      mechanism (a = 7 um/kh, calibrated so that the nominal unit at the mid set-point
      lives 5,651 h, inside the cited 5,000-6,250 h). Observations, events, RUL and
      rewards as in v1. Over 100 drawn units (``experiments/decision_problem.py --env-id
      bigend/BearingWear-v2``) a uniform random policy's episodes last 154.5 steps at the
      median (quartiles 99.5-243), the harsh hold 57.5 (36.5-89.5), and the gentle hold
      reaches the 1000-step limit in 74 % of units; the per-unit best constant gains
      15.5 % energy over the best population constant (1875 rpm / 95 N m).
      ``docs/physics.md``, "The v2 degradation process"; ``experiments/results/v2/``.
      v1 is kept unchanged: every committed dataset, prognostics and RL result was made
      on it.
    * v1: service-time wear (K = 7e-5 on a 40 HV AlSn20Cu lining, 25 h steps), exact
      within-step integration, layered shell with wear-through events, the operator's
      service limit and film collapse as separate events, stochastic wear coefficient,
      the RUL of a held set-point, failure penalty 20,000 kWh, set-point ranges equal to
      the surrogate table's box; stepping after termination raises. Later, without a
      version bump (the default observation and dynamics are unchanged, bit for bit):
      the opt-in ``obs_mode="features+ae"`` (an acoustic-emission channel).
    * v0: initial version (kept unchanged as ``bigend/BearingWear-v0``, :mod:`envs.v0`).
    """
)
