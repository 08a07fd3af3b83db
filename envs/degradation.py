"""The v1 degradation process: service-time wear of a layered shell, failure events,
a stochastic wear coefficient, and the remaining useful life.

What one step does, for one unit held at a set-point (speed, load) for ``dt`` hours:

1. **Wear law at the set-point.** The surrogate table (or the full simulator, anchored to
   it) gives the cycle-mean Archard volume rate ``r(c)`` under mixed lubrication against
   the equivalent round-bore clearance ``c`` (:func:`life_profile`: the table collapsed to
   its clearance nodes at the unit's speed, load, viscosity and roughness). The rate of
   the unit is ``q(c) = r(c) s(c)``, with ``s`` the ratio of the v1 wear coefficient over
   the worn layer's hardness to the table's (``K_v1 H_table / (K_table H_layer)``), the
   unit's multiplier and ``wear_acceleration``.
2. **A random wear coefficient in time.** The rate is multiplied by ``m(t) = a(t) (1 +
   X(t))``: oil ageing ``a`` rises linearly with the oil's age from 1 to ``1 +
   oil_ageing`` over a drain interval and resets at each oil change (anti-wear additive
   depletion); contamination ``X`` jumps by an exponential amount of mean
   ``contamination_jump_mean`` at the times of a Poisson process of rate
   ``contamination_rate_per_kh`` per 1000 h and decays with the filtration time constant
   ``contamination_tau_h``, and the oil change removes it. With ``stochastic=False``
   ``X`` follows its expectation instead.
3. **Exact integration within the step.** At a held set-point ``dc/dt = q(c) m(t) / A``
   (``A = 2 pi R L``) separates: ``G(c1) - G(c0) = integral m dt`` with the life integral
   ``G(c) = integral A / q(c) dc``. ``G`` is integrated by 8-point Gauss-Legendre per
   interval between the table's clearance nodes (in log c, where log r is cubic), ``m``
   in closed form between the process's jumps and oil changes. A step therefore never
   overshoots a failure limit, reports the crossing time, and its result does not depend
   on the step length (beyond rounding).
4. **Events** are thresholds on the clearance: the scar depth of a worn shell reaching the
   overlay or lining thickness (a conformal, Dufrane-type scar: :func:`scar_volume`), the
   operator's service limit ``clearance_limit_ratio * c0``, and film collapse (minimum
   film below ``film_collapse_ratio`` times the composite roughness).
5. **RUL**: the hours until the first terminal event if the set-point is held from the
   current true state, with ``m`` on its expected path from the current contamination
   level (``E[X(t+s)] = X_inf + (X(t) - X_inf) e^{-s/tau}``, ``X_inf = lambda J tau``,
   reset at oil changes). It is the RUL under the expected wear coefficient, not the
   expectation of the RUL (they differ by Jensen's inequality).

**Growth** (``EnvPhysics.wear_growth``): under ``"uniform"`` (v1) ``q(c)`` is the table's
rate as above. Under ``"run-in"`` (v2) it is ``s [r(c) exp(-((c - c0) / d_r)^2) + abr(c)]``:
the worn profile carried as a running-in factor of the mean wear depth on the
mixed-lubrication rate, plus three-body abrasion ``abr = a n (h_ref / h_min(c))^beta`` (in
table units, ``make_cfg``), both functions of c at a held set-point, so that steps 3 and 5
hold unchanged (``docs/physics.md``, "The v2 degradation process").

Everything is compiled and batched over units (one kernel for the single and the vector
env, so that both give bit-identical numbers).

References
----------
Archard, J. F. (1953). J. Appl. Phys. 24:981. doi:10.1063/1.1721448
Dufrane, K. F., Kannel, J. W. & McCloskey, T. H. (1983). Wear of steam turbine journal
bearings at low operating speeds. J. Lubr. Technol. 105(3):313. doi:10.1115/1.3254597
van Noortwijk, J. M. (2009). A survey of the application of gamma processes in
maintenance. Reliab. Eng. Syst. Saf. 94(1):2. doi:10.1016/j.ress.2007.03.019
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from ._interp import HMIN_COLUMNS, RATE_EPS, _cubic_weights, _locate, log_hmin_profile

__all__ = [
    "ShellLayer",
    "SHELLS",
    "EVENTS",
    "scar_volume",
    "scar_profile",
    "scar_depth",
    "scar_depth_kernel",
    "life_profile",
    "degradation_step",
    "degradation_step_cached",
    "degradation_step_parallel",
    "new_cache",
    "make_cfg",
]

#: Failure events, in the order of their codes (0 = none).
EVENTS = ("overlay_wear_through", "lining_wear_through", "film_collapse", "clearance_limit")

# Gauss-Legendre nodes and weights on [0, 1]
_GLX, _GLW = np.polynomial.legendre.leggauss(8)
GL_X = np.ascontiguousarray(0.5 * (_GLX + 1.0))
GL_W = np.ascontiguousarray(0.5 * _GLW)
# 3 points for the short increments of the Newton inversion (error ~ h^6)
_G3X, _G3W = np.polynomial.legendre.leggauss(3)
GL3_X = np.ascontiguousarray(0.5 * (_G3X + 1.0))
GL3_W = np.ascontiguousarray(0.5 * _G3W)


@dataclass(frozen=True)
class ShellLayer:
    """One layer of a bearing shell.

    Attributes
    ----------
    name : str
        ``"overlay"`` or ``"lining"``.
    thickness : float
        Layer thickness [m].
    hardness_hv : float
        Vickers hardness [HV].
    """

    name: str
    thickness: float
    hardness_hv: float


#: Shells by name. Both after the layer data of automotive plain-bearing makers
#: (Kopeliovich, "Materials for engine bearings", SubsTech; MAHLE / Federal-Mogul
#: catalogues): a **bimetal** shell of steel backing and an AlSn20Cu lining (0.2-0.4 mm,
#: 35-45 HV), the usual passenger-car big-end bearing and the default; a **trimetal** shell
#: of steel, a cast CuPb22Sn lead-bronze lining (0.2-0.35 mm, 60-90 HV) and an
#: electroplated PbSn10Cu2 overlay (12-25 um, 12-15 HV).
SHELLS = {
    "bimetal": (ShellLayer("lining", 0.25e-3, 40.0),),
    "trimetal": (ShellLayer("overlay", 20e-6, 14.0), ShellLayer("lining", 0.25e-3, 70.0)),
}


def scar_volume(depth, c0, radius, length):
    """Wear volume of a conformal scar of maximum depth ``depth`` [m^3].

    A journal of radius R worn into a bore of radius R + c0 leaves a scar that conforms
    to the journal (Dufrane et al. 1983): the local depth is
    ``max(0, d - c0 (1 - cos theta))`` about the scar's centre, so the scar spans
    ``|theta| < beta`` with ``cos beta = 1 - d / c0`` and holds
    ``V = R L [2 beta (d - c0) + 2 c0 sin beta]``. Past ``d = 2 c0`` the whole bore is
    worn and ``V = 2 pi R L (d - c0)``, the uniform growth of the paper.

    Parameters
    ----------
    depth : float or ndarray
        Maximum scar depth [m].
    c0 : float
        Unworn radial clearance [m].
    radius, length : float
        Bearing radius and length [m].
    """
    d = np.asarray(depth, dtype=float)
    full = d >= 2.0 * c0
    cb = np.clip(1.0 - d / c0, -1.0, 1.0)
    beta = np.arccos(cb)
    part = radius * length * (2.0 * beta * (d - c0) + 2.0 * c0 * np.sin(beta))
    out = np.where(full, 2.0 * math.pi * radius * length * (d - c0), part)
    return out if out.ndim else float(out)


def scar_profile(depth, c0, n_shell=360, centre_deg=0.0):
    """Local depth map [m] of the conformal scar of :func:`scar_volume`, maximum depth
    ``depth`` centred at shell angle ``centre_deg``, on the shell angles ``360 k / n_shell``
    deg (the convention of :func:`simulator.bearing.wear.cycle_wear`):
    ``max(0, d - c0 (1 - cos(psi - psi_c)))``. Its mean times ``2 pi R L`` is
    :func:`scar_volume` (for ``d <= 2 c0``), to the quadrature error of the grid.

    ``experiments/worn_scar_transfer.py`` runs the FD film on it against the scar the FD
    film grows: the shape is right to about a micrometre, the film on it is not
    (``docs/physics.md``, "A scar of fixed shape does not stand for the grown one")."""
    if not (math.isfinite(depth) and 0.0 <= depth <= 2.0 * c0):
        raise ValueError(f"depth={depth!r} m: must lie in [0, 2 c0] = [0, {2.0 * c0!r}] m")
    if int(n_shell) < 8:
        raise ValueError(f"n_shell={n_shell!r}: must be at least 8")
    psi = np.radians(np.arange(int(n_shell)) * 360.0 / int(n_shell) - centre_deg)
    return np.maximum(0.0, depth - c0 * (1.0 - np.cos(psi)))


def scar_depth(volume, c0, radius, length):
    """Maximum depth of the conformal scar that holds ``volume`` [m] (inverse of
    :func:`scar_volume`; :func:`scar_depth_kernel` per element)."""
    v = np.atleast_1d(np.asarray(volume, dtype=float))
    out = np.array([scar_depth_kernel(float(x), c0, radius, length) for x in v])
    return out if np.ndim(volume) else float(out[0])


# --------------------------------------------------------------------------- profile
@njit(cache=True)
def life_profile(lt, a0, a1, a2, a3, rax, speed, load, mu, logsig, lr_out, hm_out, la0=None):
    """The table at one (speed, load, viscosity, roughness), on its clearance nodes.

    Uses the interpolation of :func:`envs._interp.interp_table` (cubic in log speed,
    load and viscosity, linear in log roughness for the log rate), summed over every axis
    but clearance, so that the cubic in log clearance over ``lr_out`` reproduces the
    table's point value; log h_min by :func:`envs._interp.log_hmin_profile`, so that
    linear in log h_min over ``hm_out`` (:func:`_log_hmin_at`) reproduces the env's h_min
    (:func:`envs._interp.interp_hmin`).

    Parameters
    ----------
    lt : ndarray (n0, n1, n2, n3, nr + HMIN_COLUMNS)
        Soft log wear rates on the roughness axis, then the h_min scheme's speed-line
        records (:func:`envs._interp.speed_lines`).
    lr_out, hm_out : ndarray (n2,)
        Receive the log rate and log h_min [log m] at each clearance node.
    la0 : ndarray, optional
        ``log(a0)``, precomputed by callers in a loop.
    """
    nr = lt.shape[4] - HMIN_COLUMNS
    ws = np.empty(4)
    wl = np.empty(4)
    wv = np.empty(4)
    if la0 is None:
        la0 = np.log(a0)
    s0 = _cubic_weights(la0, math.log(speed), ws)
    s1 = _cubic_weights(a1, load, wl)
    s3 = _cubic_weights(a3, mu, wv)
    j, fr = _locate(rax, logsig)
    for k in range(a2.shape[0]):
        lr0 = 0.0
        lr1 = 0.0
        for p0 in range(4):
            if ws[p0] == 0.0:
                continue
            for p1 in range(4):
                if wl[p1] == 0.0:
                    continue
                for p3 in range(4):
                    if wv[p3] == 0.0:
                        continue
                    w = ws[p0] * wl[p1] * wv[p3]
                    row = lt[s0 + p0, s1 + p1, k, s3 + p3]
                    lr0 += w * row[j]
                    lr1 += w * row[j + 1]
        lr_out[k] = lr0 * (1.0 - fr) + lr1 * fr
    log_hmin_profile(lt, nr, la0, a1, a3, speed, load, mu, 0, a2.shape[0], hm_out)


@njit(cache=True)
def _rate_at(a2, lr, u, w):
    """Table wear rate at log clearance u from the profile [m^3/s]."""
    s = _cubic_weights(a2, u, w)
    v = 0.0
    for a in range(4):
        if w[a] != 0.0:
            v += w[a] * lr[s + a]
    return max(math.exp(v) - RATE_EPS, 0.0)


#: Entries of the growth parameters ``gp`` of one unit at one set-point (built by
#: :func:`_step_one` from ``cfg`` and ``U``): the run-in depth scale [m] (0: uniform
#: growth), the unit's initial clearance [m], the abrasive rate coefficient at this speed
#: [m^3/s in table units at h_min = h_ref; 0: no abrasion], the particle-size exponent and
#: log h_ref [log m].
GP_DR, GP_C0, GP_ABR, GP_BETA, GP_LHREF = range(5)
#: Run-in sub-intervals: G is split every half depth scale up to 8 d_r (past which the
#: factor is taken as 0), so that Gauss-Legendre sees the factor exp(-(delta / d_r)^2) and
#: the steep fall of the mixed-lubrication rate below the abrasion as smooth on every piece:
#: the life integral then matches adaptive quadrature to 1e-15 (with the same pieces only
#: to 4 d_r it was off by up to 2e-9; quarter pieces gain nothing and cost a third more).
RUNIN_PIECES = 16
#: Slots of the run-in piece cache (two per sub-interval, indices 2 .. 2 RUNIN_PIECES + 1).
RUNIN_SLOTS = 2 * RUNIN_PIECES + 2


@njit(cache=True)
def _runin_factor(eu, gp):
    """The run-in factor ``exp(-(delta / d_r)^2)`` at clearance ``eu`` [m] (1 before any
    wear, 0 past ``delta = 8 d_r``)."""
    dl = eu - gp[GP_C0]
    if dl <= 0.0:
        return 1.0
    z = dl / gp[GP_DR]
    return math.exp(-z * z) if z < 8.0 else 0.0


@njit(cache=True)
def _grow_x(eu, lh, r, gp):
    """The wear law of ``wear_growth="run-in"`` at clearance ``eu`` [m] with log h_min
    ``lh`` from the table's mixed-lubrication rate ``r`` [m^3/s]:
    ``r f(delta) + a (h_ref / h_min)^beta``, with the run-in factor
    ``f = exp(-(delta / d_r)^2)`` of the mean wear depth ``delta = c - c0`` (taken as 0
    past ``delta = 8 d_r``, where it is below 1e-27) and the three-body abrasion by the
    oil's particles larger than the film (``docs/physics.md``, "The v2 degradation
    process")."""
    if gp[GP_DR] > 0.0:
        r = r * _runin_factor(eu, gp)
    if gp[GP_ABR] > 0.0:
        r = r + _abrasion(lh, gp)
    return r


