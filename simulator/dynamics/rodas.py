"""The L-stable Rosenbrock integrator RODAS3 of the coupled dynamics, compiled.

The squeeze film makes the coupled system stiff (time constants down to 1e-10 s), so it
is integrated with RODAS3 (Sandu et al. 1997, Atmos. Environ. 31:3459; Hairer & Wanner
1996, sec. IV.7): in-place LU with partial pivoting, the stage solves, step-size control,
and dense output (state by cubic Hermite, force by a shape-preserving cubic through the
step-end values).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from simulator import layout as ix
from simulator.bearing.contact import contact_force
from simulator.dynamics.coupled import (
    _accel_ctx,
    _coupled_jac,
    _film_linearization,
    _journal_kin,
    _rhs_ctx,
    film_asperity,
)
from simulator.engine.crank import theta_context, theta_context_d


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
    n = ix.N_COUPLED
    nout = theta_out.shape[0]
    Fo = np.full((nout, 2), np.nan)
    fo_k = -1
    gam = 0.5
    cs = np.empty(8)
    for k in range(4):
        cs[2 * k] = math.cos(P[ix.TDC0 + k])
        cs[2 * k + 1] = math.sin(P[ix.TDC0 + k])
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
                hf = P[ix.BRG_C] - math.sqrt(y[1] * y[1] + y[2] * y[2])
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
