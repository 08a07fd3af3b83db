"""The physics behind the environment: one bearing response per operating interval.

:class:`UnitParams` are the hidden per-unit parameters drawn at reset. Two backends
answer "what does this unit do at this speed, load and clearance":

* :func:`full_response` runs the simulator (coupled dynamics, warm-started), the wear
  law and a fresh vibration window every call;
* :class:`envs.surrogate.ResponseTable` interpolates a table the full simulator built.

Both return a :class:`Response`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from simulator._validation import (
    ValidationError,
    check_bool,
    check_choice,
    check_int,
    check_range,
)
from simulator.vibration.features import FEATURE_NAMES

__all__ = ["UnitParams", "Response", "EnvPhysics", "full_response", "sample_unit"]

N_FEATURES = len(FEATURE_NAMES)


@dataclass(frozen=True)
class EnvPhysics:
    """Fixed physics settings of the environment (not per unit).

    Attributes
    ----------
    speed_range_rpm : tuple
        Speed set-points the action spans [rpm].
    load_range_nm : tuple
        Load set-points the action spans [N m].
    hours_per_step : float
        Service hours of one step [h]. Default 25.
    wear_acceleration : float
        Accelerated-test factor on the wear rate [-] (default 1: service wear).
    wear_coefficient : float
        Dimensionless Archard coefficient K of the shell's lining against the steel pin,
        on the asperity-borne load in mixed lubrication [-] (the per-unit multiplier
        scatters it). See ``docs/physics.md`` ("Service time scale") for its source.
    shell : str
        Bearing shell: ``"bimetal"`` (steel + AlSn20Cu lining, the default) or
        ``"trimetal"`` (steel + CuPb22Sn lining + PbSn10Cu2 overlay); layers in
        :data:`envs.degradation.SHELLS`.
    clearance_limit_ratio : float
        The operator's service limit: the radial clearance at which the bearing is
        condemned, as a multiple of the unit's initial clearance [-]. Default 2.5.
    film_collapse_ratio : float
        Film collapse (seizure) when the minimum film falls below this multiple of the
        composite roughness [-]: a film parameter Lambda = h_min / sigma of 0.5, deep in
        the boundary regime (Lambda < 1, Hamrock, Schmid & Jacobson, Fundamentals of
        Machine Elements, 3rd ed., ch. 8).
    oil_drain_h : float
        Oil drain interval [h] (15,000 km at an average 30 km/h).
    oil_ageing : float
        Rise of the wear coefficient over one drain interval as the anti-wear additives
        deplete [-] (linear in oil age, reset at each oil change).
    contamination_rate_per_kh : float
        Mean number of contamination events per 1000 h (Poisson process) [1/kh].
    contamination_jump_mean : float
        Mean rise of the wear-coefficient factor at an event (exponential) [-].
    contamination_tau_h : float
        Time constant of the contamination's removal by the oil filter [h].
    wear_growth : str
        How the worn bore grows: ``"uniform"`` (the paper's round bore: the
        mixed-lubrication rate of the equivalent clearance, the default) or ``"run-in"``
        (the worn profile carried as a running-in factor on that rate, calibrated on the FD
        film's profile runs, plus three-body abrasion by the oil's particles, the wear-out
        mechanism that does not conform away; the default of ``bigend/BearingWear-v2``).
        ``docs/physics.md``, "The v2 degradation process".
    run_in_depth_um : float
        Run-in depth scale d_r of ``wear_growth="run-in"``: the mixed-lubrication rate is
        multiplied by ``exp(-(delta / d_r)^2)`` at a mean wear depth ``delta`` [um].
    abrasion_um_per_kh : float
        Three-body abrasion of ``wear_growth="run-in"``: mean wear depth per 1000 h [um/kh]
        at the reference (h_min = 1 um, 2250 rpm, a 40 HV lining, wear multiplier 1,
        fresh oil); it scales with the speed, ``(1 um / h_min)^beta``, the oil factor m(t),
        1 / hardness, the unit's multiplier and ``wear_acceleration``. 0 switches it off.
    abrasion_size_exponent : float
        beta: the slope of the oil's cumulative particle-size distribution, N(>x) ~
        x^-beta, so that the particles larger than the film scale as h_min^-beta [-].
    terminal_events : tuple
        The events that end an episode (subset of :data:`envs.degradation.EVENTS`).
    failure_penalty_kwh : float
        Reward penalty at failure [kWh]: the energy the engine delivers in about 1000 h
        at the mid set-point (18.8 kW), the cost of an in-service failure (downtime,
        crank and rod repair) against a planned overhaul.
    n_cycles : int
        Engine cycles in each vibration window.
    fs : float
        Accelerometer sampling rate [Hz].
    signal_samples : int
        Length of the ``signal`` observation (samples from the window start).
    """

    speed_range_rpm: tuple = (1500.0, 3000.0)
    load_range_nm: tuple = (50.0, 110.0)
    hours_per_step: float = 25.0
    wear_acceleration: float = 1.0
    wear_coefficient: float = 7.0e-5
    shell: str = "bimetal"
    clearance_limit_ratio: float = 2.5
    film_collapse_ratio: float = 0.5
    oil_drain_h: float = 500.0
    oil_ageing: float = 0.5
    contamination_rate_per_kh: float = 1.0
    contamination_jump_mean: float = 4.0
    contamination_tau_h: float = 50.0
    wear_growth: str = "uniform"
    run_in_depth_um: float = 2.0
    abrasion_um_per_kh: float = 7.0
    abrasion_size_exponent: float = 2.5
    terminal_events: tuple = (
        "overlay_wear_through",
        "lining_wear_through",
        "film_collapse",
        "clearance_limit",
    )
    failure_penalty_kwh: float = 20000.0
    n_cycles: int = 16
    fs: float = 51200.0
    signal_samples: int = 16384

    def __post_init__(self):
        from .degradation import EVENTS, SHELLS

        for name in ("speed_range_rpm", "load_range_nm"):
            v = getattr(self, name)
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__") or len(v) != 2:
                raise ValidationError(f"{name}={v!r} must be a pair (low, high)")
        lo = check_range("speed_range_rpm[0]", self.speed_range_rpm[0], 1500.0, 3000.0, unit="rpm")
        hi = check_range(
            "speed_range_rpm[1]", self.speed_range_rpm[1], lo, 3000.0, lo_open=True, unit="rpm"
        )
        lo2 = check_range("load_range_nm[0]", self.load_range_nm[0], 50.0, 110.0, unit="N m")
        hi2 = check_range(
            "load_range_nm[1]", self.load_range_nm[1], lo2, 110.0, lo_open=True, unit="N m"
        )
        object.__setattr__(self, "speed_range_rpm", (lo, hi))
        object.__setattr__(self, "load_range_nm", (lo2, hi2))
        check_range("hours_per_step", self.hours_per_step, 0.0, 1e4, lo_open=True, unit="h")
        check_range("wear_acceleration", self.wear_acceleration, 0.0, 1e6, lo_open=True)
        check_range("wear_coefficient", self.wear_coefficient, 0.0, 1.0, lo_open=True)
        check_choice("shell", self.shell, set(SHELLS))
        check_range("clearance_limit_ratio", self.clearance_limit_ratio, 1.0, 4.0, lo_open=True)
        check_range("film_collapse_ratio", self.film_collapse_ratio, 0.0, 2.0)
        check_range("oil_drain_h", self.oil_drain_h, 1.0, 1e6, unit="h")
        check_range("oil_ageing", self.oil_ageing, 0.0, 10.0)
        check_range("contamination_rate_per_kh", self.contamination_rate_per_kh, 0.0, 100.0)
        check_range("contamination_jump_mean", self.contamination_jump_mean, 0.0, 100.0)
        check_range("contamination_tau_h", self.contamination_tau_h, 0.01, 1e5, unit="h")
        check_choice("wear_growth", self.wear_growth, {"uniform", "run-in"})
        check_range("run_in_depth_um", self.run_in_depth_um, 0.0, 100.0, lo_open=True, unit="um")
        check_range("abrasion_um_per_kh", self.abrasion_um_per_kh, 0.0, 1e4, unit="um/kh")
        check_range("abrasion_size_exponent", self.abrasion_size_exponent, 0.0, 6.0)
        if isinstance(self.terminal_events, (str, bytes)):
            raise ValidationError(
                f"terminal_events={self.terminal_events!r} must be a sequence of event names "
                f"from {list(EVENTS)}, not one string"
            )
        te = tuple(self.terminal_events)
        bad = [e for e in te if not isinstance(e, str) or e not in EVENTS]
        if bad or not te:
            raise ValidationError(
                f"terminal_events={te!r}: each must be one of {list(EVENTS)}, at least one"
            )
        object.__setattr__(self, "terminal_events", te)
        check_range("failure_penalty_kwh", self.failure_penalty_kwh, 0.0, 1e7, unit="kWh")
        object.__setattr__(self, "n_cycles", check_int("n_cycles", self.n_cycles, 1, 256))
        check_range("fs", self.fs, 8000.0, 1e6, unit="Hz")
        object.__setattr__(
            self, "signal_samples", check_int("signal_samples", self.signal_samples, 256, 2**22)
        )

    def action_to_setpoint(self, action):
        """Map actions in [-1, 1] to (speed [rpm], load [N m]) linearly.

        Clips into [-1, 1] first; the environments refuse actions outside it before they
        get here (:func:`check_actions`)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        s0, s1 = self.speed_range_rpm
        l0, l1 = self.load_range_nm
        speed = s0 + 0.5 * (a[..., 0] + 1.0) * (s1 - s0)
        load = l0 + 0.5 * (a[..., 1] + 1.0) * (l1 - l0)
        return speed, load