@njit(cache=True)
def _abrasion(lh, gp):
    """The three-body abrasion term ``a (h_ref / h_min)^beta`` at log h_min ``lh``
    [m^3/s in table units]."""
    return gp[GP_ABR] * math.exp(gp[GP_BETA] * (gp[GP_LHREF] - lh))


@njit(cache=True)
def _grow(a2, hm, u, r, gp):
    """:func:`_grow_x` at log clearance u (h_min from the profile, as
    :func:`_log_hmin_at`)."""
    return _grow_x(math.exp(u), _log_hmin_at(a2, hm, u), r, gp)


@njit(cache=True)
def _q_at(a2, lr, u, w, hm, gp):
    """:func:`_rate_at` with :func:`_grow` [m^3/s in table units]."""
    r = _rate_at(a2, lr, u, w)
    if gp[GP_DR] > 0.0 or gp[GP_ABR] > 0.0:
        r = _grow(a2, hm, u, r, gp)
    return r


@njit(cache=True)
def _runin_break(u, gp):
    """The next run-in sub-interval end above log clearance u and its index k (1 ..
    RUNIN_PIECES; ``(inf, 0)`` if none)."""
    if not gp[GP_DR] > 0.0:
        return math.inf, 0
    piece = 0.5 * gp[GP_DR]
    k = math.floor((math.exp(u) - gp[GP_C0]) / piece) + 1.0
    k = max(k, 1.0)
    while k <= RUNIN_PIECES:
        b = math.log(gp[GP_C0] + k * piece)
        if b > u:
            return b, int(k)
        k += 1.0
    return math.inf, 0


