"""The v1 big-end bearing as a NASA ProgPy ``PrognosticsModel`` (public API).

A user with ProgPy code loads our bearing as a model::

    from agents.prognostics.progpy_model import BearingWearModel
    m = BearingWearModel.from_env(env)          # a reset bigend/BearingWear-v1 env
    u = m.InputContainer({"speed_rpm": 2250.0, "load_nm": 80.0})
    res = m.simulate_to_threshold(lambda t, x=None: u, x=m.initialize(u), dt=25.0)

**Time** is in service hours [h] (ProgPy's ``t``, ``dt`` and ``horizon`` too).

**States** (:data:`STATES`): ``clearance`` [m] (the equivalent round-bore radial clearance,
the wear state), ``clearance0`` [m] (the unit's initial clearance, which fixes its event
clearances), ``wear_multiplier`` [-] (the unit's factor on the wear coefficient: a state,
constant in time, so that a filter can estimate it, as the wear rates of ProgPy's
``CentrifugalPump``), ``contamination`` [-] (the level X of the oil's contamination),
``hours`` [h] (service hours; exactly the crossing time at a failure), and ``speed_rpm``
[rpm], ``load_nm`` [N m] (the set-point of the last step: the outputs and the film-collapse
event depend on it, and ProgPy's ``output(x)`` and ``event_state(x)`` see only the state).

**Inputs**: ``speed_rpm`` [rpm], ``load_nm`` [N m].

**next_state** is the env's own physics, not a re-implementation:
:func:`envs.degradation.degradation_step` with ``stochastic=False`` (the exact integration
of the table's wear law at the held set-point, oil ageing and the expected contamination
path, the shell's layers), on the unit's thresholds built as
:meth:`envs.batch.UnitBatch.set_unit` builds them. A step never overshoots an event: the
failing step stops at the crossing clearance and ``hours`` holds the crossing time.

**Outputs** (default ``knock_ratio`` and ``hor``, ratios that a per-unit structure scales
less; any of :data:`simulator.vibration.features.FEATURE_NAMES`): the surrogate table's
feature mean at the state; the measurement model is ``mean + std N(0, 1)`` with the
table's std at the state (:meth:`BearingWearModel.output_std`), as the surrogate env draws
its features.

**Events**: the physics' terminal events in :data:`envs.degradation.EVENTS` order that the
shell has (no ``overlay_wear_through`` on the default bimetal shell), then ``failure``: the
first of them, the env's episode end (its ``event_state`` the smallest, ``threshold_met``
any; ProgPy's ``MonteCarlo`` with ``event_strategy="first"`` over several events fails
when samples end in different ones, so predict ``events=["failure"]``). For the
clearance-defined events ``event_state = clip(1 - (c - c0) / (c_e - c0), 0, 1)``; the
smallest of them is the env's ``info["event_state"]`` (linear in clearance towards the
nearest clearance-defined event). For ``film_collapse``
``event_state = clip(1 - h_crit / h_min, 0, 1)`` with ``h_min`` the table's at the state's
clearance and set-point. ``threshold_met`` is ``c >= c_e`` and ``h_min <= h_crit`` (relative
tolerance 1e-9 for the rounding of ``exp(log c_e)``).

**Process noise** (:meth:`BearingWearModel.apply_process_noise`, off unless set): the
env's contamination events (Poisson of rate ``contamination_rate_per_kh``, exponential
jumps of mean ``contamination_jump_mean``) added at the end of a step, and a roughening
jitter (Gordon, Salmond & Smith 1993, IEE Proc. F 140(2):107) on the wear depth and the log
wear multiplier, with standard deviations per square root of 25 h. All drawn from the
model's own ``numpy.random.Generator`` (parameter ``seed``), never from numpy's global state.

ProgPy is an optional extra: importing this module without it raises an ImportError that
names ``pip install 'bigend-gym[progpy]'``.
"""

from __future__ import annotations

import math

import numpy as np

try:
    from progpy import PrognosticsModel
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "agents.prognostics.progpy_model needs NASA ProgPy, the optional extra 'progpy': "
        "pip install 'bigend-gym[progpy]'"
    ) from exc

