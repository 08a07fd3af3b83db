"""Right-hand sides and integrators of the engine-bearing dynamics.

Two formulations (``docs/physics.md`` derives both):

``coupled``
    The seed paper's closed loop: crank (1 dof) and piston-rod (2 dof) with the journal
    free in the clearance. States, with the crank angle theta as the independent
    variable: ``y = [theta_dot, ex, ey, ex_dot, ey_dot, z, t]``, e the journal centre
    relative to the big-end (sleeve) centre, z the integral of the speed error of the
    dynamometer controller, t time. The squeeze film makes it stiff (time constants down
    to 1e-10 s), so it is integrated with the L-stable Rosenbrock method RODAS3
    (Sandu et al. 1997, Atmos. Environ. 31:3459; Hairer & Wanner 1996, sec. IV.7), all
    compiled with numba. Its Jacobian is analytic (chain rule through the kinematics,
    crank and rod equations; the film's own velocity and radial derivatives, the
    tangential one from rotational covariance); only the rod mass matrix's dependence on
    the big-end position (and the contact force while it acts) is differenced.
    :func:`coupled_accel` is the plain right-hand side of the same equations, evaluated
    term by term, for the reference integrator.

``mobility``
    Booker's (1965) massless journal: the rigid slider-crank load must be carried by the
    film, ``F_film(e, e_dot) = -F_rigid``; because every film model depends on the
    velocity only through the pure-squeeze velocity ``v_s = e_dot - wbar z x e`` and is
    positively homogeneous of degree one in it, the inversion is a Newton fixed point
    ``v <- J(v)^-1 F`` with the film model's exact velocity Jacobian. States
    ``[theta_dot, ex, ey, z, t]``; classic RK4 in theta.

Parameter vector layout: see :data:`P_NAMES`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .films import film_force, squeeze_force, squeeze_force_jac, squeeze_force_jac_r
from .kinematics import (
    pin_kinematics,
    rigid_bearing_load,
    rod_acceleration,
    rod_mass_matrix,
)
from .wear import (
    _GT_N,
    GT_HEAD,
    GT_LAMBDA_MAX,
    asperity_force_gt,
    asperity_force_tab,
    asperity_table,
)

P_NAMES = (
    "R",
    "b",
    "beta",
    "m_p",
    "m_b",
    "I_b",
    "I_c",
    "A_piston",
    "Rb",
    "Lb",
    "c",
    "mu",
    "model_id",
    "film_scale",
    "omega_set",
    "T_set",
    "kp",
    "ki",
    "fr_c0",
    "fr_c1",
    "fr_c2",
    "Vd_cm3",
    "h_contact",
    "k_contact",
    "d_contact",
    "tdc0",
    "tdc1",
    "tdc2",
    "tdc3",
    "k_mon",
    "p_crankcase",
)
PI = {name: i for i, name in enumerate(P_NAMES)}
N_P = len(P_NAMES)

N_COUPLED = 7
N_MOBILITY = 5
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
    return P[18] + omega * (P[19] * n - P[20]) * P[21]


@njit(cache=True)
def load_torque(omega, z, P):
    """Dynamometer torque: set-point plus PI correction [N m]."""
    return P[15] + P[16] * (omega - P[14]) + P[17] * z


@njit(cache=True)
def contact_force(ex, ey, dex, dey, P):
    """Hertz / Hunt-Crossley radial contact force on the journal once h < h_contact [N]."""
    e = math.sqrt(ex * ex + ey * ey)
    h = P[10] - e
    if h >= P[22] or e == 0.0:
        return 0.0, 0.0
    d = P[22] - h
    nx = ex / e
    ny = ey / e
    dd = dex * nx + dey * ny
    fac = 1.0 + 1.5 * P[24] * dd
    if fac < 0.0:
        fac = 0.0
    f = P[23] * d**1.5 * fac
    return -f * nx, -f * ny


@njit(cache=True)
def _crank_kin(st, ct, P):
    """Kinematic factors of one ideal cylinder at sin/cos of its own crank angle.

    The same terms as :func:`simulator.kinematics.rigid_crank_terms`, split so that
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
    R = P[0]
    xj = R * st
    dxj = R * ct
    dyj = -R * st
    ddxj = -R * st
    ddyj = -R * ct
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(xj, P[1], P[2], P[3], P[4], P[5])
    J = (Muu * dxj + Muv * dyj) * dxj + (Muv * dxj + Mvv * dyj) * dyj
    gx = Muu * ddxj + Muv * ddyj + 0.5 * dMuu * dxj * dxj
    gy = Muv * ddxj + Mvv * ddyj + dMuv * dxj * dxj
    return J, -(gx * dxj + gy * dyj), -(s1 * dxj + dyj)