@njit(cache=True)
def _log_hmin_at(a2, hm, u):
    """log h_min [log m] at log clearance u from the profile of log h_min (linear in it,
    as :func:`envs._interp.interp_hmin`)."""
    i, f = _locate(a2, u)
    return hm[i] * (1.0 - f) + hm[i + 1] * f


@njit(cache=True)
def _g_piece(a2, lr, ua, ub, inv_scale, w, hm, gp):
    """integral of c / (rate(c) scale) du over [ua, ub] in log c (GL-8, or GL-3 on
    intervals under 1e-3 in log c) [h per m]. The piece lies in one node interval (the
    callers split at the nodes), so the log rate there is one cubic, the 4-point Lagrange
    interpolant of :func:`_rate_at`: its Newton form is built once and evaluated at every
    quadrature point."""
    if ub <= ua:
        return 0.0
    d = ub - ua
    gx = GL3_X if d < 1e-3 else GL_X
    gw = GL3_W if d < 1e-3 else GL_W
    n = a2.shape[0]
    g = 0.0
    if n < 4:
        for k in range(gx.shape[0]):
            u = ua + d * gx[k]
            r = _q_at(a2, lr, u, w, hm, gp)
            if r <= 0.0:
                return math.inf
            g += gw[k] * math.exp(u) / r
        return g * d * inv_scale / 3600.0
    i, _ = _locate(a2, 0.5 * (ua + ub))
    st = min(max(i - 1, 0), n - 4)
    x0 = a2[st]
    x1 = a2[st + 1]
    x2 = a2[st + 2]
    x3 = a2[st + 3]
    f01 = (lr[st + 1] - lr[st]) / (x1 - x0)
    f12 = (lr[st + 2] - lr[st + 1]) / (x2 - x1)
    f23 = (lr[st + 3] - lr[st + 2]) / (x3 - x2)
    f012 = (f12 - f01) / (x2 - x0)
    f123 = (f23 - f12) / (x3 - x1)
    f0123 = (f123 - f012) / (x3 - x0)
    lo = a2[0]
    hi = a2[n - 1]
    grow = gp[GP_DR] > 0.0 or gp[GP_ABR] > 0.0
    xa = a2[i]
    xb = a2[i + 1]
    for k in range(gx.shape[0]):
        u = ua + d * gx[k]
        x = min(max(u, lo), hi)
        v = lr[st] + (x - x0) * (f01 + (x - x1) * (f012 + (x - x2) * f0123))
        r = math.exp(v) - RATE_EPS
        eu = math.exp(u)
        if grow:
            # log h_min as _log_hmin_at: linear in the piece's node interval
            f = (x - xa) / (xb - xa)
            r = _grow_x(eu, hm[i] * (1.0 - f) + hm[i + 1] * f, max(r, 0.0), gp)
        if r <= 0.0:
            return math.inf
        g += gw[k] * eu / r
    return g * d * inv_scale / 3600.0


