"""Contact mechanics of the journal in its sleeve: Greenwood-Tripp asperities and hard contact.

Greenwood & Tripp (1970) asperity pressure ``p_a = K_GT E* F_5/2(h/sigma)`` around the
shell, sharing the load with the film; ``F_5/2`` is evaluated exactly through the
parabolic cylinder function, ``F_n(l) = Gamma(n+1)/sqrt(2 pi) exp(-l^2/4) D_-(n+1)(l)``,
tabulated (log-linear) for the compiled kernels; the common power-law fit
``4.4086e-5 (4 - l)^6.804`` is available as :func:`gt_f52_fit` (within 11 % for
l <= 2, far off beyond 2.5: see the tests). The asperity force is a 16-point
Gauss-Legendre quadrature over the contact arc (:func:`asperity_force`), per clearance
tabulated in ``log |F|`` for the mobility orbit (:func:`asperity_table`), and read from
the flat parameter vector (:func:`_asperity`, with its radial derivative
:func:`_asperity_d`) by the coupled dynamics. :func:`contact_force` is the Hertz /
Hunt-Crossley radial contact once the film is thinner than ``h_contact``.

This is the one place of the contact mechanics: the wear laws
(:mod:`simulator.bearing.wear`) and both dynamics call it.

References
----------
Greenwood, J. A. & Tripp, J. H. (1970). Proc. IMechE 185:625. doi:10.1243/PIME_PROC_1970_185_069_02
"""

from __future__ import annotations

import math

import numpy as np
import scipy.special as sps
from numba import njit

from simulator import layout as ix
from simulator.params import SimulationParams, SurfaceParams

pass


__all__ = [
    "gt_f52",
    "gt_f52_fit",
    "GT_LAMBDA_MAX",
    "asperity_pressure",
    "asperity_force",
    "asperity_load",
]


#: Beyond this film ratio h/sigma the asperity pressure is taken as zero
#: (F_5/2(6) / F_5/2(0) = 5e-11).
GT_LAMBDA_MAX = 6.0


_GT_LAM = np.linspace(0.0, GT_LAMBDA_MAX, ix.GT_TABLE_N)


def gt_f52(lam):
    """Exact Greenwood-Tripp integral F_5/2(lambda) [-] (parabolic cylinder form)."""
    lam = np.asarray(lam, dtype=float)
    d, _ = sps.pbdv(-3.5, lam)
    return sps.gamma(3.5) / math.sqrt(2 * math.pi) * np.exp(-lam * lam / 4.0) * d


def gt_f52_fit(lam):
    """The usual fit ``4.4086e-5 (4 - lambda)^6.804`` for lambda < 4, else 0 [-]."""
    lam = np.asarray(lam, dtype=float)
    return np.where(lam < 4.0, 4.4086e-5 * np.clip(4.0 - lam, 0.0, None) ** 6.804, 0.0)


#: log F_5/2 on a uniform grid 0..GT_LAMBDA_MAX; interpolated log-linearly in the kernels.
GT_LOG_TABLE = np.log(gt_f52(_GT_LAM))


_GT_F0 = float(gt_f52(0.0))


_GT_SLOPE0 = float((GT_LOG_TABLE[1] - GT_LOG_TABLE[0]) / (_GT_LAM[1] - _GT_LAM[0]))


# 16-point Gauss-Legendre nodes on [-1, 1]
_GL_X, _GL_W = np.polynomial.legendre.leggauss(ix.GT_GL_N)


@njit(cache=True)
def _f52(lam, log_table):
    """F_5/2 from the log table; below lambda = 0 (h < 0, contact through the mean
    planes) extrapolated with the slope at 0 (the integral keeps growing smoothly),
    held at lambda = -2."""
    n = log_table.shape[0]
    dl = GT_LAMBDA_MAX / (n - 1)
    if lam >= GT_LAMBDA_MAX:
        return 0.0
    if lam <= 0.0:
        if lam < -2.0:  # 2 sigma of interference: beyond the model, held (no overflow)
            lam = -2.0
        return math.exp(log_table[0] + lam * (log_table[1] - log_table[0]) / dl)
    x = lam / dl
    i = int(x)
    f = x - i
    return math.exp(log_table[i] * (1.0 - f) + log_table[i + 1] * f)


