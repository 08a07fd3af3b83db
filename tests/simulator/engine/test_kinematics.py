"""Slider-crank kinematics and the piston-rod equations (seed eqs 4-5, Table II)."""

import math

import numpy as np
import pytest

from simulator.engine.kinematics import (
    pin_kinematics,
    rigid_bearing_load,
    rigid_crank_terms,
    rigid_rod_state,
    rod_acceleration,
    rod_mass_matrix,
    slider_crank,
)
from simulator.params import EngineParams

E = EngineParams()
ARGS = (
    E.crank_radius,
    E.rod_length,
    E.rod_com / E.rod_length,
    E.piston_mass,
    E.rod_mass,
    E.rod_inertia,
)


@pytest.mark.parametrize("omega,expected", [(315.0, -100.3), (210.0, -66.9), (156.0, -49.7)])
def test_table2_initial_rod_angular_velocity(omega, expected):
    """Table II: phi_dot(0) = -omega R / b; the paper prints one decimal, so 0.05 rad/s."""
    k = slider_crank(0.0, omega, E.crank_radius, E.rod_length)
    assert k["phi_dot"] == pytest.approx(expected, abs=0.05)
    assert k["phi"] == pytest.approx(math.pi, abs=1e-15)


def test_table2_piston_position_at_tdc():
    """Table II: y_p(0) = R + b = 0.178 m (exact geometry, so 1e-12 m)."""
    k = slider_crank(0.0, 315.0, E.crank_radius, E.rod_length)
    assert k["y_p"] == pytest.approx(0.178, abs=1e-12)
    assert k["y_p_dot"] == pytest.approx(0.0, abs=1e-12)


def test_rod_angle_derivatives_match_finite_differences():
    """d(phi)/d(theta) and its second derivative against central differences (O(h^2) ~ 1e-8)."""
    R, b = E.crank_radius, E.rod_length
    h = 1e-5
    for th in np.linspace(0.1, 6.2, 13):
        p0, d1, d2 = rigid_rod_state(th, R, b)
        pp = rigid_rod_state(th + h, R, b)[0]
        pm = rigid_rod_state(th - h, R, b)[0]
        assert d1 == pytest.approx((pp - pm) / (2 * h), rel=1e-7, abs=1e-9)
        assert d2 == pytest.approx((pp - 2 * p0 + pm) / h**2, rel=1e-4, abs=1e-5)


def _kinetic_energy(theta, omega):
    """T of the rigid piston-rod pair at crank speed omega, from explicit body velocities."""
    R, b = E.crank_radius, E.rod_length
    b1 = E.rod_com
    k = slider_crank(theta, omega, R, b)
    phi, phid, ypd = k["phi"], k["phi_dot"], k["y_p_dot"]
    # rod mass centre at (b1 sin phi, y_p + b1 cos phi)
    vgx = b1 * np.cos(phi) * phid
    vgy = ypd - b1 * np.sin(phi) * phid
    return (
        0.5 * E.piston_mass * ypd**2
        + 0.5 * E.rod_mass * (vgx**2 + vgy**2)
        + 0.5 * E.rod_inertia * phid**2
    )


def test_equivalent_inertia_equals_kinetic_energy():
    """Lagrangian check: J(theta) omega^2 / 2 equals T computed from body velocities (eqs 4-5)."""
    w = 300.0
    for th in np.linspace(0.0, 2 * math.pi, 17):
        J, _ = rigid_crank_terms(th, w, 0.0, *ARGS)
        assert 0.5 * J * w**2 == pytest.approx(_kinetic_energy(th, w), rel=1e-12)


def test_pin_power_equals_rate_of_kinetic_energy():
    """Work-energy theorem at constant crank speed without gas: F_b . v_pin = dT/dt.

    Checks the mass matrix, its derivatives and the rigid load together; the central
    difference in time is O(h^2) with h = 1e-6 s, so 1e-6 relative.
    """
    w = 314.0
    h = 1e-6
    for th in np.linspace(0.2, 6.0, 9):
        Fx, Fy = rigid_bearing_load(th, w, 0.0, 0.0, *ARGS)
        _, _, dx, dy, _, _ = pin_kinematics(th, E.crank_radius)
        power = Fx * dx * w + Fy * dy * w
        dT = (_kinetic_energy(th + w * h, w) - _kinetic_energy(th - w * h, w)) / (2 * h)
        assert power == pytest.approx(dT, rel=1e-6, abs=1e-3)


def test_rod_acceleration_inverts_rigid_load():
    """rod_acceleration(F_rigid) returns the pin acceleration of the ideal joint (exact)."""
    w, wd, fg = 250.0, 1500.0, 2.0e4
    for th in np.linspace(0.0, 6.0, 7):
        Fx, Fy = rigid_bearing_load(th, w, wd, fg, *ARGS)
        xj, yj, dx, dy, ddx, ddy = pin_kinematics(th, E.crank_radius)
        ax, ay = rod_acceleration(xj, dx * w, Fx, Fy, fg, *ARGS[1:])
        assert ax == pytest.approx(dx * wd + ddx * w * w, rel=1e-10, abs=1e-6)
        assert ay == pytest.approx(dy * wd + ddy * w * w, rel=1e-10, abs=1e-6)


def test_gas_force_reaches_pin_at_tdc():
    """At TDC at rest the gas force passes straight down the rod: F_b = (0, F_gas)."""
    Fx, Fy = rigid_bearing_load(0.0, 0.0, 0.0, 1.0e4, *ARGS)
    assert Fx == pytest.approx(0.0, abs=1e-9)
    assert Fy == pytest.approx(1.0e4, rel=1e-12)


def test_mass_matrix_is_positive_definite_and_twins_agree():
    """M(u) is SPD over the stroke, and the compiled kernel equals its Python twin."""
    for u in np.linspace(-0.043, 0.043, 9):
        m = rod_mass_matrix(u, *ARGS[1:])
        assert m == pytest.approx(rod_mass_matrix.py_func(u, *ARGS[1:]), rel=1e-14)
        Muu, Muv, Mvv = m[:3]
        assert Muu > 0 and Muu * Mvv - Muv**2 > 0