@njit(cache=True)
def _g_between(a2, lr, ua, ub, breaks, scales, area, w, hm, gp, rc):
    """Life integral G between log clearances ua < ub [h at unit multiplier]: pieces
    split at the table nodes, at the layer breaks (log clearance ``breaks``, with the
    rate scale ``scales[i]`` below ``breaks[i]`` and ``scales[-1]`` above the last) and
    at the run-in's sub-interval ends.

    ``rc`` (length ``3 * RUNIN_SLOTS``, or empty for none) caches the run-in pieces after
    the first (whose ends are fixed points: run-in ends, nodes, layer breaks), two slots per
    run-in sub-interval of (start, end, G): the same call of :func:`_g_piece` on the same
    numbers, added in the same order, so the sum is bit-identical to computing each piece
    afresh. The caller clears it when the profile changes."""
    if ub <= ua:
        return 0.0
    total = 0.0
    u = ua
    first = True
    use_rc = rc.shape[0] > 0
    while u < ub:
        # next node above u
        i, f = _locate(a2, u)
        nxt = a2[i + 1] if f < 1.0 else ub
        if nxt <= u:
            nxt = ub
        # layer at u and next break above u
        li = 0
        while li < breaks.shape[0] and breaks[li] <= u:
            li += 1
        if li < breaks.shape[0] and breaks[li] < nxt:
            nxt = breaks[li]
        rb, kb = _runin_break(u, gp)
        slot = 2 * kb + 1
        if rb < nxt:
            nxt = rb
            slot = 2 * kb
        if nxt > ub:
            nxt = ub
            slot = 2 * kb + 1
        j = 3 * slot
        g = math.nan
        keep = use_rc and not first and kb > 0
        if keep and rc[j] == u and rc[j + 1] == nxt:
            g = rc[j + 2]
        if g != g:  # not cached
            g = _g_piece(a2, lr, u, nxt, 1.0 / scales[li], w, hm, gp)
            if keep:
                rc[j] = u
                rc[j + 1] = nxt
                rc[j + 2] = g
        first = False
        total += area * g
        if total == math.inf:
            return total
        u = nxt
    return total


@njit(cache=True)
def _g_cum(a2, lr, u0, uend, breaks, scales, area, w, gcum, pieces, hm, gp, rc):
    """gcum[k] = G(u0 -> a2[k]) for the nodes in (u0, uend] (0 below, inf above) [h].

    ``pieces[k]`` caches G(a2[k-1] -> a2[k]) between calls with the same profile, layer
    breaks and scales (NaN: not computed yet; filled here): the same call of
    :func:`_g_between` with the same arguments, so the sums are bit-identical to
    computing every piece afresh. Pass an empty array for no cache; ``rc`` is
    :func:`_g_between`'s run-in piece cache (the first partial piece from ``u0`` reuses
    the run-in pieces above it from step to step)."""
    n2 = a2.shape[0]
    cached = pieces.shape[0] == n2
    acc = 0.0
    prev = u0
    for k in range(n2):
        if a2[k] <= u0:
            gcum[k] = 0.0
            continue
        if a2[k] > uend:
            gcum[k] = math.inf
            continue
        if acc < math.inf:
            if cached and k > 0 and prev == a2[k - 1]:
                g = pieces[k]
                if g != g:  # NaN: not cached yet
                    g = _g_between(a2, lr, prev, a2[k], breaks, scales, area, w, hm, gp, rc)
                    pieces[k] = g
                acc += g
            else:
                acc += _g_between(a2, lr, prev, a2[k], breaks, scales, area, w, hm, gp, rc)
        gcum[k] = acc
        prev = a2[k]


@njit(cache=True)
def _g_to(a2, lr, u0, u, gcum, breaks, scales, area, w, hm, gp):
    """G(u0 -> u) from the cumulative node values [h]."""
    if u <= u0:
        return 0.0
    i, _ = _locate(a2, u)
    if a2[i] <= u0:
        return _g_between(a2, lr, u0, u, breaks, scales, area, w, hm, gp, hm[:0])
    return gcum[i] + _g_between(a2, lr, a2[i], u, breaks, scales, area, w, hm, gp, hm[:0])


@njit(cache=True)
def _g_to_memo(a2, lr, u0, u, gcum, breaks, scales, area, w, memo, hm, gp):
    """:func:`_g_to`, with the piece from the node below ``u`` to ``u`` kept in ``memo``
    (``memo[0]``: the u it is for, ``memo[1]``: the piece; NaN: none) for the next call
    with the same u and profile (a held set-point's first event); bit-identical."""
    if u <= u0:
        return 0.0
    i, _ = _locate(a2, u)
    if a2[i] <= u0:
        return _g_between(a2, lr, u0, u, breaks, scales, area, w, hm, gp, hm[:0])
    if memo[0] == u:
        return gcum[i] + memo[1]
    g = _g_between(a2, lr, a2[i], u, breaks, scales, area, w, hm, gp, hm[:0])
    memo[0] = u
    memo[1] = g
    return gcum[i] + g


@njit(cache=True)
def _invert_g(a2, lr, u0, need, umax, gcum, breaks, scales, area, w, hm, gp):
    """Log clearance u > u0 with G(u0 -> u) = need: the node interval from the
    cumulative values, then safeguarded Newton inside it (dG/du = A e^u / (q(u) 3600)),
    G carried incrementally between iterates."""
    n2 = a2.shape[0]
    lo = u0
    glo = 0.0
    hi = umax
    ghi = math.inf
    for k in range(n2):
        if a2[k] <= u0:
            continue
        gk = gcum[k]
        if gk == math.inf:  # beyond what _g_cum summed: this interval's exact G
            gk = glo + _g_between(a2, lr, lo, a2[k], breaks, scales, area, w, hm, gp, hm[:0])
        if gk >= need:
            hi = a2[k]
            ghi = gk
            break
        lo = a2[k]
        glo = gk
    if ghi == math.inf:
        if hi >= umax and lo >= umax:
            return umax
        # G becomes infinite inside [lo, hi] (the rate vanishes there: below the asperity
        # cut-off), so the root is inside: bisection, G summed from lo each time
        a = lo
        b = hi
        for _ in range(100):
            mid = 0.5 * (a + b)
            if glo + _g_between(a2, lr, lo, mid, breaks, scales, area, w, hm, gp, hm[:0]) > need:
                b = mid
            else:
                a = mid
            if b - a < 1e-12:
                break
        return 0.5 * (a + b)
    a = lo
    b = hi
    frac = (need - glo) / (ghi - glo) if ghi > glo else 0.5
    u = lo + min(max(frac, 0.0), 1.0) * (hi - lo)
    gu = glo + _g_between(a2, lr, lo, u, breaks, scales, area, w, hm, gp, hm[:0])
    for _ in range(60):
        f = gu - need
        if f > 0.0:
            b = u
        else:
            a = u
        li = 0
        while li < breaks.shape[0] and breaks[li] <= u:
            li += 1
        r = _q_at(a2, lr, u, w, hm, gp) * scales[li]
        fp = area * math.exp(u) / r / 3600.0 if r > 0.0 else 0.0
        # stop at 1e-12 of the step's G (far below the integrator's own error) or 1e-12
        # in log clearance
        if fp > 0.0 and (abs(f) <= 1e-12 * need or abs(f / fp) < 1e-12):
            return u - f / fp
        un = u - f / fp if fp > 0.0 else 0.5 * (a + b)
        if not (a < un < b):
            un = 0.5 * (a + b)
        if b - a < 1e-12:
            return un
        if un > u:
            gu += _g_between(a2, lr, u, un, breaks, scales, area, w, hm, gp, hm[:0])
        else:
            gu -= _g_between(a2, lr, un, u, breaks, scales, area, w, hm, gp, hm[:0])
        u = un
    return u