#: Ranges of the per-unit draws at reset (uniform unless said otherwise).
UNIT_RANGES = {
    # normal radial clearance of a new bearing, around Table I's 100 um [m]
    "clearance": (90e-6, 110e-6),
    # oil viscosity at bearing temperature: SAE 10W-30 / 15W-40 at 100-120 C is
    # 8-15 mPa s (Table I's 30 mPa s is cold oil; physics notes)
    "viscosity": (0.008, 0.015),
    # composite roughness of crank pin and shell (physics notes: 0.2-0.5 um) [m]
    "roughness": (0.25e-6, 0.45e-6),
    # multiplier on the Archard coefficient, log-uniform (wear coefficients scatter
    # by a factor of about 2 between nominally equal units, Archard & Hirst 1956)
    "wear_multiplier": (0.5, 2.0),
}


@dataclass(frozen=True)
class UnitParams:
    """Hidden parameters of one engine unit.

    Attributes
    ----------
    clearance0 : float
        Initial radial clearance [m].
    viscosity : float
        Oil viscosity [Pa s].
    roughness : float
        Composite roughness sigma [m].
    wear_multiplier : float
        Multiplier on the Archard coefficient ``EnvPhysics.wear_coefficient`` [-].
    structure_seed : int
        Seed of the unit's structural transfer function (per-unit variation).
    """

    clearance0: float
    viscosity: float
    roughness: float
    wear_multiplier: float
    structure_seed: int

    def __post_init__(self):
        # checked in the options' micrometres, rounded to 1e-9 um (1e-15 m) so that the
        # documented bounds survive the um -> m -> um round trip (0.05e-6 * 1e6 != 0.05)
        for name, fld in (("clearance_um", "clearance0"), ("roughness_um", "roughness")):
            v = getattr(self, fld)
            check_range(fld, v, unit="m")
            lo, hi = UNIT_OPTION_RANGES[name]
            check_range(name, round(float(v) * 1e6, 9), lo, hi, unit="um")
        check_range(
            "viscosity_pas", self.viscosity, *UNIT_OPTION_RANGES["viscosity_pas"], unit="Pa s"
        )
        check_range("wear_multiplier", self.wear_multiplier, *UNIT_OPTION_RANGES["wear_multiplier"])
        object.__setattr__(
            self, "structure_seed", check_int("structure_seed", self.structure_seed, 0, 2**63 - 1)
        )


