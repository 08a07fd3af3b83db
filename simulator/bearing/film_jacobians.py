"""Velocity and radial Jacobians of the film models.

``d F / d v_s`` at fixed ``e`` (exact for short and finite, one difference for long):
the mobility inversion's Newton step and the coupled integrator's film linearization;
``d F / d|e|`` at fixed ``v_s`` (analytic for short and finite) for the coupled Jacobian's
position columns.
"""

from __future__ import annotations

import math

from numba import njit

from simulator.bearing.film_closed_form import (
    _GL_W,
    _GL_X,
    _PI,
    EPS_GAUSS,
    EPS_MAX,
    _gamma,
    _moments3,
    _polar,
    _psi_of_gamma,
    _rot_sym,
    _short_jac_core,
    long_squeeze_force,
)
from simulator.bearing.film_finite_table import _finite_correction

__all__ = [
    "squeeze_force_jac",
]


@njit(cache=True)
def short_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu):
    """:func:`short_squeeze_force` and its velocity Jacobian ``dF/dv_s``.

    For a fixed positive-pressure half circle the force is linear in ``v_s``,
    ``F = -k M v``; moving the half circle with the direction of ``v_s`` adds
    boundary terms that vanish because the pressure is zero at its ends
    (``v_s . n = 0`` there), so ``dF/dv_s = -k M`` exactly (and ``J v = F``).

    Returns
    -------
    Fx, Fy, Jxx, Jxy, Jyx, Jyy : float
        Force [N] and ``d(Fx, Fy)/d(vx, vy)`` [N s/m]. At ``v_s = 0`` (not
        differentiable: the force is homogeneous of degree 1) the one-sided
        Jacobian along ``e`` is returned.
    """
    fx, fy, jxx, jxy, jyx, jyy, _, _ = _short_jac_core(ex, ey, vx, vy, R, L, c, mu)
    return fx, fy, jxx, jxy, jyx, jyy


@njit(cache=True)
def long_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu):
    """:func:`long_squeeze_force` and its velocity Jacobian.

    The long-bearing force is computed by parts, whose linear form in ``v_s``
    is not its derivative, so the Jacobian comes from homogeneity along
    ``v_s`` (``J v = F``) and one forward difference across it.
    """
    fx, fy = long_squeeze_force(ex, ey, vx, vy, R, L, c, mu)
    vn = math.hypot(vx, vy)
    if vn == 0.0:
        eps, cp, sp = _polar(ex, ey, c)
        ux = cp
        uy = sp
        vn = 1.0
        jux, juy = long_squeeze_force(ex, ey, ux, uy, R, L, c, mu)
    else:
        ux = vx / vn
        uy = vy / vn
        jux = fx / vn
        juy = fy / vn
    d = 1e-6 * vn
    f1x, f1y = long_squeeze_force(ex, ey, ux * vn - d * uy, uy * vn + d * ux, R, L, c, mu)
    f0x = jux * vn
    f0y = juy * vn
    jtx = (f1x - f0x) / d
    jty = (f1y - f0y) / d
    # J = [Ju Jt] [u t]^T
    jxx = jux * ux - jtx * uy
    jxy = jux * uy + jtx * ux
    jyx = juy * ux - jty * uy
    jyy = juy * uy + jty * ux
    return fx, fy, jxx, jxy, jyx, jyy


@njit(cache=True)
def finite_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu):
    """:func:`finite_squeeze_force` and its velocity Jacobian.

    ``F = a F_s + b z x F_s`` with the short-bearing force ``F_s`` (velocity
    Jacobian ``J_s``, :func:`short_squeeze_force_jac`) and the table
    correction ``(a, b)(eps, delta, L/D)``; ``delta`` depends on the direction
    of ``v_s`` only (``d delta/dv = z x v/|v|^2``), so
    ``dF/dv = [[a, -b], [b, a]] J_s + (a' F_s + b' z x F_s) (z x v)^T/|v|^2``
    with ``a' = da/d delta`` from the derivative of the tricubic
    interpolant. ``J v = F`` holds exactly (homogeneity).
    """
    fx, fy, sxx, sxy, syx, syy, eps, dlt = _short_jac_core(ex, ey, vx, vy, R, L, c, mu)
    fm = math.hypot(fx, fy)
    # signed delta: a(delta) = a(|delta|), b(delta) = sgn b(|delta|)
    a, b, da, db, _, _ = _finite_correction(eps, dlt, L, R, 1)
    jxx = a * sxx - b * syx
    jxy = a * sxy - b * syy
    jyx = a * syx + b * sxx
    jyy = a * syy + b * sxy
    if fm == 0.0:
        return 0.0, 0.0, jxx, jxy, jyx, jyy
    v2 = vx * vx + vy * vy
    qx = (da * fx - db * fy) / v2
    qy = (da * fy + db * fx) / v2
    jxx -= qx * vy
    jxy += qx * vx
    jyx -= qy * vy
    jyy += qy * vx
    ux = fx / fm
    uy = fy / fm
    return fm * (a * ux - b * uy), fm * (a * uy + b * ux), jxx, jxy, jyx, jyy