from envs import degradation as D
from envs.backend import UNIT_RANGES, EnvPhysics, UnitParams
from envs.batch import FAILURE_NAMES
from envs.degradation import EVENTS, SHELLS
from simulator._validation import check_range
from simulator.vibration.features import FEATURE_NAMES

__all__ = [
    "BearingWearModel",
    "STATES",
    "INPUTS",
    "DEFAULT_OUTPUTS",
    "FAILURE_EVENT",
    "systematic_resample",
    "event_dt",
]

STATES = (
    "clearance",
    "clearance0",
    "wear_multiplier",
    "contamination",
    "hours",
    "speed_rpm",
    "load_nm",
)
INPUTS = ("speed_rpm", "load_nm")
DEFAULT_OUTPUTS = ("knock_ratio", "hor")

#: The aggregate event: the first of the terminal failure modes (the env's episode end).
FAILURE_EVENT = "failure"

#: Relative tolerance of the thresholds (``exp(log c_e)`` rounds by an ulp or two).
THRESHOLD_RTOL = 1e-9

_NOMINAL_VISCOSITY = 0.5 * sum(UNIT_RANGES["viscosity"])
_NOMINAL_ROUGHNESS = 0.5 * sum(UNIT_RANGES["roughness"])


def _rows(x, keys):
    """The rows ``keys`` of a state (or input) container as 1-D float arrays."""
    return [np.atleast_1d(np.asarray(x[k], dtype=np.float64)) for k in keys]


def _out(values: dict, n: int):
    """Scalars for one state (ProgPy's non-vectorised use), arrays for several."""
    if n == 1:
        return {k: (v[0].item() if isinstance(v, np.ndarray) else v) for k, v in values.items()}
    return values


