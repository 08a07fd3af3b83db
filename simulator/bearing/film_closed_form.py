"""Closed-form squeeze-film forces: short (Ocvirk) and long (Sommerfeld) bearings.

Conventions as in :mod:`simulator.bearing.films`. The short-bearing moments are
integrated in closed form through the Sommerfeld substitution (16-point Gauss-Legendre
close to contact); the long bearing finds its half-Sommerfeld arc by root finding;
:func:`paper_long_force` is the seed paper's long-bearing form. :func:`_short_jac_core`
(the short force with its exact velocity Jacobian) is shared with the finite table and
the Jacobians.

References
----------
.. [1] Booker, J. F. (1965). J. Basic Eng. 87, 537-546.
.. [2] Ocvirk, F. W. (1952). NACA TN 2808.
.. [3] Pinkus, O. and Sternlicht, B. (1961). Theory of Hydrodynamic Lubrication.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "EPS_MAX",
    "short_squeeze_force",
    "long_squeeze_force",
    "paper_long_force",
]


#: Internal cap on the eccentricity ratio (see module docstring).
EPS_MAX = 1.0 - 1e-9


_PI = math.pi


_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _polar(ex, ey, c):
    """Return (eps, cos phi, sin phi) of the journal centre, eps capped."""
    e = math.hypot(ex, ey)
    if e > 0.0:
        cp = ex / e
        sp = ey / e
    else:
        cp = 1.0
        sp = 0.0
    eps = e / c
    if eps > EPS_MAX:
        eps = EPS_MAX
    return eps, cp, sp


@njit(cache=True)
def _gamma(psi, eps):
    """Sommerfeld variable gamma(psi), continuous (unwrapped) in psi.

    ``1 - eps cos psi = (1 - eps^2) / (1 + eps cos gamma)`` and
    ``tan(gamma/2) = sqrt((1+eps)/(1-eps)) tan(psi/2)``; ``gamma(psi + 2 pi k)
    = gamma(psi) + 2 pi k``.
    """
    k = math.floor((psi + _PI) / _TWO_PI)
    pr = psi - _TWO_PI * k
    half = 0.5 * pr
    g = 2.0 * math.atan2(
        math.sqrt(1.0 + eps) * math.sin(half), math.sqrt(1.0 - eps) * math.cos(half)
    )
    return g + _TWO_PI * k


_GL_X = np.array(
    [
        -0.9894009349916499,
        -0.9445750230732326,
        -0.8656312023878318,
        -0.755404408355003,
        -0.6178762444026438,
        -0.45801677765722737,
        -0.2816035507792589,
        -0.09501250983763744,
        0.09501250983763744,
        0.2816035507792589,
        0.45801677765722737,
        0.6178762444026438,
        0.755404408355003,
        0.8656312023878318,
        0.9445750230732326,
        0.9894009349916499,
    ]
)


_GL_W = np.array(
    [
        0.027152459411754176,
        0.062253523938647456,
        0.0951585116824926,
        0.12462897125553407,
        0.1495959888165767,
        0.16915651939500265,
        0.18260341504492364,
        0.18945061045506864,
        0.18945061045506864,
        0.18260341504492364,
        0.16915651939500265,
        0.1495959888165767,
        0.12462897125553407,
        0.0951585116824926,
        0.062253523938647456,
        0.027152459411754176,
    ]
)


#: Above this eccentricity ratio the moments are evaluated by Gauss-Legendre
#: quadrature in the Sommerfeld variable instead of the antiderivative.
EPS_GAUSS = 0.999


@njit(cache=True)
def _psi_of_gamma(g, eps):
    """Inverse of :func:`_gamma` (continuous)."""
    k = math.floor((g + _PI) / _TWO_PI)
    gr = g - _TWO_PI * k
    half = 0.5 * gr
    p = 2.0 * math.atan2(
        math.sqrt(1.0 - eps) * math.sin(half), math.sqrt(1.0 + eps) * math.cos(half)
    )
    return p + _TWO_PI * k


@njit(cache=True)
def _moments3_gauss(eps, psi_a, psi_b):
    """As :func:`_moments3`, by 16-point Gauss-Legendre in gamma.

    In gamma each integrand is ``(1-eps^2)^(-5/2)`` times a trigonometric
    polynomial of degree 2, which 16-point Gauss-Legendre integrates over an
    interval of length <= 2 pi to rounding (error term ~ pi^32/32! < 1e-19).
    The integrand is evaluated from psi (``H = (1-eps) + 2 eps sin^2(psi/2)``),
    never from ``cos gamma + eps``, so nothing cancels when eps -> 1 far from
    the minimum film.
    """
    g1 = _gamma(psi_a, eps)
    g2 = _gamma(psi_b, eps)
    m = 0.5 * (g1 + g2)
    d = 0.5 * (g2 - g1)
    q = math.sqrt((1.0 - eps) * (1.0 + eps))
    icc = 0.0
    ics = 0.0
    iss = 0.0
    ic = 0.0
    is_ = 0.0
    for i in range(16):
        p = _psi_of_gamma(m + d * _GL_X[i], eps)
        sh = math.sin(0.5 * p)
        H = (1.0 - eps) + 2.0 * eps * sh * sh
        w = _GL_W[i] / (H * H)
        cp = math.cos(p)
        sp = math.sin(p)
        icc += w * cp * cp
        ics += w * cp * sp
        iss += w * sp * sp
        ic += w * cp
        is_ += w * sp
    s = d / q
    return icc * s, ics * s, iss * s, ic * s, is_ * s


@njit(cache=True)
def _moments3(eps, psi_a, psi_b):
    """Integrals over psi in [psi_a, psi_b] of trig / (1 - eps cos psi)^3.

    Returns ``(Icc, Ics, Iss, Ic, Is)`` =
    integrals of ``cos^2, cos sin, sin^2, cos, sin`` divided by ``H^3``,
    ``H = 1 - eps cos psi``, evaluated in closed form with the Sommerfeld
    substitution (``dpsi / H^3 = (1 + eps cos g)^2 dg / (1-eps^2)^(5/2)``)
    written in mid-point / half-width form so that short intervals do not
    cancel catastrophically.
    """
    if eps > EPS_GAUSS:
        return _moments3_gauss(eps, psi_a, psi_b)
    g1 = _gamma(psi_a, eps)
    g2 = _gamma(psi_b, eps)
    m = 0.5 * (g1 + g2)
    d = 0.5 * (g2 - g1)
    sd = math.sin(d)
    s2d = math.sin(2.0 * d)
    cm = math.cos(m)
    sm = math.sin(m)
    c2m = math.cos(2.0 * m)
    s2m = math.sin(2.0 * m)
    # basic trig integrals over [g1, g2]
    i_c = 2.0 * sd * cm
    i_s = 2.0 * sd * sm
    i_cc = d + 0.5 * s2d * c2m
    i_ss = d - 0.5 * s2d * c2m
    i_cs = 0.5 * s2d * s2m
    om = (1.0 - eps) * (1.0 + eps)
    q = math.sqrt(om)
    f52 = 1.0 / (om * om * q)
    f2 = 1.0 / (om * om)
    f32 = 1.0 / (om * q)
    e2 = eps * eps
    # cos^2 psi (1+eps cos g)^2 = (cos g + eps)^2
    icc = f52 * (i_cc + 2.0 * eps * i_c + 2.0 * e2 * d)
    # sin^2 psi (1+eps cos g)^2 = (1-eps^2) sin^2 g
    iss = f32 * i_ss
    # sin psi cos psi (1+eps cos g)^2 = sqrt(1-eps^2) (cos g + eps) sin g
    ics = f2 * (i_cs + eps * i_s)
    # cos psi (1+eps cos g)^2 = (cos g + eps)(1 + eps cos g)
    ic = f52 * (i_c * (1.0 + e2) + eps * (2.0 * d) + eps * i_cc)
    # sin psi (1+eps cos g)^2 = sqrt(1-eps^2) sin g (1 + eps cos g)
    is_ = f2 * (i_s + eps * i_cs)
    return icc, ics, iss, ic, is_


@njit(cache=True)
def short_squeeze_force(ex, ey, vx, vy, R, L, c, mu):
    """Short-bearing (Ocvirk) film force with the exact positive-pressure region.

    Pressure ``p = 6 mu (v_s . n) / h^3 (L^2/4 - z^2)`` where ``v_s . n > 0``
    (a half circle centred on the direction of ``v_s``), zero elsewhere.  The
    force ``F = -mu R L^3 / c^3 * int n n^T / H^3 dtheta . v_s`` is evaluated in
    closed form (Sommerfeld substitution over arbitrary limits, van de Vrande
    2001).

    Parameters
    ----------
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    vx, vy : float
        Pure-squeeze velocity ``v_s = de - wbar (z_hat x e)`` [m/s].
    R : float
        Journal radius [m].
    L : float
        Bearing length [m].
    c : float
        Radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N].

    References
    ----------
    Ocvirk (1952); Booker (1965); van de Vrande (2001).
    """
    V = math.hypot(vx, vy)
    if V == 0.0:
        return 0.0, 0.0
    eps, cp, sp = _polar(ex, ey, c)
    # components of v_s in the line-of-centres frame (e_hat, z_hat x e_hat)
    vr = vx * cp + vy * sp
    vt = -vx * sp + vy * cp
    delta = math.atan2(vt, vr)
    icc, ics, iss, _, _ = _moments3(eps, delta - 0.5 * _PI, delta + 0.5 * _PI)
    k = mu * R * L * L * L / (c * c * c)
    fr = -k * (icc * vr + ics * vt)
    ft = -k * (ics * vr + iss * vt)
    return fr * cp - ft * sp, fr * sp + ft * cp


_NS = 16


_SAMPLE_PSI = np.array([-math.pi + 2.0 * math.pi * k / _NS for k in range(_NS)])


_SAMPLE_COS = np.cos(_SAMPLE_PSI)


_SAMPLE_SIN = np.sin(_SAMPLE_PSI)


_SAMPLE_SIN[0] = 0.0


_SAMPLE_SIN[_NS // 2] = 0.0


@njit(cache=True)
def _long_n_cs(eps, vr, vt, cs, sn):
    """``p H^2 c^3 / (6 mu R^2)`` from cos psi, sin psi."""
    return 2.0 * vt / (2.0 + eps * eps) * sn * (2.0 - eps * cs) + vr / (1.0 + 1.5 * eps * eps) * (
        2.0 * cs + eps * (1.5 - cs * cs)
    )


@njit(cache=True)
def _long_n(eps, vr, vt, psi):
    """``p H^2 c^3 / (6 mu R^2)`` of the long bearing and its psi-derivative."""
    cs = math.cos(psi)
    sn = math.sin(psi)
    a = 2.0 * vt / (2.0 + eps * eps)
    b = vr / (1.0 + 1.5 * eps * eps)
    n = a * sn * (2.0 - eps * cs) + b * (2.0 * cs + eps * (1.5 - cs * cs))
    dn = a * (2.0 * cs - eps * (cs * cs - sn * sn)) + b * sn * (2.0 * eps * cs - 2.0)
    return n, dn


@njit(cache=True)
def _long_root(eps, vr, vt, a, b, fa):
    """Root of _long_n in [a, b] (sign change), safeguarded Newton."""
    if fa == 0.0:
        return a
    lo = a
    hi = b
    flo = fa
    x = 0.5 * (lo + hi)
    for _ in range(60):
        f, df = _long_n(eps, vr, vt, x)
        if f == 0.0:
            return x
        if (f > 0.0) == (flo > 0.0):
            lo = x
            flo = f
        else:
            hi = x
        xn = x - f / df if df != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= 4e-16 * (1.0 + abs(x)) or hi - lo <= 4e-16 * (1.0 + abs(x)):
            return xn
        x = xn
    return x


@njit(cache=True)
def _long_arc(eps, vr, vt):
    """Positive-pressure arc (a, b), b > a, of the long bearing (psi frame).

    ``p H^2`` is a trigonometric polynomial of degree 2 with exactly two zeros
    for eps > 0 (checked on a dense grid of states in the tests); they are
    bracketed on 16 samples and refined by safeguarded Newton.  Returns
    ``(a, b, kind)``: kind 1 an arc, 2 the full circle, 0 no film.
    """
    fprev = _long_n_cs(eps, vr, vt, _SAMPLE_COS[_NS - 1], _SAMPLE_SIN[_NS - 1])
    up = 0.0
    dn = 0.0
    nup = 0
    ndn = 0
    for k in range(_NS):
        psi_k = _SAMPLE_PSI[k]
        psi_prev = _SAMPLE_PSI[k - 1] if k > 0 else _SAMPLE_PSI[_NS - 1] - _TWO_PI
        f = _long_n_cs(eps, vr, vt, _SAMPLE_COS[k], _SAMPLE_SIN[k])
        if (fprev >= 0.0) != (f >= 0.0):
            r = _long_root(eps, vr, vt, psi_prev, psi_k, fprev)
            if f >= 0.0:
                up = r
                nup += 1
            else:
                dn = r
                ndn += 1
        fprev = f
    if nup == 0 or ndn == 0:
        if fprev >= 0.0:
            return -_PI, _PI, 2
        return 0.0, 0.0, 0
    if dn < up:
        dn += _TWO_PI
    return up, dn, 1


@njit(cache=True)
def long_squeeze_force(ex, ey, vx, vy, R, L, c, mu):
    """Infinitely-long (Sommerfeld) bearing film force, half-Sommerfeld.

    Full-Sommerfeld pressure (Pinkus & Sternlicht 1961)::

        p = 6 mu R^2/c^3 [ 2 vt sin psi (2 - eps cos psi) / ((2+eps^2) H^2)
                           + (vr/eps) (1/H^2 - 1/(1 + 3 eps^2/2)) ]

    with ``H = 1 - eps cos psi``, ``psi`` measured from ``e`` and ``(vr, vt)``
    the components of ``v_s`` along ``e`` and ``z_hat x e``.  The additive
    constant makes ``int h^3 p dpsi = 0``: it is the limit of the finite
    bearing as L/D -> inf (integrating Reynolds over theta gives
    ``d/dz int h^3 dp/dz dtheta = 0``, hence ``int h^3 p dtheta = 0`` at every
    z because p = 0 at the ends), and it is what the FD solver converges to.
    The negative part is set to zero and the remainder integrated over the
    finite length ``L``: ``F = -R L int p n dpsi``, in closed form by parts
    (p = 0 at the ends of the positive arc) with the Sommerfeld substitution.

    Parameters
    ----------
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    vx, vy : float
        Pure-squeeze velocity ``v_s = de - wbar (z_hat x e)`` [m/s].
    R : float
        Journal radius [m].
    L : float
        Bearing length [m].
    c : float
        Radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N].

    References
    ----------
    Sommerfeld (1904); Pinkus & Sternlicht (1961); Booker (1965).
    """
    if vx == 0.0 and vy == 0.0:
        return 0.0, 0.0
    eps, cp, sp = _polar(ex, ey, c)
    vr = vx * cp + vy * sp
    vt = -vx * sp + vy * cp
    a, b, kind = _long_arc(eps, vr, vt)
    if kind == 0:
        return 0.0, 0.0
    icc, ics, iss, ic, is_ = _moments3(eps, a, b)
    kap = 3.0 * eps / (2.0 + eps * eps)
    k = 12.0 * mu * R * R * R * L / (c * c * c)
    fr = k * (-vr * iss + vt * (ics - kap * is_))
    ft = -k * (-vr * ics + vt * (icc - kap * ic))
    return fr * cp - ft * sp, fr * sp + ft * cp


@njit(cache=True)
def _long_pressure_nd(eps, vr, vt, psi):
    """Full-Sommerfeld pressure times c^3/(6 mu R^2) at angle psi [m/s]."""
    n, _ = _long_n(eps, vr, vt, psi)
    H = 1.0 - eps * math.cos(psi)
    return n / (H * H)


@njit(cache=True)
def paper_long_force(ex, ey, dex, dey, omega_j, omega_b, R, L, c, mu, half_factor):
    """Seed paper's long-bearing film force, eqs 16-24 as printed.

    Kept as a reference only; :func:`long_squeeze_force` replaces it.  The
    printed equations are used in terms of ``eps, alpha, E, G, k`` with these
    corrections: eq 12 ``eps_dot = (e . de)/(e c)``; eq 15
    ``alpha_dot = (e x de)/e^2``; ``E = 2 eps_dot / w``, ``G = 2 alpha_dot / w``
    with ``w = omega_j + omega_b`` so that ``w (1 - G) = omega_j + omega_b - 2
    gamma_dot`` is the wedge speed; eq 18 written as ``E k = sign(E)
    sqrt(1-eps^2) sqrt((1-G)^2 + E^2/eps^2)``.  Every product with ``w`` is
    formed before dividing so that ``w = 0`` (pure squeeze) is finite.  The
    paper's forces act on the rod (sleeve); the value returned is the force on
    the journal, i.e. their negative.  For a separating journal (``eps_dot <
    0``) the printed eqs 21-22 are used as printed: they do *not* agree with any
    integration of a positive pressure (see ``docs/films.md``).

    Parameters
    ----------
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    dex, dey : float
        Journal-centre velocity relative to the sleeve centre [m/s].
    omega_j, omega_b : float
        Absolute angular velocities of journal and sleeve [rad/s].
    R, L, c : float
        Radius, length and radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].
    half_factor : bool
        Apply the printed factor 1/2 of eqs 23-24.

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N].
    """
    e = math.hypot(ex, ey)
    if e > 0.0:
        cp = ex / e
        sp = ey / e
    else:
        dv = math.hypot(dex, dey)
        if dv > 0.0:
            cp = dex / dv
            sp = dey / dv
        else:
            cp = 1.0
            sp = 0.0
    eps = min(e / c, EPS_MAX)
    eps_dot = (cp * dex + sp * dey) / c
    gam_dot = (cp * dey - sp * dex) / e if e > 0.0 else 0.0
    w_e = 2.0 * eps_dot  # w * E
    w_g1 = omega_j + omega_b - 2.0 * gam_dot  # w * (1 - G), wedge speed
    q = math.sqrt((1.0 - eps) * (1.0 + eps))
    sgn = 1.0 if eps_dot >= 0.0 else -1.0
    # eps * w * E k, finite at eps = 0
    ew_ek = sgn * q * math.sqrt(eps * eps * w_g1 * w_g1 + w_e * w_e)
    num = ew_ek + 3.0 * eps * w_e
    den = ew_ek + 1.5 * eps * w_e
    fac = num / den if den != 0.0 else 1.0  # (k + 3)/(k + 3/2)
    e2 = eps * eps
    a_w = 6.0 * _PI * eps * w_g1 / ((2.0 + e2) * q) * fac
    pre = 3.0 / ((2.0 + e2) * q * q * q)
    if eps_dot >= 0.0:  # eqs 19-20
        b_w = pre * (4.0 * eps * ew_ek + (2.0 + e2) * _PI * fac * w_e)
    else:  # eqs 21-22 as printed
        b_w = -pre * (4.0 * eps * ew_ek - (2.0 + e2) * _PI * fac * w_e)
    # printed F_r, F_t (times w) with sin(alpha) = -sin(phi), cos(alpha) = -cos(phi)
    fr_w = a_w * sp + b_w * cp
    ft_w = -a_w * cp + b_w * sp
    scale = mu * R * R * R * L / (c * c)
    if half_factor:
        scale *= 0.5
    return -scale * fr_w, -scale * ft_w


@njit(cache=True)
def _rot_sym(cp, sp, a11, a12, a21, a22):
    """``Rot(phi) A Rot(phi)^T`` of a 2 x 2 matrix."""
    b11 = cp * a11 - sp * a21
    b12 = cp * a12 - sp * a22
    b21 = sp * a11 + cp * a21
    b22 = sp * a12 + cp * a22
    return b11 * cp - b12 * sp, b11 * sp + b12 * cp, b21 * cp - b22 * sp, b21 * sp + b22 * cp


@njit(cache=True)
def _short_jac_core(ex, ey, vx, vy, R, L, c, mu):
    """Short-bearing force, velocity Jacobian and the line-of-centres quantities."""
    eps, cp, sp = _polar(ex, ey, c)
    vr = vx * cp + vy * sp
    vt = -vx * sp + vy * cp
    delta = math.atan2(vt, vr)
    icc, ics, iss, _, _ = _moments3(eps, delta - 0.5 * _PI, delta + 0.5 * _PI)
    k = mu * R * L * L * L / (c * c * c)
    fr = -k * (icc * vr + ics * vt)
    ft = -k * (ics * vr + iss * vt)
    jxx, jxy, jyx, jyy = _rot_sym(cp, sp, -k * icc, -k * ics, -k * ics, -k * iss)
    if vx == 0.0 and vy == 0.0:
        return 0.0, 0.0, jxx, jxy, jyx, jyy, eps, delta
    return fr * cp - ft * sp, fr * sp + ft * cp, jxx, jxy, jyx, jyy, eps, delta