@njit(cache=True)
def _crank_kin_d(st, ct, P):
    """:func:`_crank_kin` and the derivatives of (J, qv, qg) in the cylinder's angle."""
    R = P[0]
    b = P[1]
    xj = R * st
    dxj = R * ct
    dyj = -R * st
    ddxj = -R * st
    ddyj = -R * ct
    Muu, Muv, Mvv, dMuu, dMuv, s, s1 = rod_mass_matrix(xj, b, P[2], P[3], P[4], P[5])
    ob = 1.0 - P[2]
    A = P[3] + P[4] * ob * ob
    Cm = P[3] + P[4] * ob
    s2 = -(b * b) / (s * s * s)
    s4 = s * s * s * s
    s3 = 3.0 * b * b * s1 / s4
    d2Muu = 2.0 * A * (s2 * s2 + s1 * s3) - 2.0 * P[5] * (s2 / (s * s * s) - 3.0 * s1 * s1 / s4)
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
        ``cos, sin`` of each cylinder's TDC angle ``P[25:29]``, used when ``use_cs``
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
    R = P[0]
    fg = (gas_pressure(theta, table) - P[30]) * P[7]
    Jo = 0.0
    Qg = 0.0
    Qv = 0.0
    kmon = int(P[29])
    for k in range(4):
        if k == kmon:
            continue
        th = theta - P[25 + k]
        if use_cs:
            sk = st * cs[2 * k] - ct * cs[2 * k + 1]
            ck = ct * cs[2 * k] + st * cs[2 * k + 1]
        else:
            sk = math.sin(th)
            ck = math.cos(th)
        Jk, qv, qg = _crank_kin(sk, ck, P)
        Jo += Jk
        Qv += qv
        Qg += qg * ((gas_pressure(th, table) - P[30]) * P[7])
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
    R = P[0]
    p, dp = _gas_d(theta, table)
    fg = (p - P[30]) * P[7]
    dfg = dp * P[7]
    Jo = 0.0
    Qg = 0.0
    Qv = 0.0
    dJo = 0.0
    dQg = 0.0
    dQv = 0.0
    kmon = int(P[29])
    for k in range(4):
        if k == kmon:
            continue
        sk = st * cs[2 * k] - ct * cs[2 * k + 1]
        ck = ct * cs[2 * k] + st * cs[2 * k + 1]
        Jk, qv, qg, Jp, qvp, qgp = _crank_kin_d(sk, ck, P)
        pk, dpk = _gas_d(theta - P[25 + k], table)
        fk = (pk - P[30]) * P[7]
        Jo += Jk
        Qv += qv
        Qg += qg * fk
        dJo += Jp
        dQv += qvp
        dQg += qgp * fk + qg * dpk * P[7]
    ctx = (R * st, R * ct, -R * st, -R * st, -R * ct, fg, Jo, Qg, Qv)
    dctx = (R * ct, -R * st, -R * ct, -R * ct, R * st, dfg, dJo, dQg, dQv)
    return ctx, dctx


def tdc_cos_sin(P):
    """``[cos tdc_0, sin tdc_0, ...]`` of the four cylinders for :func:`theta_context`."""
    t = np.asarray(P[25:29], dtype=float)
    return np.ascontiguousarray(np.column_stack((np.cos(t), np.sin(t))).ravel())


@njit(cache=True)
def _journal_kin(ctx, y, P):
    """Big-end position/velocity and the pure-squeeze velocity of the journal.

    Returns ``xb, vxb, vsx, vsy`` (the film models see ``v_s = de - wbar z x e``,
    ``wbar = (omega_j + omega_b)/2``, ``omega_j = -theta_dot``, ``omega_b = -phi_dot``).
    """
    w = y[0]
    xb = ctx[0] - y[1]
    vxb = ctx[1] * w - y[3]
    s = math.sqrt(P[1] * P[1] - xb * xb)
    phidot = -vxb / s
    wbar = 0.5 * (-w - phidot)
    return xb, vxb, y[3] + wbar * y[2], y[4] - wbar * y[1]


@njit(cache=True)
def _asperity(ex, ey, P):
    """Greenwood-Tripp asperity force (``P[N_P:]``); zero, without evaluating the
    quadrature, where the film is thicker than the cut-off (as inside)."""
    if P.shape[0] < N_P + GT_HEAD or P[N_P] == 0.0:
        return 0.0, 0.0
    e = math.sqrt(ex * ex + ey * ey)
    if P[10] - e >= GT_LAMBDA_MAX * P[N_P + 1] or e == 0.0:
        return 0.0, 0.0
    return asperity_force_gt(ex, ey, P[10], P[8], P[9], P[N_P:])


@njit(cache=True)
def _f52_d(lam, log_table):
    """``simulator.wear._f52`` (same arithmetic) and its lambda-derivative (the slope of
    the log-linear segment; zero where the value is held or cut off)."""
    n = log_table.shape[0]
    dl = GT_LAMBDA_MAX / (n - 1)
    if lam >= GT_LAMBDA_MAX:
        return 0.0, 0.0
    if lam <= 0.0:
        held = lam < -2.0
        if held:
            lam = -2.0
        g = (log_table[1] - log_table[0]) / dl
        v = math.exp(log_table[0] + lam * (log_table[1] - log_table[0]) / dl)
        return v, 0.0 if held else v * g
    x = lam / dl
    i = int(x)
    f = x - i
    v = math.exp(log_table[i] * (1.0 - f) + log_table[i + 1] * f)
    return v, v * (log_table[i + 1] - log_table[i]) / dl


@njit(cache=True)
def _asperity_d(ex, ey, P):
    """:func:`_asperity` and the radial derivative of its magnitude.

    The quadrature of :func:`simulator.wear.asperity_force` term by term (same values to
    rounding; the tests compare them), differentiated in |e| with the arc half-width.

    Returns
    -------
    Ax, Ay : float
        Asperity force on the journal [N].
    dA : float
        ``d(A . e_hat)/d|e|`` [N/m] (the force is radial: ``A = -f(|e|) e_hat``).
    """
    if P.shape[0] < N_P + GT_HEAD or P[N_P] == 0.0:
        return 0.0, 0.0, 0.0
    c = P[10]
    sigma = P[N_P + 1]
    e = math.sqrt(ex * ex + ey * ey)
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma or e == 0.0:
        return 0.0, 0.0, 0.0
    n = _GT_N
    t0 = N_P + GT_HEAD
    table = P[t0 : t0 + n]
    glx = P[t0 + n : t0 + n + 16]
    glw = P[t0 + n + 16 : t0 + n + 32]
    cosd = (c - GT_LAMBDA_MAX * sigma) / e
    dhalf = 0.0
    if cosd < -1.0:
        cosd = -1.0
    else:
        dhalf = cosd / (e * math.sqrt((1.0 - cosd) * (1.0 + cosd)))
    half = math.acos(cosd)
    s = 0.0
    ds = 0.0
    for k in range(glx.shape[0]):
        psi = half * glx[k]
        cp = math.cos(psi)
        h = c - e * cp
        F, dF = _f52_d(h / sigma, table)
        s += glw[k] * F * cp
        if F != 0.0:
            sp = math.sin(psi)
            dpsi = glx[k] * dhalf
            ds += glw[k] * (dF * (-cp + e * sp * dpsi) / sigma * cp - F * sp * dpsi)
    k0 = P[N_P + 2] * P[8] * P[9]
    f = k0 * half * s
    return -f * ex / e, -f * ey / e, -k0 * (dhalf * s + half * ds)