@njit(cache=True)
def _collapse_u(a2, hm, ua, umax, hcrit):
    """Smallest log clearance >= ua where h_min (log h_min linear in log c between nodes)
    falls to hcrit; umax + 1 if it does not below umax."""
    lc = math.log(hcrit)
    h0 = _log_hmin_at(a2, hm, ua)
    if h0 <= lc:
        return ua
    i, _ = _locate(a2, ua)
    u0 = ua
    k = i + 1
    while k < a2.shape[0]:
        u1 = min(a2[k], umax)
        # log h_min at a node is the node's value (what _log_hmin_at(a2, hm, a2[k])
        # returns: weights exactly 1 and 0), without its search
        h1 = hm[k]
        if h1 <= lc:
            return u0 + (u1 - u0) * (h0 - lc) / (h0 - h1)
        if u1 >= umax:
            break
        u0 = u1
        h0 = h1
        k += 1
    return umax + 1.0


# --------------------------------------------------------------------------- m(t)
@njit(cache=True)
def _seg_int(d, a0, beta, cc, dd, tau):
    """integral_0^d (a0 + beta s)(cc + dd e^{-s/tau}) ds."""
    e = math.exp(-d / tau)
    return cc * (a0 * d + 0.5 * beta * d * d) + dd * (
        a0 * tau * (1.0 - e) + beta * (tau * tau * (1.0 - e) - tau * d * e)
    )


@njit(cache=True)
def _seg_solve(need, dmax, a0, beta, cc, dd, tau):
    """d in [0, dmax] with _seg_int(d) = need: safeguarded Newton on the monotone
    integral (its derivative is the integrand, positive)."""
    lo = 0.0
    hi = dmax
    d = min(max(need / max(a0 * (cc + dd), 1e-300), 0.0), dmax)
    for _ in range(60):
        f = _seg_int(d, a0, beta, cc, dd, tau) - need
        if f > 0.0:
            hi = d
        else:
            lo = d
        fp = (a0 + beta * d) * (cc + dd * math.exp(-d / tau))
        tol = 1e-13 * max(dmax, 1.0)
        if fp > 0.0 and abs(f / fp) <= tol:
            return min(max(d - f / fp, 0.0), dmax)
        dn = d - f / fp if fp > 0.0 else 0.5 * (lo + hi)
        if not (lo < dn < hi):
            dn = 0.5 * (lo + hi)
        if hi - lo <= tol:
            return dn
        d = dn
    return d


@njit(cache=True)
def _expected_time(need, hours, x, drain, ageing, xinf, tau, horizon):
    """Hours s until integral of E[m] from ``hours`` reaches ``need`` (inf past horizon)."""
    if need <= 0.0:
        return 0.0
    if need == math.inf:
        return math.inf
    beta = ageing / drain
    t = 0.0
    age = hours - math.floor(hours / drain) * drain
    xx = x
    # the rest of the current drain interval
    d = drain - age
    a0 = 1.0 + beta * age
    i0 = _seg_int(d, a0, beta, 1.0 + xinf, xx - xinf, tau)
    if i0 >= need:
        return _seg_solve(need, d, a0, beta, 1.0 + xinf, xx - xinf, tau)
    need -= i0
    t += d
    # whole drain intervals from fresh oil (X = 0) are all alike
    full = _seg_int(drain, 1.0, beta, 1.0 + xinf, -xinf, tau)
    k = math.floor(need / full)
    if k > 0:
        if t + k * drain > horizon:
            return math.inf
        t += k * drain
        need -= k * full
    if need <= 0.0:
        return t
    return t + _seg_solve(need, drain, 1.0, beta, 1.0 + xinf, -xinf, tau)


@njit(cache=True)
def _realised_path(dt, need, hours, x, drain, ageing, tau, stochastic, xinf, times, jumps, nev):
    """Walk m(t) over a step of dt hours from (hours, x).

    Returns (M, t_cross, x_end): the integral of m over the step, or up to the crossing
    time when it reaches ``need`` first (then t_cross < dt, M = need; else t_cross = dt),
    and X at the end. ``times`` (sorted, in [0, dt)) and ``jumps`` are the step's ``nev``
    contamination events (stochastic mode); the oil is changed at multiples of ``drain``
    service hours. Without ``stochastic``, X follows its expectation
    ``X_inf + (X - X_inf) e^{-s/tau}`` (and is reset at oil changes too).
    """
    beta = ageing / drain
    t = 0.0
    m = 0.0
    xx = x
    e_i = 0
    last_change = -(hours - math.floor(hours / drain) * drain)
    next_change = last_change + drain
    while t < dt:
        nxt = min(dt, next_change)
        if stochastic and e_i < nev and times[e_i] < nxt:
            nxt = times[e_i]
        d = nxt - t
        a0 = 1.0 + beta * (t - last_change)
        if stochastic:
            cc = 1.0
            dd = xx
        else:
            cc = 1.0 + xinf
            dd = xx - xinf
        piece = _seg_int(d, a0, beta, cc, dd, tau)
        if m + piece >= need:
            s = _seg_solve(need - m, d, a0, beta, cc, dd, tau)
            return need, t + s, (cc - 1.0) + dd * math.exp(-s / tau)
        m += piece
        xx = (cc - 1.0) + dd * math.exp(-d / tau)
        t = nxt
        if stochastic and e_i < nev and times[e_i] <= t:
            xx += jumps[e_i]
            e_i += 1
        if t >= next_change:
            xx = 0.0  # oil change (also at the step's end): fresh oil, particles gone
            last_change = next_change
            next_change += drain
    return m, dt, xx