class BearingWearModel(PrognosticsModel):
    """ProgPy model of one v1 bearing (see the module docstring).

    Parameters
    ----------
    table : envs.surrogate.ResponseTable
        The response table (``ResponseTable.load_or_build(GRIDS[grid], physics)``).
    physics : envs.backend.EnvPhysics, optional
        The env's physics (default ``EnvPhysics()``).
    outputs : sequence of str, optional
        Observed features (default :data:`DEFAULT_OUTPUTS`).
    **kwargs
        ProgPy parameters: ``x0`` (dict of :data:`STATES`), ``viscosity`` [Pa s],
        ``roughness`` [m] (the unit's; default the middle of the env's ranges),
        ``measurement_noise`` (dict of std per output; default the table's std at ``x0``),
        ``contamination_noise`` (bool), ``clearance_jitter``, ``multiplier_jitter``
        (relative std per sqrt(25 h)), ``seed`` (of the process-noise Generator).
    """

    states = list(STATES)
    inputs = list(INPUTS)
    outputs = list(DEFAULT_OUTPUTS)
    events = list(EVENTS)
    is_vectorized = True

    default_parameters = {
        "x0": {
            "clearance": 100e-6,
            "clearance0": 100e-6,
            "wear_multiplier": 1.0,
            "contamination": 0.0,
            "hours": 0.0,
            "speed_rpm": 2250.0,
            "load_nm": 80.0,
        },
        "viscosity": _NOMINAL_VISCOSITY,
        "roughness": _NOMINAL_ROUGHNESS,
        "contamination_noise": False,
        "clearance_jitter": 0.0,
        "multiplier_jitter": 0.0,
        "seed": 0,
    }

    def __init__(self, table, physics: EnvPhysics | None = None, *, outputs=None, **kwargs):
        physics = EnvPhysics() if physics is None else physics
        outs = list(DEFAULT_OUTPUTS if outputs is None else outputs)
        for o in outs:
            if o not in FEATURE_NAMES:
                raise ValueError(f"outputs: {o!r} is not a feature; allowed: {list(FEATURE_NAMES)}")
        self.outputs = outs
        layer_events = {f"{ly.name}_wear_through" for ly in SHELLS[physics.shell]}
        self.events = [
            e
            for e in EVENTS
            if e in physics.terminal_events
            and (e in layer_events or not e.endswith("_wear_through"))
        ] + [FAILURE_EVENT]
        self.table = table
        self.physics = physics
        self._setup_physics()
        super().__init__(**kwargs)
        check_range("viscosity", self.parameters["viscosity"], 1e-3, 1.0, unit="Pa s")
        check_range("roughness", self.parameters["roughness"], 1e-9, 1e-5, unit="m")
        self._rng = np.random.default_rng(int(self.parameters["seed"]))
        if "measurement_noise" not in kwargs:
            x0 = self.StateContainer(self.parameters["x0"])
            std = self.output_std(x0)
            self.parameters["measurement_noise"] = {k: float(std[k]) for k in self.outputs}

    # ------------------------------------------------------------------ construction
    def _setup_physics(self):
        from simulator.params import BearingParams, default_preset

        bp = BearingParams()
        sf = default_preset().surface
        self.R, self.L = bp.radius, bp.length
        self.area = 2.0 * math.pi * bp.radius * bp.length
        self.k_table, self.h_table = sf.wear_coefficient, sf.hardness_hv
        self.layers = SHELLS[self.physics.shell]
        self.terminal = np.array([e in self.physics.terminal_events for e in EVENTS])
        lt, ax, rax = self.table.life_table()
        self._lt, self._ax, self._rax = lt, ax, rax
        self._clim = (math.exp(ax[2][0]), math.exp(ax[2][-1]))
        self._fidx = [FEATURE_NAMES.index(o) for o in self.outputs]

    @classmethod
    def from_unit(cls, unit: UnitParams, table, physics=None, *, hours=0.0, **kwargs):
        """The model of one unit (its parameters known), new at ``hours`` [h]."""
        table.check_unit(unit)
        x0 = dict(cls.default_parameters["x0"])
        x0.update(
            clearance=unit.clearance0,
            clearance0=unit.clearance0,
            wear_multiplier=unit.wear_multiplier,
            hours=float(hours),
        )
        return cls(
            table, physics, x0=x0, viscosity=unit.viscosity, roughness=unit.roughness, **kwargs
        )

    @classmethod
    def from_env(cls, env, **kwargs):
        """The model of the unit a reset ``bigend/BearingWear-v1`` env now holds, at its
        current state (clearance, service hours, contamination)."""
        e = env.unwrapped
        if e.unit is None:
            raise ValueError("env: call reset() before BearingWearModel.from_env")
        b = e._batch
        m = cls.from_unit(e.unit, e.table, e.physics, hours=float(b.hours[0]), **kwargs)
        m.parameters["x0"] = {
            **m.parameters["x0"],
            "clearance": float(b.c[0]),
            "contamination": float(b.x[0]),
        }
        return m

    # ------------------------------------------------------------------ unit arrays
    def _unit_constants(self, c0, mult):
        """Rows of the kernel's per-unit constants for these particles
        (:func:`envs.batch.unit_constants`, as the env builds them)."""
        from envs.batch import unit_constants

        return unit_constants(
            self.physics, self.layers, self.R, self.L, self.k_table, self.h_table, c0,
            float(self.parameters["viscosity"]), float(self.parameters["roughness"]), mult,
            False,
        )  # fmt: skip

    def _kernel(self, c, c0, mult, xc, hours, speed, load, dt):
        n = c.shape[0]
        a0, a1, a2, a3 = self._ax
        U = self._unit_constants(c0, mult)
        U[:, D.U_CFIRST] = math.inf  # the health index is computed here, not by the kernel
        lo, hi = self._clim
        S = np.zeros((n, 5))
        S[:, D.S_C] = np.clip(c, lo, hi)
        S[:, D.S_HOURS] = hours
        S[:, D.S_X] = xc
        S[:, D.S_ES] = 1.0
        cfg = D.make_cfg(self.physics, self.R, self.L, self.k_table, self.h_table, dt=dt)
        out = np.empty((n, D.OUT_WIDTH))
        D.degradation_step(
            self._lt, a0, a1, a2, a3, self._rax, np.arange(n),
            np.ascontiguousarray(speed, dtype=np.float64),
            np.ascontiguousarray(load, dtype=np.float64), U, S, np.ones((n, 2)),
            np.zeros((n, 7)), cfg, self.terminal, False, out,
        )  # fmt: skip
        return out[:, :8]

    # ------------------------------------------------------------------ ProgPy API
    def initialize(self, u=None, z=None):
        """``x0``, with the set-point of ``u`` when given."""
        x = self.StateContainer(self.parameters["x0"])
        if u is not None:
            x["speed_rpm"] = u["speed_rpm"]
            x["load_nm"] = u["load_nm"]
        return x

    def next_state(self, x, u, dt):
        """One exact step of ``dt`` hours at the set-point ``u`` (module docstring)."""
        c, c0, mult, xc, hours = _rows(x, STATES[:5])
        n = c.shape[0]
        speed = np.broadcast_to(np.atleast_1d(np.asarray(u["speed_rpm"], float)), (n,)).copy()
        load = np.broadcast_to(np.atleast_1d(np.asarray(u["load_nm"], float)), (n,)).copy()
        out = self._kernel(c, c0, mult, xc, hours, speed, load, dt)
        return self.StateContainer(
            np.vstack([out[:, 0], c0, mult, out[:, 2], out[:, 1], speed, load])
        )

    def apply_process_noise(self, x, dt: float = 1):
        """Contamination events and roughening jitter (module docstring); off by default."""
        p = self.parameters
        if not (p["contamination_noise"] or p["clearance_jitter"] or p["multiplier_jitter"]):
            return x
        c, c0, mult, xc = _rows(x, STATES[:4])
        n = c.shape[0]
        g = self._rng
        s = math.sqrt(max(float(dt), 0.0) / 25.0)
        if p["contamination_noise"]:
            ph = self.physics
            k = g.poisson(ph.contamination_rate_per_kh / 1000.0 * dt, size=n)
            jump = np.array([g.exponential(ph.contamination_jump_mean, kk).sum() for kk in k])
            xc = xc + jump
        if p["clearance_jitter"]:
            c = c0 + (c - c0) * np.exp(p["clearance_jitter"] * s * g.standard_normal(n))
        if p["multiplier_jitter"]:
            mult = mult * np.exp(p["multiplier_jitter"] * s * g.standard_normal(n))
        m = np.array(x.matrix, dtype=np.float64, copy=True)
        m[0], m[2], m[3] = c, mult, xc
        return self.StateContainer(m)

    def _query(self, x):
        c, speed, load = _rows(x, ("clearance", "speed_rpm", "load_nm"))
        n = c.shape[0]
        lo, hi = self._clim
        return self.table.query(
            speed, load, np.clip(c, lo, hi), np.full(n, float(self.parameters["viscosity"])),
            np.full(n, float(self.parameters["roughness"])),
        )  # fmt: skip

    def output(self, x):
        """Feature means of the table at the state (module docstring)."""
        q = self._query(x)
        fm = q["feat_mean"]
        vals = {o: fm[:, i] for o, i in zip(self.outputs, self._fidx, strict=True)}
        return self.OutputContainer(np.vstack([vals[o] for o in self.outputs]))

    def output_std(self, x):
        """The table's run-to-run standard deviation of each output at the state."""
        q = self._query(x)
        fs = q["feat_std"]
        return _out({o: fs[:, i] for o, i in zip(self.outputs, self._fidx, strict=True)},
                    fs.shape[0])  # fmt: skip

    def hmin(self, x):
        """Minimum film at the state's clearance and set-point [m] (table)."""
        return self._query(x)["hmin"]

    def event_state(self, x):
        """1 for a new bearing, 0 at the event (module docstring)."""
        c, c0, mult = _rows(x, ("clearance", "clearance0", "wear_multiplier"))
        U = self._unit_constants(c0, mult)
        ce, hcrit = U[:, D.U_CEV : D.U_CEV + 4], U[:, D.U_HCRIT]
        res = {}
        for e in self.events[:-1]:
            k = EVENTS.index(e)
            if e == "film_collapse":
                res[e] = np.clip(1.0 - hcrit / np.maximum(self.hmin(x), 1e-300), 0.0, 1.0)
            else:
                res[e] = np.clip(1.0 - (c - c0) / (ce[:, k] - c0), 0.0, 1.0)
        res[FAILURE_EVENT] = np.min(np.vstack(list(res.values())), axis=0)
        return _out(res, c.shape[0])

    def threshold_met(self, x):
        """Whether each event has occurred (module docstring)."""
        c, c0, mult = _rows(x, ("clearance", "clearance0", "wear_multiplier"))
        U = self._unit_constants(c0, mult)
        ce, hcrit = U[:, D.U_CEV : D.U_CEV + 4], U[:, D.U_HCRIT]
        res = {}
        for e in self.events[:-1]:
            k = EVENTS.index(e)
            if e == "film_collapse":
                res[e] = self.hmin(x) <= hcrit * (1.0 + THRESHOLD_RTOL)
            else:
                res[e] = c >= ce[:, k] * (1.0 - THRESHOLD_RTOL)
        res[FAILURE_EVENT] = np.any(np.vstack(list(res.values())), axis=0)
        return _out(res, c.shape[0])

    # ------------------------------------------------------------------ extras
    def rul_hold(self, x, u=None):
        """Hours to the first terminal event if the set-point is held from ``x``, on the
        expected contamination path: the env's ``info["rul_h"]`` for the same state (inf
        if the hold never fails) [h], and the event's name (None if none)."""
        c, c0, mult, xc, hours, speed, load = _rows(x, STATES)
        if u is not None:
            n = c.shape[0]
            speed = np.broadcast_to(np.atleast_1d(np.asarray(u["speed_rpm"], float)), (n,))
            load = np.broadcast_to(np.atleast_1d(np.asarray(u["load_nm"], float)), (n,))
        out = self._kernel(c, c0, mult, xc, hours, np.array(speed, float), np.array(load, float), 0)
        names = [FAILURE_NAMES[int(k)] for k in out[:, 6]]
        return out[:, 5], names

    def prior_samples(self, n: int, rng: np.random.Generator, *, hours=0.0, u=None):
        """``n`` new units drawn from the env's unit distribution (initial clearance
        U(90, 110) um, wear multiplier log-U(0.5, 2)), as a ProgPy ``UnweightedSamples``."""
        from progpy.uncertain_data import UnweightedSamples

        c0, c1 = UNIT_RANGES["clearance"]
        w0, w1 = UNIT_RANGES["wear_multiplier"]
        cc = rng.uniform(c0, c1, n)
        mult = np.exp(rng.uniform(math.log(w0), math.log(w1), n))
        x0 = self.initialize(u)
        m = np.repeat(np.asarray(x0.matrix, float), n, axis=1)
        m[0], m[1], m[2], m[3], m[4] = cc, cc, mult, 0.0, float(hours)
        return UnweightedSamples(self.StateContainer(m), _type=self.StateContainer)


