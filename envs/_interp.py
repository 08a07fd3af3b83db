"""Compiled interpolation of the surrogate table (one kernel for single and vector envs,
so that both give bit-identical numbers): multilinear for the responses, cubic in log
speed and log clearance for the log wear rate; and the draw of feature vectors from the
table's feature bank (:func:`draw_features`)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["interp_table", "draw_features", "RATE_EPS", "soft_log_rate"]

#: Offset of the interpolated wear rate, ``log(rate + RATE_EPS)`` [m^3/s]: 1e-3 of the rate
#: that takes a nominal bearing to the 4x failure limit in the 1000-step time limit
#: (0.905 mm^3/h, ``tests/envs/test_surrogate_accuracy.py``). Below the Greenwood-Tripp
#: cut-off (film above 6 sigma all cycle) a node's rate is exactly zero; in plain log
#: space that is a cliff that pulls its neighbours' interpolants down by orders of
#: magnitude. With the offset the interpolant is smooth there, and rates that matter
#: (above ~1e-3 of that floor) keep their relative accuracy.
RATE_EPS = 2.5e-16


def soft_log_rate(log_rate):
    """``log(rate + RATE_EPS)`` from a table's ``log(max(rate, 1e-40))``."""
    return np.log(np.exp(np.asarray(log_rate, dtype=np.float64)) + RATE_EPS)


@njit(cache=True)
def _locate(ax, x):
    n = ax.shape[0]
    if x <= ax[0]:
        return 0, 0.0
    if x >= ax[n - 1]:
        return n - 2, 1.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ax[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - ax[lo]) / (ax[lo + 1] - ax[lo])


@njit(cache=True)
def _cubic_weights(ax, x, w):
    """Weights of the 4-point Lagrange (cubic) interpolation on the increasing axis
    ``ax`` at ``x`` (clamped to the axis), stencil of the interval's two nodes and one
    on each side, shifted inwards at the ends; ``w`` receives them. Linear weights (two
    of four) on axes of fewer than 4 nodes. Returns the stencil's first index."""
    n = ax.shape[0]
    i, f = _locate(ax, x)
    if n < 4:
        w[0] = 1.0 - f
        w[1] = f
        w[2] = 0.0
        w[3] = 0.0
        return i
    s = min(max(i - 1, 0), n - 4)
    xc = min(max(x, ax[0]), ax[n - 1])
    for a in range(4):
        v = 1.0
        for b in range(4):
            if b != a:
                v *= (xc - ax[s + b]) / (ax[s + a] - ax[s + b])
        w[a] = v
    return s


@njit(cache=True)
def interp_table(table, a0, a1, a2, a3, rough_ax, q, n_rough, out, rate):
    """Interpolate the packed table at query rows ``q`` (N, 5).

    Parameters
    ----------
    table : ndarray (n0, n1, n2, n3, K)
        Packed node values; the first ``n_rough`` columns are :func:`soft_log_rate` wear
        rates on ``rough_ax`` (log roughness), the rest are interpolated as they are.
    a0..a3 : ndarray
        Axes (speed, load, log clearance, viscosity).
    q : ndarray (N, 5)
        Queries: speed, load, log clearance, viscosity, log roughness.
    out : ndarray (N, K - n_rough)
        Receives the other columns.
    rate : ndarray (N,)
        Receives the wear rate: exp of the log rate, interpolated with 4-point Lagrange
        cubics in log speed and log clearance (:func:`_cubic_weights`), linearly in load,
        viscosity and log roughness.
    """
    K = table.shape[4]
    la0 = np.log(a0)
    ws = np.empty(4)
    wl = np.empty(4)
    wc = np.empty(4)
    wv = np.empty(4)
    for n in range(q.shape[0]):
        i0, f0 = _locate(a0, q[n, 0])
        i1, f1 = _locate(a1, q[n, 1])
        i2, f2 = _locate(a2, q[n, 2])
        i3, f3 = _locate(a3, q[n, 3])
        j, fr = _locate(rough_ax, q[n, 4])
        for k in range(K - n_rough):
            out[n, k] = 0.0
        # everything but the wear rate: multilinear over the 16 corners
        for c in range(16):
            b0 = c & 1
            b1 = (c >> 1) & 1
            b2 = (c >> 2) & 1
            b3 = (c >> 3) & 1
            w = (f0 if b0 else 1.0 - f0) * (f1 if b1 else 1.0 - f1)
            w *= (f2 if b2 else 1.0 - f2) * (f3 if b3 else 1.0 - f3)
            if w == 0.0:
                continue
            row = table[i0 + b0, i1 + b1, i2 + b2, i3 + b3]
            for k in range(n_rough, K):
                out[n, k - n_rough] += w * row[k]
        # log wear rate: tensor cubic in log speed, load, log clearance and viscosity (it
        # is curved along each and across them: multilinear was 1-3 % low between nodes),
        # linear in log sigma
        s0 = _cubic_weights(la0, math.log(q[n, 0]), ws)
        s1 = _cubic_weights(a1, q[n, 1], wl)
        s2 = _cubic_weights(a2, q[n, 2], wc)
        s3 = _cubic_weights(a3, q[n, 3], wv)
        lr0 = 0.0
        lr1 = 0.0
        for p0 in range(4):
            if ws[p0] == 0.0:
                continue
            for p1 in range(4):
                if wl[p1] == 0.0:
                    continue
                for p2 in range(4):
                    if wc[p2] == 0.0:
                        continue
                    for p3 in range(4):
                        if wv[p3] == 0.0:
                            continue
                        w = ws[p0] * wl[p1] * wc[p2] * wv[p3]
                        row = table[s0 + p0, s1 + p1, s2 + p2, s3 + p3]
                        lr0 += w * row[j]
                        lr1 += w * row[j + 1]
        v = lr0 * (1.0 - fr) + lr1 * fr
        rate[n] = max(math.exp(v) - RATE_EPS, 0.0)