#: Documented ranges of the unit reset options, in the options' units (um, Pa s, -);
#: the surrogate table's box (``ResponseTable.check_unit``) may be narrower.
UNIT_OPTION_RANGES = {
    "clearance_um": (30.0, 300.0),
    "viscosity_pas": (0.003, 0.05),
    "roughness_um": (0.05, 1.0),
    "wear_multiplier": (0.01, 100.0),
}

#: reset(options=...) keys and the UnitParams field each sets (with unit conversion).
OPTION_KEYS = {
    "clearance_um": ("clearance0", 1e-6),
    "viscosity_pas": ("viscosity", 1.0),
    "roughness_um": ("roughness", 1e-6),
    "wear_multiplier": ("wear_multiplier", 1.0),
    "structure_seed": ("structure_seed", 1),
}


def reset_hours_stochastic(options: dict) -> tuple[float, bool]:
    """The ``operating_hours`` [h] and ``stochastic`` reset options, checked."""
    hours = options.get("operating_hours", 0.0)
    if hours is None:
        hours = 0.0
    hours = check_range("reset option operating_hours", hours, 0.0, 1e7, unit="h")
    st = options.get("stochastic", True)
    return hours, check_bool("reset option stochastic", st)


def sample_unit(rng: np.random.Generator, options: dict | None = None) -> UnitParams:
    """Draw a unit from ``rng`` (always the same number of draws), then apply options."""
    u = rng.random(5)
    c0, c1 = UNIT_RANGES["clearance"]
    m0, m1 = UNIT_RANGES["viscosity"]
    r0, r1 = UNIT_RANGES["roughness"]
    w0, w1 = UNIT_RANGES["wear_multiplier"]
    vals = {
        "clearance0": c0 + u[0] * (c1 - c0),
        "viscosity": m0 + u[1] * (m1 - m0),
        "roughness": r0 + u[2] * (r1 - r0),
        "wear_multiplier": math.exp(math.log(w0) + u[3] * (math.log(w1) - math.log(w0))),
        "structure_seed": int(u[4] * 2**62),
    }
    if options:
        bad = set(options) - set(OPTION_KEYS) - {"operating_hours", "stochastic"}
        if bad:
            raise ValidationError(
                f"unknown reset option(s) {sorted(bad)}; allowed: {sorted(OPTION_KEYS)}"
            )
        for key, (fld, scale) in OPTION_KEYS.items():
            if key in options and options[key] is not None:
                v = options[key]
                if fld == "structure_seed":
                    vals[fld] = check_int(f"reset option {key}", v, 0, 2**63 - 1)
                else:
                    lo, hi = UNIT_OPTION_RANGES[key]
                    u = {"clearance_um": "um", "roughness_um": "um", "viscosity_pas": "Pa s"}
                    vals[fld] = check_range(f"reset option {key}", v, lo, hi, unit=u.get(key, ""))
                    vals[fld] *= scale
    return UnitParams(**vals)