@njit(cache=True)
def film_asperity(ex, ey, vsx, vsy, P):
    """Scaled film force plus asperity force on the journal at (e, v_s) [N]."""
    fx, fy = squeeze_force(int(P[12]), ex, ey, vsx, vsy, P[8], P[9], P[10], P[11])
    ax, ay = _asperity(ex, ey, P)
    return fx * P[13] + ax, fy * P[13] + ay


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
    wdot = (q_mon + Qg + Qv * w * w - friction(w, P) - load_torque(w, y[5], P)) / (P[6] + Jo)
    # rod: force on the rod is minus the film force on the journal
    axb, ayb = rod_acceleration(xb, vxb, -fx, -fy, fg, P[1], P[2], P[3], P[4], P[5])
    out[0] = wdot
    out[1] = y[3]
    out[2] = y[4]
    out[3] = dxj * wdot + ddxj * w * w - axb
    out[4] = dyj * wdot + ddyj * w * w - ayb
    out[5] = w - P[14]
    out[6] = 1.0


@njit(cache=True)
def journal_film(ex, ey, dex, dey, omega_j, omega_b, P):
    """Film, asperity (Greenwood-Tripp, when on) and contact force on the journal [N].

    ``P[N_P:]`` is the asperity vector of :func:`simulator.wear.gt_vector`.
    """
    fx, fy = film_force(int(P[12]), ex, ey, dex, dey, omega_j, omega_b, P[8], P[9], P[10], P[11])
    fx *= P[13]
    fy *= P[13]
    cx, cy = contact_force(ex, ey, dex, dey, P)
    ax, ay = _asperity(ex, ey, P)
    return fx + cx + ax, fy + cy + ay


@njit(cache=True)
def journal_film_array(ex, ey, dex, dey, omega_j, omega_b, P, fx, fy):
    """:func:`journal_film` over arrays, written into ``fx``, ``fy``."""
    for i in range(ex.shape[0]):
        fx[i], fy[i] = journal_film(ex[i], ey[i], dex[i], dey[i], omega_j[i], omega_b[i], P)


@njit(cache=True)
def gas_pressure_array(theta, table):
    """:func:`gas_pressure` over an array of crank angles [Pa]."""
    out = np.empty(theta.shape[0])
    for i in range(theta.shape[0]):
        out[i] = gas_pressure(theta[i], table)
    return out


_NO_CS = np.zeros(8)


@njit(cache=True)
def coupled_accel(theta, y, P, table, out):
    """Time derivatives of the coupled model; ``out`` gets d/dt of y (length 7).

    The plain right-hand side, every term evaluated from its definition (the other
    cylinders with their own sin/cos): the reference integrator
    (:mod:`simulator.reference`) uses it. The compiled integrator evaluates the same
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
    for i in range(N_COUPLED):
        out[i] *= inv


@njit(cache=True)
def _lu(A, piv, n):
    """In-place LU with partial pivoting; returns False when singular."""
    for k in range(n):
        p = k
        amax = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > amax:
                amax = abs(A[i, k])
                p = i
        piv[k] = p
        if amax == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return True


@njit(cache=True)
def _lu_solve(A, piv, b, n):
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@njit(cache=True)
def _err_norm(y0, y1, err, atol, rtol, n):
    s = 0.0
    for i in range(n):
        sc = atol[i] + rtol * max(abs(y0[i]), abs(y1[i]))
        r = err[i] / sc
        s += r * r
    return math.sqrt(s / n)


@njit(cache=True)
def _rhs_ctx(ctx, y, P, out):
    """d y / d theta from a :func:`theta_context` (the full right-hand side)."""
    xb, vxb, vsx, vsy = _journal_kin(ctx, y, P)
    gx, gy = film_asperity(y[1], y[2], vsx, vsy, P)
    _accel_ctx(ctx, y, xb, vxb, gx, gy, P, out)
    inv = 1.0 / y[0]
    for i in range(N_COUPLED):
        out[i] *= inv


@njit(cache=True)
def _film_linearization(y, vsx, vsy, P, lin):
    """Film-plus-asperity force at (e, v_s) and its Jacobians, into ``lin``.

    The velocity Jacobian is the film model's own (:func:`simulator.films.squeeze_force_jac`).
    The position Jacobian uses the rotational covariance of every film model and of
    the asperity force, ``G(Q e, Q v) = Q G(e, v)``: differentiating in the rotation
    angle gives ``dG/de (z x e) = z x G - dG/dv (z x v)``, so only the radial column is
    needed: analytic for the short and finite films
    (:func:`simulator.films.squeeze_force_jac_r`) and the asperity force
    (:func:`_asperity_d`), one inward difference for the long film. Near the centre
    (|e| < 1e-6 c) both columns are differenced.
    """
    ex = y[1]
    ey = y[2]
    fx, fy, jxx, jxy, jyx, jyy, drx, dry, ok = squeeze_force_jac_r(
        int(P[12]), ex, ey, vsx, vsy, P[8], P[9], P[10], P[11]
    )
    sc = P[13]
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
    c = P[10]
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
    :func:`~simulator.kinematics.rod_acceleration`) and, while it acts, the contact
    force (four more :func:`contact_force`). ``fth`` gets d f / d theta at fixed y, by
    the same chain rule from the theta-derivatives ``dctx`` of :func:`theta_context_d`.
    """
    w = y[0]
    ex = y[1]
    ey = y[2]
    dex = y[3]
    dey = y[4]
    xj, dxj, dyj, ddxj, ddyj, fg, Jo, Qg, Qv = ctx
    b = P[1]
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
    if cx != 0.0 or cy != 0.0 or P[10] - math.sqrt(ex * ex + ey * ey) < P[22]:
        de = sqeps * P[10]
        dv = sqeps * P[10] * abs(w)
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
    Dn = P[6] + Jo
    dfr = P[21] * (2.0 * P[19] * 30.0 / math.pi * w - P[20])
    da0 = np.empty(6)
    for j in range(6):
        da0[j] = (dFx[j] * dxj + dFy[j] * dyj) / Dn
    da0[0] += (2.0 * Qv * w - dfr - P[16]) / Dn
    da0[5] -= P[17] / Dn
    # rod: (axb, ayb) = M(xb)^-1 (-F - Fgas (s1, 1) - (dMuu/2, dMuv) vxb^2)
    Muu, Muv, Mvv, dMuu, dMuv, _, s1 = rod_mass_matrix(xb, b, P[2], P[3], P[4], P[5])
    det = Muu * Mvv - Muv * Muv
    # d/d vxb
    ru = -dMuu * vxb
    rv = -2.0 * dMuv * vxb
    avx = (Mvv * ru - Muv * rv) / det
    avy = (Muu * rv - Muv * ru) / det
    # d/d xb (mass matrix), one forward difference
    dxb = sqeps * max(abs(xb), P[0])
    r0x, r0y = rod_acceleration(xb, vxb, -fx, -fy, fg, b, P[2], P[3], P[4], P[5])
    r1x, r1y = rod_acceleration(xb + dxb, vxb, -fx, -fy, fg, b, P[2], P[3], P[4], P[5])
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
    for i in range(N_COUPLED):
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


