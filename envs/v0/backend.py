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
from dataclasses import dataclass

import numpy as np

from simulator._validation import check_range
from simulator.vibration.features import FEATURE_NAMES

# the response of one step (full simulator or table) is v1's, unchanged since v0
from ..backend import (  # noqa: F401 - re-exported for v0's modules
    SE_PROFILE_POINTS,
    WARM_LEAD_DEG,
    Response,
    full_response,
    se_profile,
    unit_params_to_sim,
)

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
        Operating hours of one step [h].
    wear_acceleration : float
        Extra time-compression factor of wear [-]: one step wears the bearing as
        ``wear_acceleration * hours_per_step`` hours at the model's wear law would. The law
        itself is already accelerated: its Archard coefficient K = 7e-3 (the paper's) is
        that of severe wear, about 7000 times the K ~ 1e-6 of a boundary-lubricated
        bearing alloy in service (Archard & Hirst 1956, Proc. R. Soc. A 236:397), so one
        1-hour step stands for roughly 7000 service hours of wear. Default 1.
    clearance_limit_ratio : float
        Failure when the clearance reaches this multiple of the unit's initial one [-]
        (the paper's 4x worn case).
    seizure_hmin : float
        Failure when the minimum film falls below this [m] (film collapse).
    failure_penalty_kwh : float
        Reward penalty at failure [kWh].
    n_cycles : int
        Engine cycles in each vibration window.
    fs : float
        Accelerometer sampling rate [Hz].
    signal_samples : int
        Length of the ``signal`` observation (samples from the window start).
    """

    speed_range_rpm: tuple = (1500.0, 3000.0)
    load_range_nm: tuple = (50.0, 110.0)
    hours_per_step: float = 1.0
    wear_acceleration: float = 1.0
    clearance_limit_ratio: float = 4.0
    seizure_hmin: float = 0.2e-6
    failure_penalty_kwh: float = 1000.0
    n_cycles: int = 16
    fs: float = 51200.0
    signal_samples: int = 16384

    def __post_init__(self):
        lo, hi = (float(v) for v in self.speed_range_rpm)
        check_range("speed_range_rpm[0]", lo, 500.0, 6000.0, unit="rpm")
        check_range("speed_range_rpm[1]", hi, lo, 6000.0, lo_open=True, unit="rpm")
        lo2, hi2 = (float(v) for v in self.load_range_nm)
        check_range("load_range_nm[0]", lo2, 0.0, 200.0, unit="N m")
        check_range("load_range_nm[1]", hi2, lo2, 200.0, lo_open=True, unit="N m")
        object.__setattr__(self, "speed_range_rpm", (lo, hi))
        object.__setattr__(self, "load_range_nm", (lo2, hi2))
        check_range("hours_per_step", self.hours_per_step, 0.0, 1e4, lo_open=True, unit="h")
        check_range("wear_acceleration", self.wear_acceleration, 0.0, 1e6, lo_open=True)
        check_range("clearance_limit_ratio", self.clearance_limit_ratio, 1.0, 10.0, lo_open=True)
        check_range("seizure_hmin", self.seizure_hmin, 0.0, 5e-6, unit="m")
        check_range("failure_penalty_kwh", self.failure_penalty_kwh, 0.0, 1e7, unit="kWh")
        check_range("n_cycles", self.n_cycles, 1, 256)
        check_range("fs", self.fs, 8000.0, 1e6, unit="Hz")
        check_range("signal_samples", self.signal_samples, 256, 2**22)
        object.__setattr__(self, "n_cycles", int(self.n_cycles))
        object.__setattr__(self, "signal_samples", int(self.signal_samples))

    def action_to_setpoint(self, action):
        """Map actions in [-1, 1] to (speed [rpm], load [N m]) linearly; clips first."""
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
        Multiplier on the Archard coefficient K = 7e-3 [-].
    structure_seed : int
        Seed of the unit's structural transfer function (per-unit variation).
    """

    clearance0: float
    viscosity: float
    roughness: float
    wear_multiplier: float
    structure_seed: int

    def __post_init__(self):
        check_range("clearance_um", self.clearance0 * 1e6, 30.0, 300.0, unit="um")
        check_range("viscosity_pas", self.viscosity, 0.003, 0.05, unit="Pa s")
        check_range("roughness_um", self.roughness * 1e6, 0.05, 1.0, unit="um")
        check_range("wear_multiplier", self.wear_multiplier, 0.01, 100.0)
        check_range("structure_seed", self.structure_seed, 0, 2**63 - 1)
        object.__setattr__(self, "structure_seed", int(self.structure_seed))


#: reset(options=...) keys and the UnitParams field each sets (with unit conversion).
OPTION_KEYS = {
    "clearance_um": ("clearance0", 1e-6),
    "viscosity_pas": ("viscosity", 1.0),
    "roughness_um": ("roughness", 1e-6),
    "wear_multiplier": ("wear_multiplier", 1.0),
    "structure_seed": ("structure_seed", 1),
}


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
        bad = set(options) - set(OPTION_KEYS) - {"operating_hours"}
        if bad:
            raise ValueError(
                f"unknown reset option(s) {sorted(bad)}; allowed: {sorted(OPTION_KEYS)}"
            )
        for key, (fld, scale) in OPTION_KEYS.items():
            if key in options and options[key] is not None:
                v = options[key]
                vals[fld] = int(v) if fld == "structure_seed" else float(v) * scale
    return UnitParams(**vals)
