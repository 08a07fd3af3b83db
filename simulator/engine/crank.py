"""Crank torque balance of the four-cylinder engine: the terms that depend on the crank
angle alone.

Cylinder pressure from its periodic table, the seed paper's eq 7 friction-and-pumping
torque, the dynamometer (PI speed controller) torque, and each ideal cylinder's
equivalent inertia, velocity coefficient and gas lever from the slider-crank mass matrix
(:mod:`simulator.engine.kinematics`), with their crank-angle derivatives for the coupled
Jacobian. All compiled with numba; they read the flat parameter vector of
:mod:`simulator.layout`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from simulator import layout as ix
from simulator.engine.kinematics import rod_mass_matrix

FOUR_PI = 4.0 * math.pi


@njit(cache=True)
def gas_pressure(theta_local, table):
    """Cylinder pressure from a uniform periodic table over [0, 4 pi) [Pa]."""
    n = table.shape[0]
    x = (theta_local % FOUR_PI) / FOUR_PI * n
    i = int(x)
    f = x - i
    if i >= n:
        i = n - 1
    j = i + 1
    if j >= n:
        j = 0
    return table[i] * (1.0 - f) + table[j] * f


@njit(cache=True)
def friction(omega, P):
    """Seed eq 7 friction-and-pumping torque [N m]."""
    n = omega * 30.0 / math.pi
    return P[ix.FR_C0] + omega * (P[ix.FR_C1] * n - P[ix.FR_C2]) * P[ix.VD_CM3]


@njit(cache=True)
def load_torque(omega, z, P):
    """Dynamometer torque: set-point plus PI correction [N m]."""
    return P[ix.T_SET] + P[ix.KP] * (omega - P[ix.OMEGA_SET]) + P[ix.KI] * z


@njit(cache=True)
def _crank_kin(st, ct, P):
    """Kinematic factors of one ideal cylinder at sin/cos of its own crank angle.

    The same terms as :func:`simulator.engine.kinematics.rigid_crank_terms`, split so that
    ``Q0 = qg F_gas + qv theta_dot^2`` (the generalized force is linear in the gas
    force and quadratic in the speed) and evaluated with one mass matrix.

    Returns
    -------
    J : float
        Equivalent inertia [kg m^2].
    qv : float
        Velocity coefficient of Q0 [kg m^2].
    qg : float
        Gas lever: Q0 per unit gas force [m].
    """
    R = P[ix.CRANK_R]
    xj = R * st
    dxj = R * ct
    dyj = -R * st
    ddxj = -R * st
    ddyj = -R * ct
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(
        xj, P[ix.ROD_B], P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    J = (Muu * dxj + Muv * dyj) * dxj + (Muv * dxj + Mvv * dyj) * dyj
    gx = Muu * ddxj + Muv * ddyj + 0.5 * dMuu * dxj * dxj
    gy = Muv * ddxj + Mvv * ddyj + dMuv * dxj * dxj
    return J, -(gx * dxj + gy * dyj), -(s1 * dxj + dyj)


@njit(cache=True)
def _crank_kin_d(st, ct, P):
    """:func:`_crank_kin` and the derivatives of (J, qv, qg) in the cylinder's angle."""
    R = P[ix.CRANK_R]
    b = P[ix.ROD_B]
    xj = R * st
    dxj = R * ct
    dyj = -R * st
    ddxj = -R * st
    ddyj = -R * ct
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(
        xj, b, P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    ob = 1.0 - P[ix.ROD_BETA]
    A = P[ix.M_PISTON] + P[ix.M_ROD] * ob * ob
    Cm = P[ix.M_PISTON] + P[ix.M_ROD] * ob
    s2 = -(b * b) / (s * s * s)
    s4 = s * s * s * s
    s3 = 3.0 * b * b * s1 / s4
    d2Muu = 2.0 * A * (s2 * s2 + s1 * s3) - 2.0 * P[ix.I_ROD] * (
        s2 / (s * s * s) - 3.0 * s1 * s1 / s4
    )
    d2Muv = Cm * s3
    J = (Muu * dxj + Muv * dyj) * dxj + (Muv * dxj + Mvv * dyj) * dyj
    gx = Muu * ddxj + Muv * ddyj + 0.5 * dMuu * dxj * dxj
    gy = Muv * ddxj + Mvv * ddyj + dMuv * dxj * dxj
    Jp = (
        dMuu * dxj * dxj * dxj
        + 2.0 * Muu * dxj * ddxj
        + 2.0 * dMuv * dxj * dxj * dyj
        + 2.0 * Muv * (ddxj * dyj + dxj * ddyj)
        + 2.0 * Mvv * dyj * ddyj
    )
    gxp = (
        2.0 * dMuu * dxj * ddxj
        - Muu * dxj
        + dMuv * dxj * ddyj
        - Muv * dyj
        + 0.5 * d2Muu * dxj * dxj * dxj
    )
    gyp = 3.0 * dMuv * dxj * ddxj - Muv * dxj - Mvv * dyj + d2Muv * dxj * dxj * dxj
    qv = -(gx * dxj + gy * dyj)
    qvp = -(gxp * dxj + gx * ddxj + gyp * dyj + gy * ddyj)
    qg = -(s1 * dxj + dyj)
    qgp = -(s2 * dxj * dxj + s1 * ddxj + ddyj)
    return J, qv, qg, Jp, qvp, qgp


@njit(cache=True)
def theta_context(theta, P, table, cs, use_cs):
    """Everything in the coupled right-hand side that depends on theta alone.

    Parameters
    ----------
    cs : ndarray (8,)
        ``cos, sin`` of each cylinder's TDC angle ``P[TDC0 : TDC0 + 4]``, used when ``use_cs``
        (angle addition instead of three more sin/cos pairs; equal to rounding).

    Returns
    -------
    tuple
        ``(xj, dxj, dyj, ddxj, ddyj, F_gas, J_o, Qgas_o, Qvel_o)``: monitored pin
        kinematics, its gas force [N], and the other cylinders' inertia [kg m^2], gas
        torque [N m] and velocity coefficient [kg m^2] (``Q0 = Qgas + Qvel w^2``).
    """
    st = math.sin(theta)
    ct = math.cos(theta)
    R = P[ix.CRANK_R]
    fg = (gas_pressure(theta, table) - P[ix.P_CRANKCASE]) * P[ix.A_PISTON]
    Jo = 0.0
    Qg = 0.0
    Qv = 0.0
    kmon = int(P[ix.K_MON])
    for k in range(4):
        if k == kmon:
            continue
        th = theta - P[ix.TDC0 + k]
        if use_cs:
            sk = st * cs[2 * k] - ct * cs[2 * k + 1]
            ck = ct * cs[2 * k] + st * cs[2 * k + 1]
        else:
            sk = math.sin(th)
            ck = math.cos(th)
        Jk, qv, qg = _crank_kin(sk, ck, P)
        Jo += Jk
        Qv += qv
        Qg += qg * ((gas_pressure(th, table) - P[ix.P_CRANKCASE]) * P[ix.A_PISTON])
    return R * st, R * ct, -R * st, -R * st, -R * ct, fg, Jo, Qg, Qv


@njit(cache=True)
def _gas_d(theta_local, table):
    """:func:`gas_pressure` and its theta-derivative (slope of the table segment)."""
    n = table.shape[0]
    x = (theta_local % FOUR_PI) / FOUR_PI * n
    i = int(x)
    f = x - i
    if i >= n:
        i = n - 1
    j = i + 1
    if j >= n:
        j = 0
    return table[i] * (1.0 - f) + table[j] * f, (table[j] - table[i]) * (n / FOUR_PI)


@njit(cache=True)
def theta_context_d(theta, P, table, cs):
    """:func:`theta_context` (angle addition) and its theta-derivative, analytic.

    Returns
    -------
    ctx, dctx : tuple
        The nine theta-only terms and their d/dtheta (the gas forces' derivative is the
        slope of the pressure table's segment, as a difference would give).
    """
    st = math.sin(theta)
    ct = math.cos(theta)
    R = P[ix.CRANK_R]
    p, dp = _gas_d(theta, table)
    fg = (p - P[ix.P_CRANKCASE]) * P[ix.A_PISTON]
    dfg = dp * P[ix.A_PISTON]
    Jo = 0.0
    Qg = 0.0
    Qv = 0.0
    dJo = 0.0
    dQg = 0.0
    dQv = 0.0
    kmon = int(P[ix.K_MON])
    for k in range(4):
        if k == kmon:
            continue
        sk = st * cs[2 * k] - ct * cs[2 * k + 1]
        ck = ct * cs[2 * k] + st * cs[2 * k + 1]
        Jk, qv, qg, Jp, qvp, qgp = _crank_kin_d(sk, ck, P)
        pk, dpk = _gas_d(theta - P[ix.TDC0 + k], table)
        fk = (pk - P[ix.P_CRANKCASE]) * P[ix.A_PISTON]
        Jo += Jk
        Qv += qv
        Qg += qg * fk
        dJo += Jp
        dQv += qvp
        dQg += qgp * fk + qg * dpk * P[ix.A_PISTON]
    ctx = (R * st, R * ct, -R * st, -R * st, -R * ct, fg, Jo, Qg, Qv)
    dctx = (R * ct, -R * st, -R * ct, -R * ct, R * st, dfg, dJo, dQg, dQv)
    return ctx, dctx


def tdc_cos_sin(P):
    """``[cos tdc_0, sin tdc_0, ...]`` of the four cylinders for :func:`theta_context`."""
    t = np.asarray(P[ix.TDC0 : ix.TDC0 + 4], dtype=float)
    return np.ascontiguousarray(np.column_stack((np.cos(t), np.sin(t))).ravel())


@njit(cache=True)
def gas_pressure_array(theta, table):
    """:func:`gas_pressure` over an array of crank angles [Pa]."""
    out = np.empty(theta.shape[0])
    for i in range(theta.shape[0]):
        out[i] = gas_pressure(theta[i], table)
    return out
