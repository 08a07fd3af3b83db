"""Right-hand side and Jacobian of the coupled engine-bearing dynamics.

The seed paper's closed loop: crank (1 dof) and piston-rod (2 dof) with the journal
free in the clearance. States, with the crank angle theta as the independent
variable: ``y = [theta_dot, ex, ey, ex_dot, ey_dot, z, t]``, e the journal centre
relative to the big-end (sleeve) centre, z the integral of the speed error of the
dynamometer controller, t time. Its Jacobian is analytic (chain rule through the
kinematics, crank and rod equations; the film's own velocity and radial derivatives,
the tangential one from rotational covariance); only the rod mass matrix's dependence
on the big-end position (and the contact force while it acts) is differenced.
:func:`coupled_accel` is the plain right-hand side of the same equations, evaluated
term by term, for the reference integrator. Parameter vector layout:
:mod:`simulator.layout`; ``docs/physics.md`` derives the equations.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from simulator import layout as ix
from simulator.bearing.contact import _asperity, _asperity_d, contact_force
from simulator.bearing.film_jacobians import squeeze_force_jac_r
from simulator.bearing.films import film_force, squeeze_force
from simulator.engine.crank import friction, load_torque, theta_context
from simulator.engine.kinematics import rod_acceleration, rod_mass_matrix


@njit(cache=True)
def _journal_kin(ctx, y, P):
    """Big-end position/velocity and the pure-squeeze velocity of the journal.

    Returns ``xb, vxb, vsx, vsy`` (the film models see ``v_s = de - wbar z x e``,
    ``wbar = (omega_j + omega_b)/2``, ``omega_j = -theta_dot``, ``omega_b = -phi_dot``).
    """
    w = y[0]
    xb = ctx[0] - y[1]
    vxb = ctx[1] * w - y[3]
    s = math.sqrt(P[ix.ROD_B] * P[ix.ROD_B] - xb * xb)
    phidot = -vxb / s
    wbar = 0.5 * (-w - phidot)
    return xb, vxb, y[3] + wbar * y[2], y[4] - wbar * y[1]


@njit(cache=True)
def film_asperity(ex, ey, vsx, vsy, P):
    """Scaled film force plus asperity force on the journal at (e, v_s) [N]."""
    fx, fy = squeeze_force(
        int(P[ix.MODEL_ID]), ex, ey, vsx, vsy, P[ix.BRG_R], P[ix.BRG_L], P[ix.BRG_C], P[ix.VISC]
    )
    ax, ay = _asperity(ex, ey, P)
    return fx * P[ix.FILM_SCALE] + ax, fy * P[ix.FILM_SCALE] + ay


@njit(cache=True)
def _accel_ctx(ctx, y, xb, vxb, gx, gy, P, out):
    """d/dt of the coupled state given the film-plus-asperity force (gx, gy).

    The contact force is added here (it depends on the journal velocity itself, not on
    v_s).
    """
    w = y[0]
    xj, dxj, dyj, ddxj, ddyj, fg, Jo, Qg, Qv = ctx
    cx, cy = contact_force(y[1], y[2], y[3], y[4], P)
    fx = gx + cx
    fy = gy + cy
    # crank torque balance (eq 6 corrected: friction and load oppose rotation)
    q_mon = fx * dxj + fy * dyj
    wdot = (q_mon + Qg + Qv * w * w - friction(w, P) - load_torque(w, y[5], P)) / (
        P[ix.I_CRANK] + Jo
    )
    # rod: force on the rod is minus the film force on the journal
    axb, ayb = rod_acceleration(
        xb, vxb, -fx, -fy, fg, P[ix.ROD_B], P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    out[0] = wdot
    out[1] = y[3]
    out[2] = y[4]
    out[3] = dxj * wdot + ddxj * w * w - axb
    out[4] = dyj * wdot + ddyj * w * w - ayb
    out[5] = w - P[ix.OMEGA_SET]
    out[6] = 1.0


@njit(cache=True)
def journal_film(ex, ey, dex, dey, omega_j, omega_b, P):
    """Film, asperity (Greenwood-Tripp, when on) and contact force on the journal [N].

    ``P[N_P:]`` is the asperity vector of :func:`simulator.bearing.contact.gt_vector`.
    """
    R, L, c, mu = P[ix.BRG_R], P[ix.BRG_L], P[ix.BRG_C], P[ix.VISC]
    fx, fy = film_force(int(P[ix.MODEL_ID]), ex, ey, dex, dey, omega_j, omega_b, R, L, c, mu)
    fx *= P[ix.FILM_SCALE]
    fy *= P[ix.FILM_SCALE]
    cx, cy = contact_force(ex, ey, dex, dey, P)
    ax, ay = _asperity(ex, ey, P)
    return fx + cx + ax, fy + cy + ay


@njit(cache=True)
def journal_film_array(ex, ey, dex, dey, omega_j, omega_b, P, fx, fy):
    """:func:`journal_film` over arrays, written into ``fx``, ``fy``."""
    for i in range(ex.shape[0]):
        fx[i], fy[i] = journal_film(ex[i], ey[i], dex[i], dey[i], omega_j[i], omega_b[i], P)


_NO_CS = np.zeros(8)


@njit(cache=True)
def coupled_accel(theta, y, P, table, out):
    """Time derivatives of the coupled model; ``out`` gets d/dt of y (length 7).

    The plain right-hand side, every term evaluated from its definition (the other
    cylinders with their own sin/cos): the reference integrator
    (:mod:`simulator.dynamics.reference`) uses it. The compiled integrator evaluates the same
    functions (:func:`theta_context`, :func:`film_asperity`, :func:`_accel_ctx`).
    """
    ctx = theta_context(theta, P, table, _NO_CS, False)
    xb, vxb, vsx, vsy = _journal_kin(ctx, y, P)
    gx, gy = film_asperity(y[1], y[2], vsx, vsy, P)
    _accel_ctx(ctx, y, xb, vxb, gx, gy, P, out)


@njit(cache=True)
def coupled_rhs(theta, y, P, table, out):
    """d y / d theta of the coupled model (divide d/dt by theta_dot)."""
    coupled_accel(theta, y, P, table, out)
    inv = 1.0 / y[0]
    for i in range(ix.N_COUPLED):
        out[i] *= inv


@njit(cache=True)
def _rhs_ctx(ctx, y, P, out):
    """d y / d theta from a :func:`theta_context` (the full right-hand side)."""
    xb, vxb, vsx, vsy = _journal_kin(ctx, y, P)
    gx, gy = film_asperity(y[1], y[2], vsx, vsy, P)
    _accel_ctx(ctx, y, xb, vxb, gx, gy, P, out)
    inv = 1.0 / y[0]
    for i in range(ix.N_COUPLED):
        out[i] *= inv


@njit(cache=True)
def _film_linearization(y, vsx, vsy, P, lin):
    """Film-plus-asperity force at (e, v_s) and its Jacobians, into ``lin``.

    The velocity Jacobian is the film model's own
    (:func:`simulator.bearing.film_jacobians.squeeze_force_jac`).
    The position Jacobian uses the rotational covariance of every film model and of
    the asperity force, ``G(Q e, Q v) = Q G(e, v)``: differentiating in the rotation
    angle gives ``dG/de (z x e) = z x G - dG/dv (z x v)``, so only the radial column is
    needed: analytic for the short and finite films
    (:func:`simulator.bearing.film_jacobians.squeeze_force_jac_r`) and the asperity force
    (:func:`_asperity_d`), one inward difference for the long film. Near the centre
    (|e| < 1e-6 c) both columns are differenced.
    """
    ex = y[1]
    ey = y[2]
    fx, fy, jxx, jxy, jyx, jyy, drx, dry, ok = squeeze_force_jac_r(
        int(P[ix.MODEL_ID]), ex, ey, vsx, vsy, P[ix.BRG_R], P[ix.BRG_L], P[ix.BRG_C], P[ix.VISC]
    )
    sc = P[ix.FILM_SCALE]
    ax, ay, adr = _asperity_d(ex, ey, P)
    gx = fx * sc + ax
    gy = fy * sc + ay
    jxx *= sc
    jxy *= sc
    jyx *= sc
    jyy *= sc
    lin[0] = gx
    lin[1] = gy
    lin[2] = ex
    lin[3] = ey
    lin[4] = vsx
    lin[5] = vsy
    lin[10] = jxx
    lin[11] = jxy
    lin[12] = jyx
    lin[13] = jyy
    c = P[ix.BRG_C]
    d = 1.4901161193847656e-08 * c
    e = math.sqrt(ex * ex + ey * ey)
    if e > 1e-6 * c:
        nx = ex / e
        ny = ey / e
        if ok:
            grx = drx * sc + adr * nx
            gry = dry * sc + adr * ny
        else:
            g1x, g1y = film_asperity(ex - d * nx, ey - d * ny, vsx, vsy, P)
            grx = (gx - g1x) / d
            gry = (gy - g1y) / d
        # z x G - J_v (z x v), per unit length of z x e
        tvx = -vsy
        tvy = vsx
        gtx = (-gy - (jxx * tvx + jxy * tvy)) / e
        gty = (gx - (jyx * tvx + jyy * tvy)) / e
        lin[6] = grx * nx - gtx * ny
        lin[7] = grx * ny + gtx * nx
        lin[8] = gry * nx - gty * ny
        lin[9] = gry * ny + gty * nx
    else:
        g1x, g1y = film_asperity(ex + d, ey, vsx, vsy, P)
        g2x, g2y = film_asperity(ex, ey + d, vsx, vsy, P)
        lin[6] = (g1x - gx) / d
        lin[7] = (g2x - gx) / d
        lin[8] = (g1y - gy) / d
        lin[9] = (g2y - gy) / d


@njit(cache=True)
def _coupled_jac(ctx, dctx, y, P, lin, f0, Jm, fth):
    """Jacobian d f / d y of the coupled right-hand side (f = d y / d theta), columns
    0-5 (the time column is zero), into ``Jm``.

    Analytic chain rule through the kinematics, crank and rod equations, with the film
    force entering through its linearization ``lin`` (:func:`_film_linearization`).
    Two terms are differenced: the rod mass matrix in the big-end position (one more
    :func:`~simulator.engine.kinematics.rod_acceleration`) and, while it acts, the contact
    force (four more :func:`contact_force`). ``fth`` gets d f / d theta at fixed y, by
    the same chain rule from the theta-derivatives ``dctx`` of :func:`theta_context_d`.
    """
    w = y[0]
    ex = y[1]
    ey = y[2]
    dex = y[3]
    dey = y[4]
    xj, dxj, dyj, ddxj, ddyj, fg, Jo, Qg, Qv = ctx
    b = P[ix.ROD_B]
    sqeps = 1.4901161193847656e-08
    xb = xj - ex
    vxb = dxj * w - dex
    s2 = b * b - xb * xb
    s = math.sqrt(s2)
    wbar = 0.5 * (-w + vxb / s)
    # wbar's derivatives in w, ex, dex
    ww = 0.5 * (-1.0 + dxj / s)
    we = -0.5 * vxb * xb / (s2 * s)
    wd = -0.5 / s
    # v_s derivatives, columns 0..4
    vsx0 = ey * ww
    vsx1 = ey * we
    vsx2 = wbar
    vsx3 = 1.0 + ey * wd
    vsx4 = 0.0
    vsy0 = -ex * ww
    vsy1 = -wbar - ex * we
    vsy2 = 0.0
    vsy3 = -ex * wd
    vsy4 = 1.0
    jv0 = lin[10]
    jv1 = lin[11]
    jv2 = lin[12]
    jv3 = lin[13]
    dFx = np.empty(6)
    dFy = np.empty(6)
    dFx[0] = jv0 * vsx0 + jv1 * vsy0
    dFy[0] = jv2 * vsx0 + jv3 * vsy0
    dFx[1] = lin[6] + jv0 * vsx1 + jv1 * vsy1
    dFy[1] = lin[8] + jv2 * vsx1 + jv3 * vsy1
    dFx[2] = lin[7] + jv0 * vsx2 + jv1 * vsy2
    dFy[2] = lin[9] + jv2 * vsx2 + jv3 * vsy2
    dFx[3] = jv0 * vsx3 + jv1 * vsy3
    dFy[3] = jv2 * vsx3 + jv3 * vsy3
    dFx[4] = jv0 * vsx4 + jv1 * vsy4
    dFy[4] = jv2 * vsx4 + jv3 * vsy4
    dFx[5] = 0.0
    dFy[5] = 0.0
    cx, cy = contact_force(ex, ey, dex, dey, P)
    if cx != 0.0 or cy != 0.0 or P[ix.BRG_C] - math.sqrt(ex * ex + ey * ey) < P[ix.H_CONTACT]:
        de = sqeps * P[ix.BRG_C]
        dv = sqeps * P[ix.BRG_C] * abs(w)
        c1x, c1y = contact_force(ex + de, ey, dex, dey, P)
        dFx[1] += (c1x - cx) / de
        dFy[1] += (c1y - cy) / de
        c1x, c1y = contact_force(ex, ey + de, dex, dey, P)
        dFx[2] += (c1x - cx) / de
        dFy[2] += (c1y - cy) / de
        c1x, c1y = contact_force(ex, ey, dex + dv, dey, P)
        dFx[3] += (c1x - cx) / dv
        dFy[3] += (c1y - cy) / dv
        c1x, c1y = contact_force(ex, ey, dex, dey + dv, P)
        dFx[4] += (c1x - cx) / dv
        dFy[4] += (c1y - cy) / dv
    fx = lin[0] + cx
    fy = lin[1] + cy
    # crank: wdot = N / Dn
    Dn = P[ix.I_CRANK] + Jo
    dfr = P[ix.VD_CM3] * (2.0 * P[ix.FR_C1] * 30.0 / math.pi * w - P[ix.FR_C2])
    da0 = np.empty(6)
    for j in range(6):
        da0[j] = (dFx[j] * dxj + dFy[j] * dyj) / Dn
    da0[0] += (2.0 * Qv * w - dfr - P[ix.KP]) / Dn
    da0[5] -= P[ix.KI] / Dn
    # rod: (axb, ayb) = M(xb)^-1 (-F - Fgas (s1, 1) - (dMuu/2, dMuv) vxb^2)
    Muu, Muv, Mvv, dMuu, dMuv, _, s1 = rod_mass_matrix(
        xb, b, P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    det = Muu * Mvv - Muv * Muv
    # d/d vxb
    ru = -dMuu * vxb
    rv = -2.0 * dMuv * vxb
    avx = (Mvv * ru - Muv * rv) / det
    avy = (Muu * rv - Muv * ru) / det
    # d/d xb (mass matrix), one forward difference
    dxb = sqeps * max(abs(xb), P[ix.CRANK_R])
    r0x, r0y = rod_acceleration(
        xb, vxb, -fx, -fy, fg, b, P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    r1x, r1y = rod_acceleration(
        xb + dxb, vxb, -fx, -fy, fg, b, P[ix.ROD_BETA], P[ix.M_PISTON], P[ix.M_ROD], P[ix.I_ROD]
    )
    axx = (r1x - r0x) / dxb
    axy = (r1y - r0y) / dxb
    inv = 1.0 / w
    for j in range(6):
        dax = (Mvv * (-dFx[j]) - Muv * (-dFy[j])) / det
        day = (Muu * (-dFy[j]) - Muv * (-dFx[j])) / det
        if j == 0:
            dax += avx * dxj
            day += avy * dxj
        elif j == 1:
            dax -= axx
            day -= axy
        elif j == 3:
            dax -= avx
            day -= avy
        d3 = dxj * da0[j] - dax
        d4 = dyj * da0[j] - day
        if j == 0:
            d3 += 2.0 * ddxj * w
            d4 += 2.0 * ddyj * w
        Jm[0, j] = da0[j] * inv
        Jm[3, j] = d3 * inv
        Jm[4, j] = d4 * inv
        Jm[1, j] = 0.0
        Jm[2, j] = 0.0
        Jm[5, j] = 0.0
        Jm[6, j] = 0.0
    Jm[1, 3] = inv
    Jm[2, 4] = inv
    Jm[5, 0] = inv
    # the 1/theta_dot of f = a / theta_dot
    for i in range(ix.N_COUPLED):
        Jm[i, 0] -= f0[i] * inv
        Jm[i, 6] = 0.0
    # d f / d theta: the pin, the big end and the film's v_s move with theta
    xbp = dctx[0]
    vxbp = dctx[1] * w
    wbp = 0.5 * (vxbp / s + vxb * xb * xbp / (s2 * s))
    vsxp = wbp * ey
    vsyp = -wbp * ex
    fxp = jv0 * vsxp + jv1 * vsyp
    fyp = jv2 * vsxp + jv3 * vsyp
    a0 = f0[0] * w
    Np = fxp * dxj + fyp * dyj + fx * dctx[1] + fy * dctx[2] + dctx[7] + dctx[8] * w * w
    a0p = (Np - a0 * dctx[6]) / Dn
    agx = (Mvv * (-s1) - Muv * (-1.0)) / det
    agy = (Muu * (-1.0) - Muv * (-s1)) / det
    daxp = (Mvv * (-fxp) - Muv * (-fyp)) / det + avx * vxbp + axx * xbp + agx * dctx[5]
    dayp = (Muu * (-fyp) - Muv * (-fxp)) / det + avy * vxbp + axy * xbp + agy * dctx[5]
    fth[0] = a0p * inv
    fth[1] = 0.0
    fth[2] = 0.0
    fth[3] = (dctx[1] * a0 + dxj * a0p + dctx[3] * w * w - daxp) * inv
    fth[4] = (dctx[2] * a0 + dyj * a0p + dctx[4] * w * w - dayp) * inv
    fth[5] = 0.0
    fth[6] = 0.0
