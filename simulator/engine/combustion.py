"""Cylinder volume, Wiebe burn rate and first-law cylinder pressure (seed eqs 1-3).

Crank angle ``theta`` is measured from the cylinder's own firing TDC. The closed part of
the cycle runs from inlet-valve closure at BDC (-180 deg) to exhaust-valve opening; the
first-law equation (eq 1) with constant ``gamma`` and no wall heat transfer,

    dP/dtheta = (gamma - 1)/V dQ/dtheta - gamma P/V dV/dtheta,

is linear in P and Q, so with the integrating factor V^gamma it integrates exactly:

    P V^gamma = p_ivc V_ivc^gamma + (gamma - 1) int V^(gamma-1) dQ/dtheta dtheta.

The charge is stoichiometric (the SI engine is throttled), so the trapped air mass and
therefore the intake pressure scale with the fuel mass: the whole pressure trace, and the
indicated work, is proportional to the fuel mass per cycle. That makes the calibration to
a requested brake torque a closed form (:func:`calibrate_pressure`).

References
----------
Heywood, J. B. (1988). Internal Combustion Engine Fundamentals. McGraw-Hill, ch. 9.
Wiebe, I. I. (1970). Brennverlauf und Kreisprozess von Verbrennungsmotoren. VEB Verlag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from simulator._validation import check_range
from simulator.params import CombustionParams, EngineParams, FrictionParams, OperatingPoint

__all__ = [
    "R_AIR",
    "cylinder_volume",
    "wiebe_fraction",
    "wiebe_rate",
    "CylinderPressure",
    "friction_torque",
    "pressure_trace",
    "calibrate_pressure",
]


#: Specific gas constant of air [J/(kg K)].
R_AIR = 287.05


#: Highest intake pressure a calibration may ask for [Pa]: wide-open throttle of a
#: naturally aspirated engine (ambient plus a little ram effect).
MAX_INTAKE_PRESSURE = 1.05e5


#: Grid resolution of the tabulated pressure trace [deg].
TABLE_STEP_DEG = 0.1


def cylinder_volume(theta, engine: EngineParams):
    """Cylinder volume and its crank-angle derivative on the slider-crank.

    Parameters
    ----------
    theta : array_like
        Crank angle from the cylinder's TDC [rad].
    engine : EngineParams
        Geometry (bore, crank radius, rod length, compression ratio).

    Returns
    -------
    V, dV : ndarray
        Volume [m^3] and dV/dtheta [m^3/rad].
    """
    th = np.asarray(theta, dtype=float)
    R, b = engine.crank_radius, engine.rod_length
    A = engine.piston_area
    vc = engine.displacement_cyl / (engine.compression_ratio - 1.0)
    s = np.sqrt(b**2 - (R * np.sin(th)) ** 2)
    y = R * np.cos(th) + s  # piston pin height above the crank centre
    dy = -R * np.sin(th) - R**2 * np.sin(th) * np.cos(th) / s
    V = vc + A * (R + b - y)
    return V, -A * dy


def wiebe_fraction(theta_deg, start_deg, duration_deg, a=6.908, m=2.0):
    """Wiebe mass fraction burned x(theta) (integral of seed eq 2, with start of combustion).

    ``x = 1 - exp(-a ((theta - theta_0)/theta_d)^(m+1))`` for theta >= theta_0, else 0.

    Parameters
    ----------
    theta_deg : array_like
        Crank angle from firing TDC [deg].
    start_deg, duration_deg : float
        Start of combustion theta_0 and duration theta_d [deg].
    a, m : float
        Wiebe efficiency and form parameters [-].
    """
    z = np.clip((np.asarray(theta_deg, dtype=float) - start_deg) / duration_deg, 0.0, None)
    return 1.0 - np.exp(-a * z ** (m + 1.0))


def wiebe_rate(theta_deg, start_deg, duration_deg, a=6.908, m=2.0):
    """Wiebe burn rate dx/dtheta [1/deg] (seed eq 2 with (theta - theta_0)/theta_d)."""
    z = np.clip((np.asarray(theta_deg, dtype=float) - start_deg) / duration_deg, 0.0, None)
    return a * (m + 1.0) / duration_deg * z**m * np.exp(-a * z ** (m + 1.0))


def friction_torque(omega, friction: FrictionParams, engine: EngineParams):
    """Friction-and-pumping torque of seed eq 7 [N m], opposing rotation.

    Parameters
    ----------
    omega : array_like
        Crank speed [rad/s].
    """
    w = np.asarray(omega, dtype=float)
    n = w * 30.0 / math.pi
    vd_cm3 = engine.displacement * 1e6
    return friction.c0 + w * (friction.c1 * n - friction.c2) * vd_cm3


@dataclass(frozen=True)
class CylinderPressure:
    """Tabulated pressure of one cylinder over its 720 deg cycle.

    Attributes
    ----------
    theta : ndarray
        Uniform grid over [0, 4 pi) from firing TDC [rad].
    p : ndarray
        Absolute cylinder pressure [Pa].
    fuel_mass : float
        Fuel burned per cycle [kg].
    p_intake : float
        Pressure at inlet-valve closure [Pa] (the throttled manifold pressure).
    work : float
        Indicated work per cycle, closed integral of p dV [J].
    """

    theta: np.ndarray
    p: np.ndarray
    fuel_mass: float
    p_intake: float
    work: float

    @property
    def peak(self) -> float:
        """Peak pressure [Pa]."""
        return float(self.p.max())

    @property
    def peak_deg(self) -> float:
        """Crank angle of peak pressure after firing TDC [deg]."""
        d = float(np.degrees(self.theta[int(np.argmax(self.p))]))
        return d if d < 360.0 else d - 720.0

    def imep(self, engine: EngineParams) -> float:
        """Indicated mean effective pressure [Pa]."""
        return self.work / engine.displacement_cyl


@lru_cache(maxsize=64)
def _unit_trace(engine: EngineParams, comb: CombustionParams, step_deg: float):
    """Pressure trace for 1 kg of fuel (everything scales linearly with fuel mass).

    Cached per (engine, combustion, step): the parameter dataclasses are frozen and
    hashable; the returned arrays are read-only.
    """
    n = int(round(720.0 / step_deg))
    deg = np.arange(n) * step_deg  # 0 .. 720 from firing TDC
    # closed cycle on the unwrapped angle -180 .. 360 so that IVC (BDC) starts it
    d_unw = np.where(deg >= 540.0, deg - 720.0, deg)
    order = np.argsort(d_unw)
    d = d_unw[order]
    th = np.radians(d)
    V, dV = cylinder_volume(th, engine)
    g = comb.gamma
    V_ivc = float(cylinder_volume(np.radians(-180.0), engine)[0])
    p_ivc = comb.air_fuel_ratio * R_AIR * comb.intake_temperature / V_ivc  # per kg fuel
    q_rate = (
        comb.combustion_efficiency
        * comb.lhv
        * wiebe_rate(d, comb.start_deg, comb.duration_deg, comb.wiebe_a, comb.wiebe_m)
    )  # J per deg per kg fuel
    integrand = (g - 1.0) * V ** (g - 1.0) * q_rate
    # cumulative trapezoid from -180 deg
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(d))))
    p_closed = (p_ivc * V_ivc**g + cum) / V**g
    # exhaust blow-down: blend to the intake pressure over 90 deg after EVO (the pumping
    # loop carries no work here; eq 7's friction-and-pumping torque accounts for it)
    evo = comb.exhaust_open_deg
    w = np.ones_like(d)
    blend = (d > evo) & (d < evo + 90.0)
    w[blend] = 0.5 * (1.0 + np.cos(math.pi * (d[blend] - evo) / 90.0))
    w[d >= evo + 90.0] = 0.0
    p = p_ivc + (p_closed - p_ivc) * w
    out = np.empty(n)
    out[order] = p
    deg.flags.writeable = False
    out.flags.writeable = False
    w1 = _cycle_work(np.radians(deg), out, engine)
    return deg, out, p_ivc, w1


def _cycle_work(theta_rad, p, engine: EngineParams) -> float:
    """Closed integral of p dV over one periodic 720 deg cycle [J]."""
    _, dV = cylinder_volume(theta_rad, engine)
    f = p * dV
    dth = theta_rad[1] - theta_rad[0]
    return float(np.sum(f) * dth)  # periodic trapezoid = rectangle rule


def pressure_trace(
    fuel_mass: float, engine: EngineParams, comb: CombustionParams, step_deg=TABLE_STEP_DEG
) -> CylinderPressure:
    """Cylinder pressure over one cycle for a given fuel mass per cycle.

    Parameters
    ----------
    fuel_mass : float
        Fuel burned per cycle and cylinder [kg].
    engine, comb : EngineParams, CombustionParams
        Geometry and combustion model.
    step_deg : float
        Table resolution [deg].
    """
    check_range("fuel_mass", fuel_mass, 0.0, 1e-3, unit="kg")
    deg, p1, pivc1, _ = _unit_trace(engine, comb, step_deg)
    th = np.radians(deg)
    p = p1 * fuel_mass
    return CylinderPressure(th, p, fuel_mass, pivc1 * fuel_mass, _cycle_work(th, p, engine))


def calibrate_pressure(
    op: OperatingPoint,
    engine: EngineParams,
    comb: CombustionParams,
    friction: FrictionParams,
    step_deg=TABLE_STEP_DEG,
) -> CylinderPressure:
    """Pressure trace whose indicated torque balances load plus friction at the set speed.

    Mean indicated torque of the four cylinders is ``4 W / (4 pi)``; it must equal
    ``load_nm + T_fric(omega_set)`` (eq 7). Since W is proportional to the fuel mass the
    fuel follows in closed form. Inertia torques average to zero over a cycle.
    """
    deg, p1, pivc1, w1 = _unit_trace(engine, comb, step_deg)  # w1: J per kg fuel
    th = np.radians(deg)
    t_ind = op.load_nm + float(friction_torque(op.omega, friction, engine))
    w_req = t_ind * 4.0 * math.pi / 4.0
    m = max(w_req / w1, 0.0)
    if pivc1 * m > MAX_INTAKE_PRESSURE:
        raise ValueError(
            f"load_nm={op.load_nm} at speed_rpm={op.speed_rpm} needs an intake pressure of "
            f"{pivc1 * m / 1e5:.2f} bar (indicated torque {t_ind:.1f} N m including eq 7 "
            f"friction), above the naturally aspirated limit of {MAX_INTAKE_PRESSURE / 1e5:.2f} "
            f"bar: lower the load or the speed"
        )
    return CylinderPressure(th, p1 * m, m, pivc1 * m, w1 * m)
