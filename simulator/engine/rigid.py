"""The rigid four-cylinder engine: crank speed by RK4 in crank angle.

In Booker's mobility method the journal orbit does not feed back on the crank, so the
crank speed, the controller state and the big-end load of the rigid slider-crank are
computed first (:func:`rigid_engine_cycle`) and tabulated; :func:`_initial_speed` finds
the crank speed at theta = 0 that makes the cycle-mean speed equal the set-point (used
by both dynamics).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from simulator import layout as ix
from simulator.engine.crank import _crank_kin, friction, gas_pressure, load_torque
from simulator.engine.kinematics import pin_kinematics, rigid_bearing_load


@njit(cache=True)
def rigid_grid(theta0, h, n, P, table):
    """Theta-only terms of the rigid four-cylinder engine on an RK4 grid.

    Rows ``k = 0..2n`` at ``theta0 + k h/2`` (the nodes and midpoints of ``n`` RK4
    steps of ``h``); columns J (all four cylinders) [kg m^2], Qgas [N m], Qvel [kg m^2]
    (``Q0 = Qgas + Qvel w^2``). The RK4 loops below read them instead of re-evaluating
    the kinematics at the same angles.
    """
    G = np.empty((2 * n + 1, 3))
    for k in range(2 * n + 1):
        theta = theta0 + 0.5 * h * k
        Jo = 0.0
        Qg = 0.0
        Qv = 0.0
        for c in range(4):
            th = theta - P[ix.TDC0 + c]
            fg = (gas_pressure(th, table) - P[ix.P_CRANKCASE]) * P[ix.A_PISTON]
            Jk, qv, qg = _crank_kin(math.sin(th), math.cos(th), P)
            Jo += Jk
            Qg += qg * fg
            Qv += qv
        G[k, 0] = Jo
        G[k, 1] = Qg
        G[k, 2] = Qv
    return G


@njit(cache=True)
def _rigid_acc(G, k, w, z, P):
    """Crank acceleration of the rigid four-cylinder engine at grid row k of
    :func:`rigid_grid` [rad/s^2]."""
    return (G[k, 1] + G[k, 2] * w * w - friction(w, P) - load_torque(w, z, P)) / (
        P[ix.I_CRANK] + G[k, 0]
    )


@njit(cache=True)
def _rigid_rk4_step(G, k, w, z, h, a1, P):
    """One RK4 step of (theta_dot, z, t) in crank angle from grid row 2k; ``a1`` is the
    crank acceleration at the step start. Returns (w, z, dt)."""
    a1 = a1 / w
    b1 = (w - P[ix.OMEGA_SET]) / w
    c1 = 1.0 / w
    w2 = w + 0.5 * h * a1
    z2 = z + 0.5 * h * b1
    a2 = _rigid_acc(G, 2 * k + 1, w2, z2, P) / w2
    b2 = (w2 - P[ix.OMEGA_SET]) / w2
    c2 = 1.0 / w2
    w3 = w + 0.5 * h * a2
    z3 = z + 0.5 * h * b2
    a3 = _rigid_acc(G, 2 * k + 1, w3, z3, P) / w3
    b3 = (w3 - P[ix.OMEGA_SET]) / w3
    c3 = 1.0 / w3
    w4 = w + h * a3
    z4 = z + h * b3
    a4 = _rigid_acc(G, 2 * k + 2, w4, z4, P) / w4
    b4 = (w4 - P[ix.OMEGA_SET]) / w4
    c4 = 1.0 / w4
    return (
        w + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4),
        z + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4),
        h / 6.0 * (c1 + 2 * c2 + 2 * c3 + c4),
    )


@njit(cache=True)
def rigid_speed_grid(w0, z0, h, n, G, P):
    """RK4 of the rigid engine's crank speed over the ``n`` steps of a
    :func:`rigid_grid`; returns (w_end, z_end, t_end)."""
    w = w0
    z = z0
    t = 0.0
    for k in range(n):
        w, z, dt = _rigid_rk4_step(G, k, w, z, h, _rigid_acc(G, 2 * k, w, z, P), P)
        t += dt
    return w, z, t


@njit(cache=True)
def rigid_engine_cycle_grid(theta0, w0, z0, n, P, table, G):
    """:func:`rigid_engine_cycle` on a precomputed :func:`rigid_grid` (h = 4 pi / n)."""
    T = np.empty((n + 1, 8))
    h = 4.0 * math.pi / n
    w = w0
    z = z0
    t = 0.0
    for k in range(n + 1):
        th = theta0 + h * k
        wd = _rigid_acc(G, 2 * k, w, z, P)
        fg = (gas_pressure(th, table) - P[ix.P_CRANKCASE]) * P[ix.A_PISTON]
        Fx, Fy = rigid_bearing_load(
            th,
            w,
            wd,
            fg,
            P[ix.CRANK_R],
            P[ix.ROD_B],
            P[ix.ROD_BETA],
            P[ix.M_PISTON],
            P[ix.M_ROD],
            P[ix.I_ROD],
        )
        xj, yj, dxj, dyj, ddxj, ddyj = pin_kinematics(th, P[ix.CRANK_R])
        s = math.sqrt(P[ix.ROD_B] * P[ix.ROD_B] - xj * xj)
        T[k, 0] = th
        T[k, 1] = w
        T[k, 2] = wd
        T[k, 3] = Fx
        T[k, 4] = Fy
        T[k, 5] = -(dxj * w) / s
        T[k, 6] = t
        T[k, 7] = z
        if k == n:
            break
        w, z, dt = _rigid_rk4_step(G, k, w, z, h, wd, P)
        t += dt
    return T, z


@njit(cache=True)
def rigid_engine_cycle(theta0, w0, z0, n, P, table):
    """Rigid four-cylinder engine over one 720 deg cycle, RK4 on ``n`` uniform steps.

    In the mobility method the journal orbit does not feed back on the crank, so the crank
    speed and the big-end load are computed first and tabulated.

    Returns
    -------
    T : ndarray (n + 1, 8)
        Columns: theta [rad], theta_dot [rad/s], theta_ddot [rad/s^2], load on the rod
        at the big end F_bx, F_by [N], rod angular velocity phi_dot [rad/s], time [s],
        controller integral z [rad].
    z_end : float
        Controller integral at the end of the cycle.
    """
    G = rigid_grid(theta0, 4.0 * math.pi / n, n, P, table)
    return rigid_engine_cycle_grid(theta0, w0, z0, n, P, table, G)


def _initial_speed(P, table, omega, points=360, grid=None):
    """Crank speed at theta = 0 that makes the rigid engine's cycle-mean speed omega.

    The mean over a cycle shifts one-for-one with the initial speed (to first order), so
    one correction brings it within 1e-5 of the set-point; a second makes sure.
    ``grid`` is the :func:`~simulator.engine.rigid.rigid_grid` of ``points`` steps from 0
    (built here when omitted: the theta-only terms are evaluated once for all passes).
    """
    h = 4.0 * math.pi / points
    G = rigid_grid(0.0, h, points, P, table) if grid is None else grid
    w0 = omega
    for _ in range(3):
        _, _, t = rigid_speed_grid(w0, 0.0, h, points, G, P)
        wmean = 4.0 * math.pi / t
        w0 += omega - wmean
        if abs(omega - wmean) < 1e-6 * omega:
            break
    return w0
