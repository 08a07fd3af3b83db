"""Wiebe burn rate and first-law cylinder pressure (seed eqs 1-3) and eq 7 friction."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from simulator.engine.combustion import (
    calibrate_pressure,
    cylinder_volume,
    friction_torque,
    pressure_trace,
    wiebe_fraction,
    wiebe_rate,
)
from simulator.params import CombustionParams, EngineParams, FrictionParams, OperatingPoint

E = EngineParams()
C = CombustionParams()
F = FrictionParams()


def test_wiebe_rate_integrates_to_one():
    """Eq 2 with a = 6.908: the burn rate integrates to 1 (to quadrature accuracy 1e-9)."""
    total, _ = quad(lambda d: wiebe_rate(d, -15.0, 60.0), -15.0, 200.0, limit=200)
    assert total == pytest.approx(1.0, abs=1e-9)
    # 99.9 % burned at the end of the nominal duration: 1 - exp(-6.908)
    assert wiebe_fraction(45.0, -15.0, 60.0) == pytest.approx(1 - math.exp(-6.908), rel=1e-12)
    assert wiebe_fraction(-20.0, -15.0, 60.0) == 0.0


def test_volume_limits():
    """V(TDC) = V_c and V(BDC) = V_c + V_d with V_c = V_d/(r - 1) (exact geometry)."""
    vd = E.displacement_cyl
    vc = vd / (E.compression_ratio - 1)
    v0, dv0 = cylinder_volume(0.0, E)
    v180, _ = cylinder_volume(math.pi, E)
    assert v0 == pytest.approx(vc, rel=1e-12)
    assert v180 == pytest.approx(vc + vd, rel=1e-12)
    assert dv0 == pytest.approx(0.0, abs=1e-15)
    assert E.displacement * 1e6 == pytest.approx(1998, rel=2e-3)  # 3S-FE 1998 cm^3


def test_motored_compression_is_isentropic():
    """With no fuel burned the closed cycle obeys P V^gamma = const (eq 1 with dQ = 0)."""
    cp = pressure_trace(2e-5, E, C)
    deg = np.degrees(cp.theta)
    sel = (deg > 540.0) & (deg < 720.0)  # compression, before combustion starts at -15 deg
    sel &= deg < 720.0 - 16.0
    V, _ = cylinder_volume(cp.theta[sel], E)
    pv = cp.p[sel] * V**C.gamma
    assert np.ptp(pv) / pv.mean() < 1e-12


def test_first_law_residual():
    """Eq 1 residual dP/dth - [(g-1)/V dQ/dth - g P/V dV/dth] vanishes to O(h^2) (~1e-4)."""
    m = 2e-5
    cp = pressure_trace(m, E, C, step_deg=0.02)
    th = cp.theta
    deg = np.degrees(th)
    sel = (deg > 1.0) & (deg < 130.0)
    V, dV = cylinder_volume(th, E)
    dQ = (
        C.combustion_efficiency
        * C.lhv
        * m
        * wiebe_rate(deg, C.start_deg, C.duration_deg)
        * (180 / math.pi)
    )
    dP = np.gradient(cp.p, th)
    rhs = (C.gamma - 1) / V * dQ - C.gamma * cp.p / V * dV
    scale = np.abs(rhs[sel]).max()
    assert np.abs(dP[sel] - rhs[sel]).max() / scale < 1e-4


@pytest.mark.parametrize("rpm,load", [(1500, 50), (3000, 110), (2000, 0)])
def test_calibration_balances_brake_torque(rpm, load):
    """4 W / (4 pi) = T_load + T_fric(omega): the closed-form fuel calibration (1e-9)."""
    op = OperatingPoint(rpm, load)
    cp = calibrate_pressure(op, E, C, F)
    t_ind = 4 * cp.work / (4 * math.pi)
    assert t_ind == pytest.approx(load + friction_torque(op.omega, F, E), rel=1e-9)
    assert 0.0 < cp.p_intake < 1.2e5  # throttled, at most about atmospheric
    assert 5.0 < cp.peak_deg < 40.0  # peak after TDC for a -15 deg start


def test_friction_eq7_values():
    """Eq 7 read with V_d in cm^3: FMEP 0.6 bar at 1500 rpm, 3.0 bar at 3000 rpm (hand calc)."""
    for rpm, fmep_bar in ((1500, 0.635), (3000, 3.0)):
        w = rpm * math.pi / 30
        t = friction_torque(w, F, E)
        assert 4 * math.pi * t / E.displacement / 1e5 == pytest.approx(fmep_bar, rel=0.01)