def physics_from(physics) -> EnvPhysics:
    """``physics`` env kwarg: None (defaults), an :class:`EnvPhysics` or a mapping of its
    fields (Gymnasium's ``EnvSpec`` turns dataclasses into dicts); unknown keys named."""
    from collections.abc import Mapping
    from dataclasses import fields

    if physics is None:
        return EnvPhysics()
    if isinstance(physics, EnvPhysics):
        return physics
    if not isinstance(physics, Mapping):
        raise ValidationError(f"physics must be an EnvPhysics or a mapping, got {physics!r}")
    names = {f.name for f in fields(EnvPhysics)}
    bad = sorted(str(k) for k in physics if k not in names)
    if bad:
        raise ValidationError(f"unknown physics field(s) {bad}; known: {sorted(names)}")
    return EnvPhysics(**dict(physics))


def check_actions(actions, action_type: str, shape: tuple, n_discrete: int):
    """An action (or a batch of them) checked by name, as the single and vector env take it.

    Parameters
    ----------
    actions : array-like
        Continuous: real numbers of ``shape + (2,)``, each in the action space
        ``[-1, 1]`` (values outside it, non-finite ones included, are refused, not
        clipped; float32 values exactly at -1 and 1 are inside). Discrete: integers (not
        bools, not floats such as 2.7, which are refused rather than truncated) of
        ``shape``, each in ``[0, n_discrete - 1]``.
    action_type : str
        ``"continuous"`` or ``"discrete"``.
    shape : tuple
        Batch shape: ``()`` for the single env, ``(num_envs,)`` for the vector env.
    n_discrete : int
        Number of discrete actions.

    Returns
    -------
    ndarray
        float64 of ``shape + (2,)`` or int64 of ``shape``.
    """
    what = "action" if shape == () else "actions"
    a = np.asarray(actions)
    if action_type == "discrete":
        if a.dtype.kind not in "iu":
            raise ValidationError(
                f"discrete {what} must be integers in [0, {n_discrete - 1}], got {actions!r} "
                f"(dtype {a.dtype})"
            )
        if a.shape != shape:
            raise ValidationError(f"discrete {what} must have shape {shape}, got {a.shape}")
        if np.any((a < 0) | (a >= n_discrete)):
            raise ValidationError(
                f"discrete {what}={actions!r} is out of range; allowed [0, {n_discrete - 1}]"
            )
        return a.astype(np.int64)
    want = shape + (2,)
    if a.dtype.kind not in "iuf":
        raise ValidationError(
            f"{what} must be real numbers of shape {want}, got {actions!r} (dtype {a.dtype})"
        )
    if a.shape != want:
        raise ValidationError(f"{what} must have shape {want}, got {a.shape}")
    a = a.astype(np.float64)
    # min/max are NaN where a value is: one comparison catches both
    if not (a.min() >= -1.0 and a.max() <= 1.0):
        # name the first offending action (a row of a batch) and component, on one line
        finite = bool(np.all(np.isfinite(a)))
        pos = tuple(np.argwhere(~(np.abs(a) <= 1.0))[0])
        name = "action" if shape == () else f"actions[{pos[0]}]"
        row = a if shape == () else a[pos[0]]
        v = float(a[pos])
        if not finite:
            raise ValidationError(
                f"{name}={row.tolist()} contains non-finite values ({v!r}); allowed [-1, 1]"
            )
        raise ValidationError(
            f"{name}={row.tolist()} is outside the action space (component {pos[-1]} = "
            f"{v!r}); allowed [-1, 1]"
        )
    return a