@njit(cache=True)
def _first_event(a2, hm, u, umax, c_events, hcrit, terminal):
    """(log clearance of the first terminal event above u, its index; -1 if none below
    the table's end). G increases with clearance, so the first event of a hold is the one
    at the smallest clearance."""
    u_first = umax + 1.0
    mode = -1
    for e in range(4):
        if not terminal[e]:
            continue
        if e == 2:
            ue = _collapse_u(a2, hm, u, umax, hcrit)
        else:
            ue = math.log(c_events[e]) if c_events[e] > 0 else umax + 1.0
        ue = max(ue, u)
        if ue <= umax and ue < u_first:
            u_first = ue
            mode = e
    return u_first, mode


@njit(cache=True)
def scar_depth_kernel(volume, c0, radius, length):
    """:func:`scar_depth` for one scar, compiled: Newton on V(d), whose slope is
    dV/dd = 2 R L beta (the (d - c0) and c0 sin beta terms' derivatives cancel) [m]."""
    area = 2.0 * math.pi * radius * length
    if volume <= 0.0:
        return 0.0
    if volume >= area * c0:
        return c0 + volume / area
    rl = radius * length
    # small-scar closed form V ~ (4/3) sqrt(2/c0) R L d^1.5 as the start
    d = min((0.75 * volume / (rl * math.sqrt(2.0 / c0))) ** (2.0 / 3.0), 2.0 * c0)
    lo = 0.0
    hi = 2.0 * c0
    for _ in range(50):
        beta = math.acos(min(max(1.0 - d / c0, -1.0), 1.0))
        f = rl * (2.0 * beta * (d - c0) + 2.0 * c0 * math.sin(beta)) - volume
        if f > 0.0:
            hi = d
        else:
            lo = d
        fp = 2.0 * rl * beta
        dn = d - f / fp if fp > 0.0 else 0.5 * (lo + hi)
        if not (lo < dn < hi):
            dn = 0.5 * (lo + hi)
        if abs(dn - d) <= 1e-13 * c0:
            return dn
        d = dn
    return d


#: Columns of the per-unit constants ``U`` of :func:`degradation_step`.
U_MU, U_LOGSIG, U_C0, U_HCRIT, U_CEV, U_CFIRST, U_STOCH, U_NB, U_BREAK, U_SCALE = (
    0,
    1,
    2,
    3,
    4,
    8,
    9,
    10,
    11,
    12,
)
#: The unit's wear multiplier (read by the features' response, not by the kernel).
U_MULT = 14
#: Width of ``U`` (at most two layers: one break, two scales; then the multiplier).
U_WIDTH = 15
#: Columns of the per-unit state ``S``.
S_C, S_HOURS, S_X, S_ES, S_FAIL = 0, 1, 2, 3, 4
#: Entries of the configuration ``cfg``.
CFG_DT, CFG_DRAIN, CFG_AGEING, CFG_RATE, CFG_JUMP, CFG_TAU, CFG_AREA, CFG_HORIZON = range(8)
CFG_R, CFG_L = 8, 9
#: Growth entries of ``cfg``: run-in depth scale [m] (0: uniform growth), abrasive rate
#: coefficient per rpm [m^3/s per rpm in table units at h_min = h_ref], particle-size
#: exponent [-], log h_ref [log m].
CFG_RUNIN, CFG_ABR, CFG_BETA, CFG_LHREF = 10, 11, 12, 13
#: Length of ``cfg``.
CFG_WIDTH = 14
#: Reference film of the abrasion law [m] and its speed [rpm] (``abrasion_um_per_kh``).
ABRASION_HREF = 1e-6
ABRASION_RPM_REF = 2250.0
#: Hardness the abrasion rate is quoted on [HV] (the default bimetal shell's lining).
ABRASION_HV_REF = 40.0


def make_cfg(physics, radius, length, k_table, h_table_hv, dt=None, horizon_h=1e9):
    """The configuration vector ``cfg`` of :func:`degradation_step` for ``physics`` (an
    :class:`envs.backend.EnvPhysics`) and a bearing of ``radius`` x ``length`` [m] on a
    table computed with the wear coefficient ``k_table`` and hardness ``h_table_hv``;
    ``dt`` [h] overrides the physics' step."""
    ph = physics
    area = 2.0 * math.pi * radius * length
    cfg = np.zeros(CFG_WIDTH)
    cfg[:CFG_RUNIN] = (
        ph.hours_per_step if dt is None else float(dt),
        ph.oil_drain_h,
        ph.oil_ageing,
        ph.contamination_rate_per_kh / 1000.0,
        ph.contamination_jump_mean,
        ph.contamination_tau_h,
        area,
        horizon_h,
        radius,
        length,
    )
    if ph.wear_growth == "run-in":
        cfg[CFG_RUNIN] = ph.run_in_depth_um * 1e-6
        # abrasion_um_per_kh of mean depth at the reference (h_ref, rpm_ref, 40 HV, a
        # multiplier of 1, fresh oil) as a volume rate in table units: the kernel's layer
        # scale (K_v1 / K_table) (H_table / H_layer) mult accel brings it back
        per_s = ph.abrasion_um_per_kh * 1e-6 / 1000.0 / 3600.0 * area
        cfg[CFG_ABR] = (per_s * (ABRASION_HV_REF / h_table_hv)
                        * (k_table / ph.wear_coefficient) / ABRASION_RPM_REF)  # fmt: skip
        cfg[CFG_BETA] = ph.abrasion_size_exponent
        cfg[CFG_LHREF] = math.log(ABRASION_HREF)
    return cfg


#: Columns of ``out``.
O_C, O_HOURS, O_X, O_DT, O_FAIL, O_RUL, O_NEXT, O_RATE, O_FACTOR, O_ES, O_SCAR, O_LAYER = range(12)
#: The mixed-lubrication (asperity) part of ``O_RATE`` (after the run-in, without the
#: abrasion; equal to ``O_RATE`` under uniform growth), read by the AE channel.
O_RATE_MIX = 12
#: Width of ``out``.
OUT_WIDTH = 13


#: Rows of the per-unit profile cache ``cache[n]`` of :func:`degradation_step_cached`:
#: the profile's log rate and h_min at the clearance nodes, the node-interval life
#: integrals, and the key (speed, load, viscosity, log roughness, valid flag), then the
#: first event's last node-to-event piece (its log clearance and G).
C_LR, C_HM, C_PIECES, C_KEY = range(4)
#: Row of the run-in piece cache (:func:`_g_between`'s ``rc``: ``3 * RUNIN_SLOTS``
#: entries of start, end and G).
C_RUNIN = 4