@njit(cache=True)
def _contact_half_angle(c, e, sigma):
    """Half-width [rad] of the shell arc where h = c - e cos(psi) < GT_LAMBDA_MAX sigma
    (the whole shell, pi, when even the thickest film is inside the cut-off)."""
    cosd = (c - GT_LAMBDA_MAX * sigma) / e
    if cosd < -1.0:
        cosd = -1.0
    return math.acos(cosd)


@njit(cache=True)
def asperity_force(ex, ey, c, R, L, sigma, pscale, log_table, glx, glw):
    """Greenwood-Tripp asperity force on the journal of a round bore [N].

    ``F = -R L integral p_a(h(psi)) n dpsi`` with ``h = c - e cos(psi - psi_e)``, over the
    arc where ``h < GT_LAMBDA_MAX sigma`` (16-point Gauss-Legendre).

    Parameters
    ----------
    ex, ey : float
        Journal centre relative to the sleeve centre [m].
    c, R, L : float
        Radial clearance, radius, length [m].
    sigma : float
        Composite roughness [m].
    pscale : float
        K_GT E* [Pa].
    """
    e = math.sqrt(ex * ex + ey * ey)
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma or e == 0.0:
        return 0.0, 0.0
    half = _contact_half_angle(c, e, sigma)
    s = 0.0
    for k in range(glx.shape[0]):
        psi = half * glx[k]
        cp = math.cos(psi)
        h = c - e * cp
        s += glw[k] * _f52(h / sigma, log_table) * cp
    f = pscale * R * L * half * s
    return -f * ex / e, -f * ey / e


def gt_vector(params: SimulationParams) -> np.ndarray:
    """Flat vector the compiled kernels read for asperity contact in the loop.

    Layout: ``[on, sigma, K_GT E*, log F_5/2 table (601), GL nodes (16), GL weights (16)]``.
    ``on`` is 1 when the wear mode is ``mixed`` with ``asperity_in_loop``.
    """
    sf, wp = params.surface, params.wear
    on = 1.0 if (wp.mode == "mixed" and wp.asperity_in_loop) else 0.0
    head = np.array([on, sf.roughness, sf.gt_constant * sf.e_star])
    return np.concatenate((head, GT_LOG_TABLE, _GL_X, _GL_W))


@njit(cache=True)
def asperity_force_gt(ex, ey, c, R, L, gt):
    """:func:`asperity_force` reading its settings from a :func:`gt_vector` [N]."""
    if gt.shape[0] < ix.GT_HEAD or gt[ix.GT_ON] == 0.0:
        return 0.0, 0.0
    table = gt[ix.GT_TABLE : ix.GT_GLX]
    glx = gt[ix.GT_GLX : ix.GT_GLW]
    glw = gt[ix.GT_GLW : ix.GT_LEN]
    return asperity_force(ex, ey, c, R, L, gt[ix.GT_SIGMA], gt[ix.GT_PSCALE], table, glx, glw)


#: Nodes of :func:`asperity_table`: log |F| at lambda_min = (c - e)/sigma = 0, 0.1, ...,
#: 5.1. Interpolated with 4-point Lagrange cubics (:func:`asperity_force_tab`) from
#: lambda_min = 0 to 5, within 1e-5 of :func:`asperity_force` there (a test checks);
#: outside it the quadrature is evaluated: through the mean planes, and from 5 to the
#: cut-off at 6, where the contact arc shrinks to nothing and log |F| is not smooth
#: (F_5/2(5) = 2e-8 F_5/2(0): these evaluations are rare and their force negligible).
GT_TAB_STEP = 0.1


GT_TAB_N = 52


GT_TAB_HEAD = 2  # [on, sigma]