def systematic_resample(rng: np.random.Generator):
    """A ProgPy ``resample_fcn`` (weights -> indexes): systematic resampling (Kitagawa
    1996, J. Comput. Graph. Stat. 5(1):1) with one uniform from ``rng`` per call."""

    def resample(weights):
        w = np.asarray(weights, dtype=np.float64)
        n = w.shape[0]
        pos = (rng.random() + np.arange(n)) / n
        cum = np.cumsum(w)
        cum[-1] = 1.0
        return np.searchsorted(cum, pos, side="left")

    return resample


def event_dt(model: BearingWearModel, u, max_dt: float):
    """A ProgPy ``dt`` callable ``(t, x) -> dt`` for a held set-point ``u``: the step to
    the predicted event (``rul_hold``, plus 1e-9 relative) capped at ``max_dt`` [h], so that
    ``simulate_to_threshold`` lands on the event's time, not on the next multiple of dt."""
    check_range("max_dt", max_dt, 0.0, None, lo_open=True, unit="h")

    def dt(t, x):
        r, _ = model.rul_hold(x, u)
        r = float(np.min(r))
        if not math.isfinite(r) or r <= 0.0:  # never fails, or already failed
            return float(max_dt)
        return float(min(max_dt, max(r * (1.0 + 1e-9), 1e-9)))

    return dt