def new_cache(n, n_nodes):
    """An empty (all invalid) profile cache for ``n`` units on a table of ``n_nodes``
    clearance nodes (:func:`degradation_step_cached`)."""
    cache = np.zeros((n, 5, max(int(n_nodes), 7, 3 * RUNIN_SLOTS)))
    cache[:, C_PIECES] = np.nan
    cache[:, C_KEY, 5:7] = np.nan
    cache[:, C_RUNIN] = np.nan
    return cache


@njit(cache=True)
def degradation_step(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                     terminal, commit, out):  # fmt: skip
    """Advance the units ``idx`` by one step of ``cfg[CFG_DT]`` hours (see the module
    docstring); :func:`degradation_step_cached` is the same step with the profile cached
    per unit (bit-identical results).

    Parameters
    ----------
    lt, a0, a1, a2, a3, rax
        Life table and axes (:func:`life_profile`).
    idx : ndarray (M,) of int
        Rows of ``U`` and ``S`` to advance.
    speed, load : ndarray (M,)
        Set-point of each [rpm], [N m].
    U : ndarray (N, U_WIDTH)
        Per-unit constants: viscosity [Pa s], log roughness, initial clearance [m],
        film-collapse h_min [m], the clearances of the four :data:`EVENTS` [m] (<= 0 where
        the shell has no such layer; the film-collapse column unused), clearance rise to
        the nearest clearance-defined terminal event [m] (health index), stochastic flag,
        number of layer breaks, the break (log clearance), the layers' rate scales (table
        rate to the unit's).
    S : ndarray (N, 5)
        State: clearance [m], service hours, contamination level, health index, failure
        code; updated in place when ``commit``.
    anchors : ndarray (M, 2)
        Full fidelity: the simulator's rate and h_min over the table's at the clearance
        now (1 for the surrogate).
    uniforms : ndarray (M, 7)
        Uniform draws of the step: the Poisson count (at most 3 events a step), three
        times, three jumps.
    cfg : ndarray (CFG_WIDTH,)
        Step [h], oil drain interval [h], oil ageing [-], contamination events per hour,
        mean jump [-], decay time [h], A = 2 pi R L [m^2], RUL horizon [h], R, L [m],
        then the growth entries ``CFG_RUNIN`` ... (:func:`make_cfg` builds it).
    terminal : ndarray (4,) of bool
        Which events end the episode.
    out : ndarray (M, OUT_WIDTH)
        Receives per unit: new clearance [m], service hours, contamination level, hours
        elapsed (dt, or the crossing time), failure code (0 or 1 + event index), RUL [h]
        after the step (0 at failure, inf if never), code of the event the hold ends in,
        the unit's wear rate at the new clearance without m(t) [m^3/h], m(t) now, health
        index, scar depth [m], index of the layer at the scar's bottom (len = steel), the
        mixed-lubrication part of the rate (``O_RATE_MIX``).
    """
    _step_units(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                terminal, commit, out, np.empty((0, 5, 7)))  # fmt: skip


@njit(cache=True)
def degradation_step_cached(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms,
                            cfg, terminal, commit, out, cache):  # fmt: skip
    """:func:`degradation_step` with a per-unit cache of the life profile.

    ``cache`` (N, 5, >= n2), from :func:`new_cache`, keeps for each unit the profile of
    its last set-point (:func:`life_profile`'s log rates and h_min, rows ``C_LR`` and
    ``C_HM``), the life integrals G between consecutive clearance nodes (``C_PIECES``,
    filled as they are first needed) and the key they hold for (``C_KEY``: speed, load,
    viscosity, log roughness, and 1 where valid; then the G from the node below the first
    event to it, and that event's log clearance), and under the run-in the G of the run-in
    pieces (``C_RUNIN``, :func:`_g_between`). The profile depends on nothing else
    (the oil's age and contamination act through m(t), outside it), and the pieces only on
    the profile and the unit's layer breaks and scales, so a unit held at a set-point
    reuses them: the same arithmetic on the same numbers, bit-identical to
    :func:`degradation_step`. A new unit in a slot must invalidate its row
    (``cache[n, C_KEY, 4] = 0``: :meth:`envs.batch.UnitBatch.set_unit` does). Full
    fidelity's anchored rows (``anchors`` not 1) bypass the cache.
    """
    _step_units(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                terminal, commit, out, cache)  # fmt: skip


@njit(cache=True)
def _step_units(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                terminal, commit, out, cache):  # fmt: skip
    """The units one after the other, with one set of scratch arrays."""
    n2 = a2.shape[0]
    la0 = np.log(a0)
    lr_own = np.empty(n2)
    hm_own = np.empty(n2)
    gcum = np.empty(n2)
    w = np.empty(4)
    times = np.empty(3)
    jumps = np.empty(3)
    dt = cfg[CFG_DT]
    for m in range(idx.shape[0]):
        _step_one(m, lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                  terminal, commit, out, cache, la0, lr_own, hm_own, gcum, w, times,
                  jumps, dt)  # fmt: skip


@njit(cache=True, parallel=True)
def degradation_step_parallel(lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors,
                              uniforms, cfg, terminal, commit, out, cache):  # fmt: skip
    """:func:`degradation_step_cached` with the units spread over numba's threads
    (``prange``). Each unit is computed by the same code on its own scratch arrays and
    writes only its own rows of ``S``, ``out`` and ``cache``, so the results are
    bit-identical to the serial kernel whatever the number of threads; ``idx`` must not
    repeat a unit."""
    n2 = a2.shape[0]
    la0 = np.log(a0)
    dt = cfg[CFG_DT]
    for m in prange(idx.shape[0]):
        _step_one(m, lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
                  terminal, commit, out, cache, la0, np.empty(n2), np.empty(n2), np.empty(n2),
                  np.empty(4), np.empty(3), np.empty(3), dt)  # fmt: skip