@njit(cache=True)
def _rodas_matrix(Jm, c, S, piv):
    """Reduced factorization of ``G = I/c - J`` for the sparsity of the coupled model.

    Rows 1, 2 (``e' = e_dot / theta_dot``), 5 (z) and 6 (t) of J are zero except in
    columns {0, 3}, {0, 4}, {0} and {0}; the time column is zero. Eliminating
    k1, k2, k5, k6 leaves a 3 x 3 system in (k0, k3, k4), factorized with partial
    pivoting into ``S``. Returns False when singular.
    """
    g = 1.0 / c  # G[1,1] = G[2,2] = G[5,5] = G[6,6]
    rows = (0, 3, 4)
    for a in range(3):
        i = rows[a]
        Gi1 = -Jm[i, 1]
        Gi2 = -Jm[i, 2]
        Gi5 = -Jm[i, 5]
        S[a, 0] = (
            -Jm[i, 0]
            + (g if i == 0 else 0.0)
            - Gi1 * (-Jm[1, 0]) / g
            - Gi2 * (-Jm[2, 0]) / g
            - Gi5 * (-Jm[5, 0]) / g
        )
        S[a, 1] = -Jm[i, 3] + (g if i == 3 else 0.0) - Gi1 * (-Jm[1, 3]) / g
        S[a, 2] = -Jm[i, 4] + (g if i == 4 else 0.0) - Gi2 * (-Jm[2, 4]) / g
    return _lu(S, piv, 3)


@njit(cache=True)
def _rodas_solve(Jm, c, S, piv, bvec, r):
    """Solve ``(I/c - J) k = b`` in place in ``bvec`` with :func:`_rodas_matrix`'s ``S``."""
    g = 1.0 / c
    b1 = bvec[1]
    b2 = bvec[2]
    b5 = bvec[5]
    b6 = bvec[6]
    rows = (0, 3, 4)
    for a in range(3):
        i = rows[a]
        r[a] = bvec[i] - (-Jm[i, 1]) * b1 / g - (-Jm[i, 2]) * b2 / g - (-Jm[i, 5]) * b5 / g
    _lu_solve(S, piv, r, 3)
    k0 = r[0]
    k3 = r[1]
    k4 = r[2]
    bvec[0] = k0
    bvec[3] = k3
    bvec[4] = k4
    bvec[1] = (b1 + Jm[1, 0] * k0 + Jm[1, 3] * k3) / g
    bvec[2] = (b2 + Jm[2, 0] * k0 + Jm[2, 4] * k4) / g
    bvec[5] = (b5 + Jm[5, 0] * k0) / g
    bvec[6] = (b6 + Jm[6, 0] * k0) / g


@njit(cache=True)
def _pchip_slopes(x, v, d):
    """Shape-preserving (Fritsch-Butland) node slopes of data ``v`` on increasing ``x``
    into ``d``: zero at local extrema, a weighted harmonic mean of the neighbouring
    secants elsewhere, so a cubic Hermite interpolant cannot overshoot a force spike."""
    m = x.shape[0]
    if m < 2:
        d[:m] = 0.0
        return
    for i in range(1, m - 1):
        h0 = x[i] - x[i - 1]
        h1 = x[i + 1] - x[i]
        s0 = (v[i] - v[i - 1]) / h0
        s1 = (v[i + 1] - v[i]) / h1
        if s0 * s1 <= 0.0:
            d[i] = 0.0
        else:
            w0 = 2.0 * h1 + h0
            w1 = h1 + 2.0 * h0
            d[i] = (w0 + w1) / (w0 / s0 + w1 / s1)
    d[0] = (v[1] - v[0]) / (x[1] - x[0])
    d[m - 1] = (v[m - 1] - v[m - 2]) / (x[m - 1] - x[m - 2])