@njit(cache=True)
def asperity_table(c, R, L, gt):
    """Asperity-force magnitude of a round bore against its minimum film ratio, for
    repeated evaluation at one clearance (the mobility orbit).

    The force depends on the eccentricity alone and points along it, so one
    quadrature per node (:func:`asperity_force_gt`) replaces one per evaluation.
    Layout: ``[on, sigma, log|F| at lambda = 0, 0.1, ... 5.1]``; ``on`` is 0 when the
    asperities are off or the clearance is below the table's range.
    """
    tab = np.zeros(GT_TAB_HEAD + GT_TAB_N)
    if gt.shape[0] < ix.GT_HEAD or gt[ix.GT_ON] == 0.0:
        return tab
    sigma = gt[ix.GT_SIGMA]
    if c <= GT_LAMBDA_MAX * sigma:
        return tab  # the centred journal already touches: no table, the quadrature runs
    tab[0] = 1.0
    tab[1] = sigma
    for i in range(GT_TAB_N):
        fx, _ = asperity_force_gt(c - i * GT_TAB_STEP * sigma, 0.0, c, R, L, gt)
        tab[GT_TAB_HEAD + i] = math.log(-fx)
    return tab


@njit(cache=True)
def asperity_force_tab(ex, ey, c, R, L, gt, tab):
    """:func:`asperity_force_gt` through an :func:`asperity_table` of the same bearing
    (the quadrature outside the table's range) [N]."""
    if gt.shape[0] < ix.GT_HEAD or gt[ix.GT_ON] == 0.0:
        return 0.0, 0.0
    e = math.sqrt(ex * ex + ey * ey)
    if tab[0] == 0.0 or e == 0.0:
        return asperity_force_gt(ex, ey, c, R, L, gt)
    x = (c - e) / (tab[1] * GT_TAB_STEP)
    if x >= GT_LAMBDA_MAX / GT_TAB_STEP:
        return 0.0, 0.0
    if x < 0.0 or x >= GT_TAB_N - 2:
        return asperity_force_gt(ex, ey, c, R, L, gt)
    i = int(x)
    if i < 1:
        i = 1  # one-sided stencil at the first interval
    t = x - i
    y0 = tab[GT_TAB_HEAD + i - 1]
    y1 = tab[GT_TAB_HEAD + i]
    y2 = tab[GT_TAB_HEAD + i + 1]
    y3 = tab[GT_TAB_HEAD + i + 2]
    lf = (
        -t * (t - 1.0) * (t - 2.0) / 6.0 * y0
        + (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0 * y1
        - (t + 1.0) * t * (t - 2.0) / 2.0 * y2
        + (t + 1.0) * t * (t - 1.0) / 6.0 * y3
    )
    f = math.exp(lf)
    return -f * ex / e, -f * ey / e


def asperity_pressure(h, surface: SurfaceParams, exact: bool = True):
    """Greenwood-Tripp asperity pressure p_a = K E* F_5/2(h/sigma) [Pa].

    Only film ratios below :data:`GT_LAMBDA_MAX` are evaluated (elsewhere p_a = 0), so a
    whole cycle x shell map costs little.

    Parameters
    ----------
    h : array_like
        Local film thickness (mean-plane separation) [m].
    surface : SurfaceParams
        Roughness and materials.
    exact : bool
        F_5/2 from the exact tabulated integral (default; log-linear between table points,
        within 1e-5 of :func:`gt_f52`) or the power-law fit.
    """
    lam = np.asarray(h, dtype=float) / surface.roughness
    if not exact:
        return surface.gt_constant * surface.e_star * gt_f52_fit(lam)
    f = np.zeros_like(lam)
    m = lam < GT_LAMBDA_MAX
    if np.any(m):
        lm = lam[m]
        # log-linear in the exact table (the compiled kernels' rule; 1e-5 relative)
        v = np.exp(np.interp(lm, _GT_LAM, GT_LOG_TABLE))
        neg = lm < 0.0
        v[neg] = _GT_F0 * np.exp(_GT_SLOPE0 * np.maximum(lm[neg], -2.0))
        f[m] = v
    return surface.gt_constant * surface.e_star * f


@njit(cache=True)
def asperity_load(e, c, R, L, sigma, pscale, log_table, glx, glw):
    """Greenwood-Tripp asperity load of a round bore, ``R L integral p_a dpsi`` [N].

    The scalar load (sum of |p_a| dA) that the mixed Archard law multiplies, where
    :func:`asperity_force` gives the vector; 16-point Gauss-Legendre over the arc where
    ``h < GT_LAMBDA_MAX sigma``, on the whole shell for a centred journal.
    """
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma:
        return 0.0
    if e <= 0.0:
        return pscale * R * L * 2.0 * math.pi * _f52(c / sigma, log_table)
    half = _contact_half_angle(c, e, sigma)
    s = 0.0
    for k in range(glx.shape[0]):
        s += glw[k] * _f52((c - e * math.cos(half * glx[k])) / sigma, log_table)
    return pscale * R * L * half * s


@njit(cache=True)
def contact_force(ex, ey, dex, dey, P):
    """Hertz / Hunt-Crossley radial contact force on the journal once h < h_contact [N]."""
    e = math.sqrt(ex * ex + ey * ey)
    h = P[ix.BRG_C] - e
    if h >= P[ix.H_CONTACT] or e == 0.0:
        return 0.0, 0.0
    d = P[ix.H_CONTACT] - h
    nx = ex / e
    ny = ey / e
    dd = dex * nx + dey * ny
    fac = 1.0 + 1.5 * P[ix.D_CONTACT] * dd
    if fac < 0.0:
        fac = 0.0
    f = P[ix.K_CONTACT] * d**1.5 * fac
    return -f * nx, -f * ny


@njit(cache=True)
def _asperity(ex, ey, P):
    """Greenwood-Tripp asperity force (``P[N_P:]``); zero, without evaluating the
    quadrature, where the film is thicker than the cut-off (as inside)."""
    if P.shape[0] < ix.N_P + ix.GT_HEAD or P[ix.N_P + ix.GT_ON] == 0.0:
        return 0.0, 0.0
    e = math.sqrt(ex * ex + ey * ey)
    if P[ix.BRG_C] - e >= GT_LAMBDA_MAX * P[ix.N_P + ix.GT_SIGMA] or e == 0.0:
        return 0.0, 0.0
    return asperity_force_gt(ex, ey, P[ix.BRG_C], P[ix.BRG_R], P[ix.BRG_L], P[ix.N_P :])


@njit(cache=True)
def _f52_d(lam, log_table):
    """``simulator.bearing.contact._f52`` (same arithmetic) and its lambda-derivative (the slope of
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

    The quadrature of :func:`simulator.bearing.contact.asperity_force` term by term (same values to
    rounding; the tests compare them), differentiated in |e| with the arc half-width.

    Returns
    -------
    Ax, Ay : float
        Asperity force on the journal [N].
    dA : float
        ``d(A . e_hat)/d|e|`` [N/m] (the force is radial: ``A = -f(|e|) e_hat``).
    """
    if P.shape[0] < ix.N_P + ix.GT_HEAD or P[ix.N_P + ix.GT_ON] == 0.0:
        return 0.0, 0.0, 0.0
    c = P[ix.BRG_C]
    sigma = P[ix.N_P + ix.GT_SIGMA]
    e = math.sqrt(ex * ex + ey * ey)
    hmin = c - e
    if hmin >= GT_LAMBDA_MAX * sigma or e == 0.0:
        return 0.0, 0.0, 0.0
    table = P[ix.N_P + ix.GT_TABLE : ix.N_P + ix.GT_GLX]
    glx = P[ix.N_P + ix.GT_GLX : ix.N_P + ix.GT_GLW]
    glw = P[ix.N_P + ix.GT_GLW : ix.N_P + ix.GT_LEN]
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
    k0 = P[ix.N_P + ix.GT_PSCALE] * P[ix.BRG_R] * P[ix.BRG_L]
    f = k0 * half * s
    return -f * ex / e, -f * ey / e, -k0 * (dhalf * s + half * ds)