@dataclass
class Response:
    """What the bearing does over one operating interval (per unit, per step).

    Attributes
    ----------
    wear_rate : float
        Cycle-mean wear volume rate of the table's (or simulator's) wear law, K = 7e-3 on
        the default preset's 186 HV, before the v1 rescaling [m^3/s].
    hmin : float
        Minimum film thickness over the cycle [m].
    hmin_shell_deg : float
        Shell angle of the minimum film [deg].
    eccentricity : float
        Eccentricity ratio at the minimum film [-].
    features : ndarray (N_FEATURES,)
        Envelope features in FEATURE_NAMES order.
    se_profile : ndarray
        Cycle-averaged squared envelope against crank angle (for rendering).
    signal : ndarray or None
        Raw vibration window (``obs_mode="signal"``).
    mean_speed_rpm, mean_brake_torque : float
        Measured operating point.
    state_end : ndarray or None
        Coupled state at the end of the cycle (warm start of the next step).
    """

    wear_rate: float
    hmin: float
    hmin_shell_deg: float
    eccentricity: float
    features: np.ndarray
    se_profile: np.ndarray
    signal: np.ndarray | None = None
    mean_speed_rpm: float = float("nan")
    mean_brake_torque: float = float("nan")
    state_end: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


SE_PROFILE_POINTS = 128

#: Lead of the full fidelity's warm start [deg]: each step integrates from 180 deg before
#: its cycle, from the previous step's state there. Against a cold start with 3 warm-up
#: cycles at rtol 1e-6, after set-point changes between 1500/50 and 3000/110 (100-470 um,
#: measured with stepping to every output at rtol 1e-3): wear rate within 0.7 %, bearing
#: force within 1.3 % of its peak (6.5 % at 2000 rpm / 50 N m / 470 um, where a warm-up
#: cycle gave 8 %), as close as a full warm-up cycle.
WARM_LEAD_DEG = 180.0