@njit(cache=True)
def _hermite(t, h, y0, y1, d0, d1):
    """Cubic Hermite on [0, h] at t from values y0, y1 and slopes d0, d1."""
    s = t / h
    s2 = s * s
    s3 = s2 * s
    return (
        (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * h * d0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * h * d1
    )


@njit(cache=True)
def _dense_outputs(TB, YB, DB, FB, nb, theta_out, Y, Fo):
    """Outputs between the accepted step ends of a dense run: the state by cubic Hermite
    on its values and derivatives (order 3, the method's), the journal force by a
    shape-preserving cubic through its step-end values (no overshoot at an impact)."""
    n = YB.shape[1]
    dfx = np.empty(nb)
    dfy = np.empty(nb)
    _pchip_slopes(TB[:nb], FB[:nb, 0], dfx)
    _pchip_slopes(TB[:nb], FB[:nb, 1], dfy)
    i = 0
    for k in range(theta_out.shape[0]):
        th = theta_out[k]
        while i < nb - 2 and TB[i + 1] < th:
            i += 1
        h = TB[i + 1] - TB[i]
        t = min(max(th - TB[i], 0.0), h)
        for c in range(n):
            Y[k, c] = _hermite(t, h, YB[i, c], YB[i + 1, c], DB[i, c], DB[i + 1, c])
        Fo[k, 0] = _hermite(t, h, FB[i, 0], FB[i + 1, 0], dfx[i], dfx[i + 1])
        Fo[k, 1] = _hermite(t, h, FB[i, 1], FB[i + 1, 1], dfy[i], dfy[i + 1])


@njit(cache=True)
def integrate_coupled(theta0, y0, theta_out, P, table, atol, rtol, h0, max_steps, dense=False):
    """RODAS3 integration of the coupled model in crank angle.

    Rosenbrock method RODAS3 (Sandu et al. 1997), stiffly accurate, order 3 with an
    embedded order-2 estimate, and Gustafsson's predictive step-size control (Hairer &
    Wanner 1996, IV.8). Per step: the film force with its analytic Jacobians once
    (:func:`_film_linearization`), the Jacobian of the rest by the chain rule
    (:func:`_coupled_jac`) with the theta column differenced, two new right-hand sides,
    and a 3 x 3 factorization (:func:`_rodas_matrix`); the theta-only terms
    (:func:`theta_context`) once per distinct theta. By default every output angle is a
    step end: the state is not interpolated and the force is evaluated on it (an
    interpolated journal velocity is off the slow manifold, and the stiff film would turn
    its error into force spikes). With ``dense`` the steps follow the error control alone
    and the outputs are interpolated between step ends (:func:`_dense_outputs`): the state
    by cubic Hermite, the force not from the interpolated state but through its own
    step-end values (shape-preserving cubic), so no film evaluation sees an off-manifold
    velocity; on a 0.5 deg output grid this takes a third of the steps.

    Parameters
    ----------
    theta0 : float
        Initial crank angle [rad].
    y0 : ndarray (7,)
        Initial state.
    theta_out : ndarray
        Increasing crank angles at which to record the state [rad].
    P, table : ndarray
        Parameter vector and pressure table.
    atol : ndarray (7,)
        Absolute tolerances per state.
    rtol : float
        Relative tolerance.
    h0 : float
        Initial step [rad].
    max_steps : int
        Step limit.
    dense : bool
        Interpolate the outputs instead of stepping to each.

    Returns
    -------
    Y : ndarray (len(theta_out), 7)
        States at ``theta_out``.
    stats : ndarray (6,)
        accepted steps, rejected steps, min step [rad], h_min_film [m], theta at h_min [rad],
        status (0 ok, 1 step limit, 2 step underflow, 3 non-finite).
    Fo : ndarray (len(theta_out), 2)
        Force on the journal (film, asperity and contact, as :func:`journal_film`) at
        the output states [N], from the evaluations the steps make there anyway.
    """
    n = N_COUPLED
    nout = theta_out.shape[0]
    Fo = np.full((nout, 2), np.nan)
    fo_k = -1
    gam = 0.5
    cs = np.empty(8)
    for k in range(4):
        cs[2 * k] = math.cos(P[25 + k])
        cs[2 * k + 1] = math.sin(P[25 + k])
    y = y0.copy()
    Y = np.full((nout, n), np.nan)
    f0 = np.empty(n)
    f1 = np.empty(n)
    fth = np.empty(n)
    ytmp = np.empty(n)
    K1 = np.empty(n)
    K2 = np.empty(n)
    K3 = np.empty(n)
    K4 = np.empty(n)
    ynew = np.empty(n)
    lin = np.empty(14)
    Jm = np.zeros((n, n))
    S3 = np.empty((3, 3))
    r3 = np.empty(3)
    piv = np.empty(3, dtype=np.int64)
    stats = np.zeros(6)
    stats[2] = 1e300
    stats[3] = 1e300
    # dense output: accepted step ends from the last one before theta_out[0] on
    cap = 4096 if dense else 2
    TB = np.empty(cap)
    YB = np.empty((cap, n))
    DB = np.empty((cap, n))
    FB = np.empty((cap, 2))
    nb = 0
    th = theta0
    h = h0
    k_out = 0
    while not dense and k_out < nout and theta_out[k_out] <= th:
        Y[k_out, :] = y
        fo_k = k_out
        k_out += 1
    nacc = 0
    nrej = 0
    # step-size control: h_new / h in [0.2, 6], safety 0.9, exponent 1/3 (order 2 estimate)
    hacc = 0.0
    erracc = 1.0
    reject = False
    ctxh, dctxh = theta_context_d(th, P, table, cs)
    thh = th
    while k_out < nout:
        # theta-only terms at the step start: those of the last stage when it ended here
        if thh == th:
            ctx0 = ctxh
            dctx0 = dctxh
        else:
            ctx0, dctx0 = theta_context_d(th, P, table, cs)
        xb, vxb, vsx, vsy = _journal_kin(ctx0, y, P)
        _film_linearization(y, vsx, vsy, P, lin)
        if fo_k >= 0:
            cx, cy = contact_force(y[1], y[2], y[3], y[4], P)
            Fo[fo_k, 0] = lin[0] + cx
            Fo[fo_k, 1] = lin[1] + cy
            fo_k = -1
        _accel_ctx(ctx0, y, xb, vxb, lin[0], lin[1], P, f0)
        inv = 1.0 / y[0]
        for i in range(n):
            f0[i] *= inv
        if dense:
            if th < theta_out[0]:
                nb = 0  # keep only the last step end before the output window
            if nb >= cap - 1:  # keep a slot for the final step end
                cap *= 2
                TB2 = np.empty(cap)
                YB2 = np.empty((cap, n))
                DB2 = np.empty((cap, n))
                FB2 = np.empty((cap, 2))
                TB2[:nb] = TB[:nb]
                YB2[:nb] = YB[:nb]
                DB2[:nb] = DB[:nb]
                FB2[:nb] = FB[:nb]
                TB, YB, DB, FB = TB2, YB2, DB2, FB2
            cx, cy = contact_force(y[1], y[2], y[3], y[4], P)
            TB[nb] = th
            YB[nb, :] = y
            DB[nb, :] = f0
            FB[nb, 0] = lin[0] + cx
            FB[nb, 1] = lin[1] + cy
            nb += 1
        if nacc + nrej >= max_steps:
            stats[5] = 1.0
            break
        # Jacobians d f / d y and d f / d theta (analytic, film linearized)
        _coupled_jac(ctx0, dctx0, y, P, lin, f0, Jm, fth)
        target = theta_out[nout - 1] if dense else theta_out[k_out]
        while True:
            hs = h
            clipped = False
            if th + hs >= target:
                hs = target - th
                clipped = True
            # G = I/(gam h) - J, factorized for its sparsity
            ok = _rodas_matrix(Jm, gam * hs, S3, piv)
            if not ok:
                h *= 0.25
                nrej += 1
                if h < 1e-14:
                    stats[5] = 2.0
                    break
                continue
            # stage 1
            for i in range(n):
                K1[i] = f0[i] + 0.5 * hs * fth[i]
            _rodas_solve(Jm, gam * hs, S3, piv, K1, r3)
            # stage 2 (Y2 = y, f reused)
            for i in range(n):
                K2[i] = f0[i] + 4.0 * K1[i] / hs + 1.5 * hs * fth[i]
            _rodas_solve(Jm, gam * hs, S3, piv, K2, r3)
            # stage 3
            thh = th + hs
            ctxh, dctxh = theta_context_d(thh, P, table, cs)
            for i in range(n):
                ytmp[i] = y[i] + 2.0 * K1[i]
            _rhs_ctx(ctxh, ytmp, P, f1)
            for i in range(n):
                K3[i] = f1[i] + (K1[i] - K2[i]) / hs
            _rodas_solve(Jm, gam * hs, S3, piv, K3, r3)
            # stage 4
            for i in range(n):
                ytmp[i] = y[i] + 2.0 * K1[i] + K3[i]
            _rhs_ctx(ctxh, ytmp, P, f1)
            for i in range(n):
                K4[i] = f1[i] + (K1[i] - K2[i] - (8.0 / 3.0) * K3[i]) / hs
            _rodas_solve(Jm, gam * hs, S3, piv, K4, r3)
            finite = True
            for i in range(n):
                ynew[i] = y[i] + 2.0 * K1[i] + K3[i] + K4[i]
                if not math.isfinite(ynew[i]):
                    finite = False
            err = _err_norm(y, ynew, K4, atol, rtol, n) if finite else 1e10
            if ynew[0] <= 0.0:
                err = 1e10
            fac = max(1.0 / 6.0, min(5.0, max(err, 1e-10) ** (1.0 / 3.0) / 0.9))
            hn = hs / fac
            if err <= 1.0:
                if nacc > 0:
                    facg = (hacc / hs) * (max(err, 1e-10) ** 2 / erracc) ** (1.0 / 3.0) / 0.9
                    facg = max(1.0 / 6.0, min(5.0, facg))
                    fac = max(fac, facg)
                    hn = hs / fac
                hacc = hs
                erracc = max(1e-2, err)
                if reject:
                    hn = min(hn, hs)
                reject = False
                th = th + hs
                if clipped:
                    th = target
                for i in range(n):
                    y[i] = ynew[i]
                nacc += 1
                if hs < stats[2]:
                    stats[2] = hs
                hf = P[10] - math.sqrt(y[1] * y[1] + y[2] * y[2])
                # the step-resolved minimum film counts only over the reported cycle, not
                # over the warm-up (whose start-up transient is not the periodic response)
                if hf < stats[3] and th >= theta_out[0]:
                    stats[3] = hf
                    stats[4] = th
                if clipped:
                    hn = max(hn, h)
                    if dense:
                        k_out = nout
                    else:
                        Y[k_out, :] = y
                        fo_k = k_out
                        k_out += 1
                h = hn
                break
            else:
                reject = True
                nrej += 1
                h = hn
                if h < 1e-14:
                    stats[5] = 2.0
                    break
                if nacc + nrej >= max_steps:
                    stats[5] = 1.0
                    break
        if stats[5] != 0.0:
            break
    if fo_k >= 0 or (dense and stats[5] == 0.0):
        ctx0 = ctxh if thh == th else theta_context(th, P, table, cs, True)
        xb, vxb, vsx, vsy = _journal_kin(ctx0, y, P)
        gx, gy = film_asperity(y[1], y[2], vsx, vsy, P)
        cx, cy = contact_force(y[1], y[2], y[3], y[4], P)
        if dense:
            _accel_ctx(ctx0, y, xb, vxb, gx, gy, P, f1)
            TB[nb] = th
            YB[nb, :] = y
            for i in range(n):
                DB[nb, i] = f1[i] / y[0]
            FB[nb, 0] = gx + cx
            FB[nb, 1] = gy + cy
            nb += 1
            _dense_outputs(TB, YB, DB, FB, nb, theta_out, Y, Fo)
        else:
            Fo[fo_k, 0] = gx + cx
            Fo[fo_k, 1] = gy + cy
    stats[0] = nacc
    stats[1] = nrej
    return Y, stats, Fo


# ---------------------------------------------------------------------------
# mobility
# ---------------------------------------------------------------------------


#: :func:`invert_squeeze` takes a last Newton step without checking its residual once the
#: residual is below this fraction of the load. The velocity then carries a relative error
#: of a few 1e-6 (measured), far below the RK4 truncation error of the orbit, and a
#: typical inversion needs 2.2-2.7 force evaluations instead of 2.7-3.4.
NEWTON_LAST_STEP = 1e-3


@njit(cache=True)
def invert_squeeze(model_id, ex, ey, Fx, Fy, R, L, c, mu, vx0, vy0):
    """Squeeze velocity whose film force on the journal equals (Fx, Fy).

    Because the force is positively homogeneous of degree 1 in v_s (``J(v) v = F(v)``),
    Newton's step is ``v <- J(v)^-1 F`` with J the velocity Jacobian, here the film
    model's own (:func:`simulator.films.squeeze_force_jac`: exact for short and finite,
    one difference for long); it converges once the cavitation region stops moving
    (1-3 iterations from the previous step's velocity).

    Returns
    -------
    vx, vy : float
        Pure-squeeze velocity [m/s].
    """
    fn = math.sqrt(Fx * Fx + Fy * Fy)
    if fn == 0.0:
        return 0.0, 0.0
    vx = vx0
    vy = vy0
    vn = math.sqrt(vx * vx + vy * vy)
    if vn == 0.0 or not math.isfinite(vn):
        # the film pushes the journal opposite to its squeeze motion
        vx = -Fx / fn * 1e-3
        vy = -Fy / fn * 1e-3
        vn = 1e-3
    for _ in range(30):
        f0x, f0y, jxx, jxy, jyx, jyy = squeeze_force_jac(model_id, ex, ey, vx, vy, R, L, c, mu)
        rx = Fx - f0x
        ry = Fy - f0y
        if math.sqrt(rx * rx + ry * ry) < 1e-7 * fn:
            break
        det = jxx * jyy - jxy * jyx
        if det == 0.0 or not math.isfinite(det):
            break
        dvx = (jyy * rx - jxy * ry) / det
        dvy = (jxx * ry - jyx * rx) / det
        # damp large steps that would flip the squeeze direction
        nv = math.sqrt(dvx * dvx + dvy * dvy)
        damped = nv > 2.0 * vn
        if damped:
            dvx *= 2.0 * vn / nv
            dvy *= 2.0 * vn / nv
        vx += dvx
        vy += dvy
        vn = math.sqrt(vx * vx + vy * vy)
        if vn == 0.0:
            vx = -Fx / fn * 1e-6
            vy = -Fy / fn * 1e-6
            vn = 1e-6
        elif not damped and math.sqrt(rx * rx + ry * ry) < NEWTON_LAST_STEP * fn:
            # Newton with the exact Jacobian converges quadratically: the residual after
            # this step is far below the one before it (measured over the 3000 rpm orbits
            # at 100 and 400 um: at most 4e-6 of |F|), so it is not evaluated
            break
    return vx, vy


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
            th = theta - P[25 + c]
            fg = (gas_pressure(th, table) - P[30]) * P[7]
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
    return (G[k, 1] + G[k, 2] * w * w - friction(w, P) - load_torque(w, z, P)) / (P[6] + G[k, 0])


@njit(cache=True)
def _rigid_rk4_step(G, k, w, z, h, a1, P):
    """One RK4 step of (theta_dot, z, t) in crank angle from grid row 2k; ``a1`` is the
    crank acceleration at the step start. Returns (w, z, dt)."""
    a1 = a1 / w
    b1 = (w - P[14]) / w
    c1 = 1.0 / w
    w2 = w + 0.5 * h * a1
    z2 = z + 0.5 * h * b1
    a2 = _rigid_acc(G, 2 * k + 1, w2, z2, P) / w2
    b2 = (w2 - P[14]) / w2
    c2 = 1.0 / w2
    w3 = w + 0.5 * h * a2
    z3 = z + 0.5 * h * b2
    a3 = _rigid_acc(G, 2 * k + 1, w3, z3, P) / w3
    b3 = (w3 - P[14]) / w3
    c3 = 1.0 / w3
    w4 = w + h * a3
    z4 = z + h * b3
    a4 = _rigid_acc(G, 2 * k + 2, w4, z4, P) / w4
    b4 = (w4 - P[14]) / w4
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
        fg = (gas_pressure(th, table) - P[30]) * P[7]
        Fx, Fy = rigid_bearing_load(th, w, wd, fg, P[0], P[1], P[2], P[3], P[4], P[5])
        xj, yj, dxj, dyj, ddxj, ddyj = pin_kinematics(th, P[0])
        s = math.sqrt(P[1] * P[1] - xj * xj)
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


@njit(cache=True)
def _orbit_rate(x, ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab):
    """d e / d k at fractional table index x (periodic linear interpolation).

    ``x`` counts on across periods (only its remainder modulo the table length selects
    the load). ``vg`` (length 9) carries the squeeze velocity between calls: ``vg[0:2]``
    the last solution, ``vg[2:8]`` the last two solutions at distinct x,
    ``(x, vx, vy)`` each, ``vg[8]`` how many of those are set. The Newton iteration
    starts from their linear extrapolation to x (one to two force evaluations instead
    of three to four); only the starting guess depends on it, not the solution.
    """
    n = fx.shape[0]
    i = int(math.floor(x))
    f = x - i
    i = i % n
    j = (i + 1) % n
    Fx = fx[i] * (1.0 - f) + fx[j] * f
    Fy = fy[i] * (1.0 - f) + fy[j] * f
    wb = wbar[i] * (1.0 - f) + wbar[j] * f
    dt = dtdk[i] * (1.0 - f) + dtdk[j] * f
    # a stage point beyond the clearance is evaluated on its boundary
    e = math.sqrt(ex * ex + ey * ey)
    emax = c * (1.0 - 1e-9)
    if e > emax:
        ex *= emax / e
        ey *= emax / e
    # asperities carry part of the load (they depend on e only); nothing to evaluate
    # where the film is thicker than the Greenwood-Tripp cut-off
    ax = 0.0
    ay = 0.0
    if gt.shape[0] >= GT_HEAD and gt[0] != 0.0 and c - e < GT_LAMBDA_MAX * gt[1]:
        ax, ay = asperity_force_tab(ex, ey, c, R, L, gt, gtab)
    nh = vg[8]
    gx = vg[0]
    gy = vg[1]
    if nh >= 1.0:
        gx = vg[6]
        gy = vg[7]
        if nh >= 2.0 and x != vg[5]:
            t = (x - vg[5]) / (vg[5] - vg[2])
            if 0.0 < t <= 2.0:
                gx += t * (vg[6] - vg[3])
                gy += t * (vg[7] - vg[4])
    vx, vy = invert_squeeze(model_id, ex, ey, Fx - ax, Fy - ay, R, L, c, mu, gx, gy)
    vg[0] = vx
    vg[1] = vy
    if nh >= 1.0 and x == vg[5]:
        vg[6] = vx
        vg[7] = vy
    else:
        vg[2] = vg[5]
        vg[3] = vg[6]
        vg[4] = vg[7]
        vg[5] = x
        vg[6] = vx
        vg[7] = vy
        vg[8] = min(nh + 1.0, 2.0)
    return (vx - wb * ey) * dt, (vy + wb * ex) * dt


#: Local refinement of the mobility RK4: a sub-step is halved (down to 1/16 of a table
#: interval) while it would move the journal by more than REFINE_GAP times the remaining
#: film thickness. Near contact (eps ~0.999) the squeeze mobility changes within a table
#: interval and a fixed 2-deg step moved the journal many film thicknesses into the
#: sleeve; 16 catches that and keeps h_min within 1.3 % of the coupled model at 4x
#: clearance from 1500 to 3000 rpm (measured).
REFINE_GAP = 16.0


@njit(cache=True)
def _orbit_rk4(x, h, ex, ey, a1x, a1y, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab):
    """One classic RK4 step of the mobility orbit from table position x (rate a1 given)."""
    a2x, a2y = _orbit_rate(
        x + 0.5 * h,
        ex + 0.5 * h * a1x,
        ey + 0.5 * h * a1y,
        fx,
        fy,
        wbar,
        dtdk,
        model_id,
        R,
        L,
        c,
        mu,
        vg,
        gt,
        gtab,
    )
    a3x, a3y = _orbit_rate(
        x + 0.5 * h,
        ex + 0.5 * h * a2x,
        ey + 0.5 * h * a2y,
        fx,
        fy,
        wbar,
        dtdk,
        model_id,
        R,
        L,
        c,
        mu,
        vg,
        gt,
        gtab,
    )
    a4x, a4y = _orbit_rate(
        x + h, ex + h * a3x, ey + h * a3y, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab
    )
    return (
        ex + h / 6.0 * (a1x + 2.0 * a2x + 2.0 * a3x + a4x),
        ey + h / 6.0 * (a1y + 2.0 * a2y + 2.0 * a3y + a4y),
    )


@njit(cache=True)
def mobility_orbit(fx, fy, wbar, dtdk, model_id, R, L, c, mu, periods, e0x, e0y, substeps, gt):
    """Periodic mobility orbit over a tabulated load period (Booker 1965), RK4.

    Parameters
    ----------
    fx, fy : ndarray (n,)
        Film force the journal must receive at each table point [N] (minus the load
        that the rest of the machine applies to the journal).
    wbar : ndarray (n,)
        Mean angular velocity (omega_j + omega_b)/2, counter-clockwise [rad/s].
    dtdk : ndarray (n,)
        Seconds per table interval at each point [s].
    model_id : int
        Film model.
    periods : int
        Periods integrated; the last one is returned.
    e0x, e0y : float
        Initial eccentricity [m].
    substeps : int
        RK4 steps per table interval (refined locally near contact, down to 1/16 of it).
    gt : ndarray
        Asperity-contact vector (:func:`simulator.wear.gt_vector`; ``np.zeros(1)`` for
        none): the asperities carry part of the load, the film the rest.

    Returns
    -------
    E : ndarray (n + 1, 4)
        ex, ey [m] and squeeze velocity vx, vy [m/s] over the last period (closed: the
        last row is the first of the next period).
    """
    n = fx.shape[0]
    E = np.empty((n + 1, 4))
    ex = e0x
    ey = e0y
    vg = np.zeros(9)
    gtab = asperity_table(c, R, L, gt)
    emax = c * (1.0 - 1e-9)
    h0 = 1.0 / substeps
    for p in range(periods):
        last = p == periods - 1
        for k in range(n):
            if last:
                E[k, 0] = ex
                E[k, 1] = ey
            # RK4 over [k, k + 1) in sub-steps of h0, refined (down to h0 / 16) wherever a
            # step would move the journal by more than REFINE_GAP times the remaining film: near
            # contact the squeeze mobility changes within a fraction of a table interval
            done = 0.0
            first = True
            while done < 1.0 - 1e-12:
                x = p * n + k + done
                a1x, a1y = _orbit_rate(
                    x, ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab
                )
                if last and first:
                    E[k, 2] = vg[0]
                    E[k, 3] = vg[1]
                first = False
                gap = c - math.sqrt(ex * ex + ey * ey)
                speed = math.sqrt(a1x * a1x + a1y * a1y)
                hs = min(h0, 1.0 - done)
                while speed * hs > REFINE_GAP * gap and hs > h0 / 16.0:
                    hs *= 0.5
                ex, ey = _orbit_rk4(
                    x, hs, ex, ey, a1x, a1y, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab
                )
                e = math.sqrt(ex * ex + ey * ey)
                if e > emax:
                    ex *= emax / e
                    ey *= emax / e
                done += hs
    E[n, 0] = ex
    E[n, 1] = ey
    _orbit_rate(float(periods * n), ex, ey, fx, fy, wbar, dtdk, model_id, R, L, c, mu, vg, gt, gtab)
    E[n, 2] = vg[0]
    E[n, 3] = vg[1]
    return E