@njit(cache=True)
def _moments4c(eps, psi_a, psi_b):
    """Integrals over psi in [psi_a, psi_b] of ``cos psi n n^T / H^4``.

    Returns ``(Nccc, Nccs, Ncss)``, the integrals of ``cos^3, cos^2 sin, cos sin^2``
    over ``H^4``: ``d/d eps`` of :func:`_moments3`'s ``(Icc, Ics, Iss)`` at fixed limits
    is ``3 (Nccc, Nccs, Ncss)``. Sommerfeld substitution as there,
    ``dpsi/H^4 = (1 + eps cos g)^3 dg/(1-eps^2)^(7/2)``, so each is a trigonometric
    polynomial of degree 3 in g: closed form below ``EPS_GAUSS``, 16-point
    Gauss-Legendre in g (exact to rounding) above, with the integrand from psi.
    """
    g1 = _gamma(psi_a, eps)
    g2 = _gamma(psi_b, eps)
    m = 0.5 * (g1 + g2)
    d = 0.5 * (g2 - g1)
    om = (1.0 - eps) * (1.0 + eps)
    q = math.sqrt(om)
    if eps > EPS_GAUSS:
        n1 = 0.0
        n2 = 0.0
        n3 = 0.0
        for i in range(16):
            p = _psi_of_gamma(m + d * _GL_X[i], eps)
            sh = math.sin(0.5 * p)
            H = (1.0 - eps) + 2.0 * eps * sh * sh
            cp = math.cos(p)
            sp = math.sin(p)
            w = _GL_W[i] * cp / (H * H * H)
            n1 += w * cp * cp
            n2 += w * cp * sp
            n3 += w * sp * sp
        s = d / q
        return n1 * s, n2 * s, n3 * s
    sd = math.sin(d)
    cd = math.cos(d)
    cm = math.cos(m)
    sm = math.sin(m)
    s2d = 2.0 * sd * cd
    c2m = (cm - sm) * (cm + sm)
    s2m = 2.0 * sm * cm
    s3d = sd * (3.0 - 4.0 * sd * sd)
    c3m = cm * (4.0 * cm * cm - 3.0)
    s3m = sm * (3.0 - 4.0 * sm * sm)
    i_c = 2.0 * sd * cm
    i_s = 2.0 * sd * sm
    i_cc = d + 0.5 * s2d * c2m
    i_ss = d - 0.5 * s2d * c2m
    i_cs = 0.5 * s2d * s2m
    i_c3 = (2.0 / 3.0) * s3d * c3m
    i_s3 = (2.0 / 3.0) * s3d * s3m
    e2 = eps * eps
    # (cos g + eps)^3, (cos g + eps)^2 sin g, (cos g + eps) sin^2 g
    a1 = 0.25 * (3.0 * i_c + i_c3) + 3.0 * eps * i_cc + 3.0 * e2 * i_c + e2 * eps * 2.0 * d
    a2 = 0.25 * (i_s + i_s3) + 2.0 * eps * i_cs + e2 * i_s
    a3 = 0.25 * (i_c - i_c3) + eps * i_ss
    om2 = om * om
    return a1 / (om2 * om * q), a2 / (om2 * om), a3 / (om2 * q)