def se_profile(profile) -> np.ndarray:
    """The observation's cycle-averaged squared envelope against crank angle, in
    :data:`SE_PROFILE_POINTS` bins (means of the 512-point profile that
    :func:`simulator.vibration.monitoring.observe` returns) [(m/s^2)^2]."""
    prof = np.asarray(profile, dtype=np.float64)
    return prof.reshape(SE_PROFILE_POINTS, -1).mean(axis=1)


def unit_params_to_sim(unit: UnitParams, clearance: float, base=None, rtol: float = 3e-4):
    """SimulationParams of a unit at its current (equivalent round-bore) clearance.

    The environment's full fidelity integrates at ``rtol`` 3e-4 with dense output
    (``solver.dense_output``: steps set by the error control, outputs interpolated).
    With its warm start (``WARM_LEAD_DEG``), against a cold start with 3 warm-up cycles
    at rtol 1e-6 (300 and 470 um; 1500/50, 2250/80, 3000/110): wear rate within +1.3 %,
    h_min within 0.1 % (measured). Dense output at rtol 1e-3 would be faster still but
    reads h_min up to 0.5 % low, and the wear rate, exponential in h_min, up to 8 % high;
    stepping to every output at rtol 1e-3 is as accurate as dense at 3e-4 and slower.
    """
    from simulator.params import default_preset

    base = base or default_preset()
    return base.with_(
        bearing__clearance=clearance,
        bearing__viscosity=unit.viscosity,
        surface__roughness=unit.roughness,
        surface__wear_coefficient=base.surface.wear_coefficient * unit.wear_multiplier,
        solver__rtol=rtol,
        solver__dense_output=True,
    )


def full_response(
    unit: UnitParams,
    clearance: float,
    speed_rpm: float,
    load_nm: float,
    rng: np.random.Generator,
    structure,
    band,
    physics: EnvPhysics,
    *,
    state: np.ndarray | None = None,
    want_signal: bool = False,
    base=None,
) -> Response:
    """Run the simulator, the wear law and the vibration synthesis for one step."""
    from simulator.bearing.wear import mixed_wear_rate
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint
    from simulator.vibration.monitoring import observe

    params = unit_params_to_sim(unit, clearance, base)
    op = OperatingPoint(speed_rpm, load_nm)
    if state is not None:
        # warm start from the previous step's state WARM_LEAD_DEG before the end of its
        # cycle: the knock happens just after the firing TDC that opens the cycle, so a new
        # set-point must settle before the reported cycle; it does within about 60 deg
        # (simulate's lead_deg), so 1.25 cycles replace a warm-up cycle plus the cycle
        res = simulate(
            op, params.with_(solver__warmup_cycles=0), initial_state=state, lead_deg=WARM_LEAD_DEG
        )
    else:
        res = simulate(op, params)
    feats, sig, prof = observe(
        res,
        structure,
        rng,
        band=band,
        n_cycles=physics.n_cycles,
        fs=physics.fs,
        return_signal=True,
        return_profile=True,
    )
    vec = np.array([feats[k] for k in FEATURE_NAMES], dtype=np.float64)
    i = int(np.argmin(res.hmin))
    signal = None
    if want_signal:
        x = np.asarray(sig.x, dtype=np.float32)
        n = physics.signal_samples
        signal = np.zeros(n, dtype=np.float32)
        signal[: min(n, x.size)] = x[:n]
    return Response(
        wear_rate=mixed_wear_rate(res),
        hmin=min(float(res.hmin.min()), res.h_min_fine),
        hmin_shell_deg=float(res.hmin_shell_deg[i]),
        eccentricity=float(res.eccentricity[i]),
        features=vec,
        se_profile=se_profile(prof),
        signal=signal,
        mean_speed_rpm=res.mean_speed_rpm,
        mean_brake_torque=res.mean_brake_torque,
        state_end=res.state_at(720.0 - WARM_LEAD_DEG),
    )