@njit(cache=True)
def _step_one(m, lt, a0, a1, a2, a3, rax, idx, speed, load, U, S, anchors, uniforms, cfg,
              terminal, commit, out, cache, la0, lr_own, hm_own, gcum, w, times,
              jumps, dt):  # fmt: skip
    """Advance the unit ``idx[m]`` by ``dt`` hours (:func:`degradation_step`, whose
    ``cfg[CFG_DT]`` the callers pass; the vector env's step passes 0 for its auto-reset
    units), with the scratch arrays given."""
    n2 = a2.shape[0]
    use_cache = cache.shape[0] > 0
    no_pieces = lr_own[:0]
    umax = a2[n2 - 1]
    drain = cfg[CFG_DRAIN]
    ageing = cfg[CFG_AGEING]
    rate_per_h = cfg[CFG_RATE]
    jump_mean = cfg[CFG_JUMP]
    tau = cfg[CFG_TAU]
    area = cfg[CFG_AREA]
    xinf = rate_per_h * jump_mean * tau
    n = idx[m]
    u_row = U[n]
    # the growth parameters, in the order of the GP_* indices (a tuple: no allocation)
    gp = (cfg[CFG_RUNIN], u_row[U_C0], cfg[CFG_ABR] * speed[m], cfg[CFG_BETA], cfg[CFG_LHREF])
    nb = int(u_row[U_NB])
    br = u_row[U_BREAK : U_BREAK + nb]
    sc = u_row[U_SCALE : U_SCALE + nb + 1]
    cev = u_row[U_CEV : U_CEV + 4]
    hcrit = u_row[U_HCRIT]
    stochastic = u_row[U_STOCH] > 0.5
    anchored = anchors[m, 0] != 1.0 or anchors[m, 1] != 1.0
    if use_cache and not anchored:
        lr = cache[n, C_LR, :n2]
        hm = cache[n, C_HM, :n2]
        pieces = cache[n, C_PIECES, :n2]
        rc = cache[n, C_RUNIN, : 3 * RUNIN_SLOTS]
        key = cache[n, C_KEY]
        memo = key[5:7]
        if not (key[4] == 1.0 and key[0] == speed[m] and key[1] == load[m]
                and key[2] == u_row[U_MU] and key[3] == u_row[U_LOGSIG]):  # fmt: skip
            life_profile(lt, a0, a1, a2, a3, rax, speed[m], load[m], u_row[U_MU],
                         u_row[U_LOGSIG], lr, hm, la0)  # fmt: skip
            pieces[:] = np.nan
            memo[:] = np.nan
            rc[:] = np.nan
            key[0] = speed[m]
            key[1] = load[m]
            key[2] = u_row[U_MU]
            key[3] = u_row[U_LOGSIG]
            key[4] = 1.0
    else:
        lr = lr_own
        hm = hm_own
        pieces = no_pieces
        memo = no_pieces
        rc = no_pieces
        life_profile(lt, a0, a1, a2, a3, rax, speed[m], load[m], u_row[U_MU],
                     u_row[U_LOGSIG], lr, hm, la0)  # fmt: skip
        if anchored:
            for k in range(n2):
                r = max(math.exp(lr[k]) - RATE_EPS, 0.0) * anchors[m, 0]
                lr[k] = math.log(r + RATE_EPS)
                hm[k] = hm[k] + math.log(anchors[m, 1])
    c_now = S[n, S_C]
    hours = S[n, S_HOURS]
    x = S[n, S_X]
    u_now = math.log(c_now)
    u_first, mode = _first_event(a2, hm, u_now, umax, cev, hcrit, terminal)
    # G only as far as it is needed: the nodes up to the first event
    _g_cum(a2, lr, u_now, min(u_first, umax), br, sc, area, w, gcum, pieces, hm, gp, rc)
    if mode < 0:
        g_first = math.inf
    elif memo.shape[0] > 0:
        g_first = _g_to_memo(a2, lr, u_now, u_first, gcum, br, sc, area, w, memo, hm, gp)
    else:
        g_first = _g_to(a2, lr, u_now, u_first, gcum, br, sc, area, w, hm, gp)
    nev = 0
    if stochastic and dt > 0.0:
        mean_n = rate_per_h * dt
        p = math.exp(-mean_n)
        cdf = p
        while uniforms[m, 0] > cdf and nev < 3:
            nev += 1
            p *= mean_n / nev
            cdf += p
        for i in range(nev):
            times[i] = uniforms[m, 1 + i] * dt
        for i in range(nev):
            for k2 in range(i + 1, nev):
                if times[k2] < times[i]:
                    tmp = times[i]
                    times[i] = times[k2]
                    times[k2] = tmp
        for i in range(nev):
            jumps[i] = -jump_mean * math.log(1.0 - uniforms[m, 4 + i])
    mtot, tcross, xe = _realised_path(dt, g_first, hours, x, drain, ageing, tau, stochastic,
                                      xinf, times, jumps, nev)  # fmt: skip
    failed = mode >= 0 and mtot >= g_first
    if failed:
        u_new = u_first
    elif mtot > 0.0:
        u_new = _invert_g(a2, lr, u_now, mtot, umax, gcum, br, sc, area, w, hm, gp)
    else:
        u_new = u_now
    c_new = math.exp(u_new)
    h_new = hours + tcross
    out[m, O_C] = c_new
    out[m, O_HOURS] = h_new
    out[m, O_X] = xe
    out[m, O_DT] = tcross
    out[m, O_FAIL] = (mode + 1) if failed else 0
    li = 0
    while li < nb and br[li] <= u_new:
        li += 1
    # the rate at the new clearance (_q_at's arithmetic), its asperity part kept apart
    r_mix = _rate_at(a2, lr, u_new, w)
    if gp[GP_DR] > 0.0:
        r_mix = r_mix * _runin_factor(c_new, gp)
    r_all = r_mix + _abrasion(_log_hmin_at(a2, hm, u_new), gp) if gp[GP_ABR] > 0.0 else r_mix
    out[m, O_RATE] = r_all * sc[li] * 3600.0
    out[m, O_RATE_MIX] = r_mix * sc[li] * 3600.0
    age = h_new - math.floor(h_new / drain) * drain
    out[m, O_FACTOR] = (1.0 + ageing * age / drain) * (1.0 + xe)
    c0 = u_row[U_C0]
    vol = (c_new - c0) * area
    scar = scar_depth_kernel(vol, c0, cfg[CFG_R], cfg[CFG_L])
    out[m, O_SCAR] = scar
    lin = cev[1]
    out[m, O_LAYER] = nb + 1 if (lin > 0.0 and c_new >= lin * (1.0 - 1e-12)) else li
    es = 1.0 - (c_new - c0) / u_row[U_CFIRST]
    es = min(S[n, S_ES], min(max(es, 0.0), 1.0))
    if failed:
        es = 0.0
        out[m, O_RUL] = 0.0
    else:
        out[m, O_RUL] = _expected_time(g_first - mtot, h_new, xe, drain, ageing, xinf, tau,
                                       cfg[CFG_HORIZON])  # fmt: skip
    # the event the hold ends in; none if it never ends (G infinite: no wear)
    out[m, O_NEXT] = mode + 1 if (failed or g_first < math.inf) else 0
    out[m, O_ES] = es
    if commit:
        S[n, S_C] = c_new
        S[n, S_HOURS] = h_new
        S[n, S_X] = xe
        S[n, S_ES] = es
        S[n, S_FAIL] = out[m, O_FAIL]