@njit(cache=True)
def _short_jac_r(ex, ey, vx, vy, R, L, c, mu):
    """:func:`short_squeeze_force_jac` plus ``dF/d|e|`` (radial, fixed v_s) and the
    moments' eps-derivative pieces for the finite model."""
    eps, cp, sp = _polar(ex, ey, c)
    vr = vx * cp + vy * sp
    vt = -vx * sp + vy * cp
    delta = math.atan2(vt, vr)
    icc, ics, iss, _, _ = _moments3(eps, delta - 0.5 * _PI, delta + 0.5 * _PI)
    k = mu * R * L * L * L / (c * c * c)
    fr = -k * (icc * vr + ics * vt)
    ft = -k * (ics * vr + iss * vt)
    jxx, jxy, jyx, jyy = _rot_sym(cp, sp, -k * icc, -k * ics, -k * ics, -k * iss)
    if math.hypot(ex, ey) / c > EPS_MAX:  # capped: no eps dependence
        drx = 0.0
        dry = 0.0
        capped = True
    else:
        n1, n2, n3 = _moments4c(eps, delta - 0.5 * _PI, delta + 0.5 * _PI)
        dfr = -3.0 * k * (n1 * vr + n2 * vt) / c
        dft = -3.0 * k * (n2 * vr + n3 * vt) / c
        drx = dfr * cp - dft * sp
        dry = dfr * sp + dft * cp
        capped = False
    if vx == 0.0 and vy == 0.0:
        return 0.0, 0.0, jxx, jxy, jyx, jyy, eps, delta, 0.0, 0.0, capped
    return fr * cp - ft * sp, fr * sp + ft * cp, jxx, jxy, jyx, jyy, eps, delta, drx, dry, capped


@njit(cache=True)
def squeeze_force_jac_r(model_id, ex, ey, vx, vy, R, L, c, mu):
    """:func:`squeeze_force_jac` plus the radial derivative ``dF/d|e|`` at fixed v_s.

    Analytic for short and finite (the moments' eps-derivative, :func:`_moments4c`,
    and the table's u-derivative); for long ``ok`` is False and the caller
    differences.

    Returns
    -------
    Fx, Fy, Jxx, Jxy, Jyx, Jyy : float
        As :func:`squeeze_force_jac` (same values).
    Dx, Dy : float
        ``dF/d|e|`` along ``e/|e|`` [N/m].
    ok : bool
        Whether (Dx, Dy) were computed.
    """
    if model_id == 0:
        fx, fy, jxx, jxy, jyx, jyy = long_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu)
        return fx, fy, jxx, jxy, jyx, jyy, 0.0, 0.0, False
    fx, fy, sxx, sxy, syx, syy, eps, dlt, drx, dry, capped = _short_jac_r(
        ex, ey, vx, vy, R, L, c, mu
    )
    if model_id == 1:
        return fx, fy, sxx, sxy, syx, syy, drx, dry, True
    # finite (same steps as finite_squeeze_force_jac)
    fm = math.hypot(fx, fy)
    a, b, da, db, ua, ub = _finite_correction(eps, dlt, L, R, 2)
    jxx = a * sxx - b * syx
    jxy = a * sxy - b * syy
    jyx = a * syx + b * sxx
    jyy = a * syy + b * sxy
    if fm == 0.0:
        return 0.0, 0.0, jxx, jxy, jyx, jyy, 0.0, 0.0, True
    # radial: d(a, b)/d|e| = d(a, b)/du / ((1 - eps) c); zero when eps is capped
    if capped:
        ua = 0.0
        ub = 0.0
    else:
        ua /= (1.0 - eps) * c
        ub /= (1.0 - eps) * c
    dx = ua * fx - ub * fy + a * drx - b * dry
    dy = ua * fy + ub * fx + a * dry + b * drx
    v2 = vx * vx + vy * vy
    qx = (da * fx - db * fy) / v2
    qy = (da * fy + db * fx) / v2
    jxx -= qx * vy
    jxy += qx * vx
    jyx -= qy * vy
    jyy += qy * vx
    ux = fx / fm
    uy = fy / fm
    return fm * (a * ux - b * uy), fm * (a * uy + b * ux), jxx, jxy, jyx, jyy, dx, dy, True


@njit(cache=True)
def squeeze_force_jac(model_id, ex, ey, vx, vy, R, L, c, mu):
    """Film force on the journal and its velocity Jacobian for model ``model_id``.

    Returns
    -------
    Fx, Fy : float
        As :func:`squeeze_force` [N] (same arithmetic, same values).
    Jxx, Jxy, Jyx, Jyy : float
        ``d(Fx, Fy)/d(vx, vy)`` at fixed ``e`` [N s/m], exact for the model
        (its only non-smoothness, the moving cavitation boundary, contributes
        nothing because the pressure vanishes there). ``J v_s = F`` holds
        (homogeneity of degree 1).
    """
    if model_id == 1:
        return short_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu)
    elif model_id == 0:
        return long_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu)
    else:
        return finite_squeeze_force_jac(ex, ey, vx, vy, R, L, c, mu)