@njit(cache=True)
def draw_features(mu, res, a0, a1, a2, a3, q, sidx, u, log_mask, out):
    """Draw one feature vector per query row from the table's feature bank.

    Parameters
    ----------
    mu : ndarray (n0, n1, n2, n3, S, F)
        Each bank structure's mean feature vector at every node, transformed space
        (:mod:`envs._nodes`).
    res : ndarray (n0, n1, n2, n3, R, F)
        Residual vectors (whole full-pipeline windows) at every node, transformed space.
    a0..a3 : ndarray
        Axes (speed, load, log clearance, viscosity).
    q : ndarray (N, >= 4)
        Queries: speed, load, log clearance, viscosity.
    sidx : ndarray (N,) of int64
        Each row's structure index into the bank.
    u : ndarray (N, 2)
        Uniforms in [0, 1): ``u[:, 0]`` picks the corner of the query's cell whose
        residual is used, with probability equal to its multilinear weight (so the
        residual distribution is the weight-mixture of the corners'); ``u[:, 1]`` picks
        the residual vector there, uniformly among R.
    log_mask : ndarray (F,) of bool
        Features stored as logs (mapped back by exp).
    out : ndarray (N, F)
        Receives the features: the structure mean interpolated multilinearly plus the
        picked residual, mapped back to feature units.
    """
    nf = mu.shape[5]
    nr = res.shape[4]
    for n in range(q.shape[0]):
        i0, f0 = _locate(a0, q[n, 0])
        i1, f1 = _locate(a1, q[n, 1])
        i2, f2 = _locate(a2, q[n, 2])
        i3, f3 = _locate(a3, q[n, 3])
        s = sidx[n]
        for k in range(nf):
            out[n, k] = 0.0
        pick = -1
        cum = 0.0
        last = 0
        for c in range(16):
            b0 = c & 1
            b1 = (c >> 1) & 1
            b2 = (c >> 2) & 1
            b3 = (c >> 3) & 1
            w = (f0 if b0 else 1.0 - f0) * (f1 if b1 else 1.0 - f1)
            w *= (f2 if b2 else 1.0 - f2) * (f3 if b3 else 1.0 - f3)
            if w == 0.0:
                continue
            last = c
            cum += w
            if pick < 0 and u[n, 0] < cum:
                pick = c
            for k in range(nf):
                out[n, k] += w * mu[i0 + b0, i1 + b1, i2 + b2, i3 + b3, s, k]
        if pick < 0:  # rounding: the weights summed to just under u
            pick = last
        r = min(int(u[n, 1] * nr), nr - 1)
        row = res[i0 + (pick & 1), i1 + ((pick >> 1) & 1), i2 + ((pick >> 2) & 1),
                  i3 + ((pick >> 3) & 1), r]  # fmt: skip
        for k in range(nf):
            v = out[n, k] + row[k]
            out[n, k] = math.exp(v) if log_mask[k] else v
