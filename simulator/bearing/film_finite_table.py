"""Finite-length film force from an impedance table computed with the FD Reynolds solver.

The table (``finite_table.npz`` next to this module, checked by its SHA-256) holds the
correction ``(a, b)`` of the short-bearing force over ``u = -ln(1 - eps)``, the angle
``delta`` of ``v_s`` from ``e`` and ``L/D``; :func:`_finite_ratio` interpolates it
tricubically (Lagrange) for :func:`finite_squeeze_force`, and with ``order`` 1 and 2 adds
the derivatives in delta and u for the Jacobians, and :func:`build_finite_table` recomputes it with
:func:`simulator.bearing.reynolds.solve_reynolds`.
"""

from __future__ import annotations

import math
import os

import numpy as np
from numba import njit

from simulator.bearing.film_closed_form import _PI, _short_jac_core, short_squeeze_force

__all__ = [
    "finite_squeeze_force",
]


#: Table file shipped in the package (see :func:`build_finite_table`).
FINITE_TABLE_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "finite_table.npz")


#: Grids of the finite table: u = -ln(1 - eps), delta = angle of v_s from e
#: (0..pi), lam = L/D.  Uniform in each variable (uniform in u clusters the
#: eccentricity nodes towards contact: 1 - eps shrinks by e^0.3 per node).
_FT_DU = 0.3


_FT_NU = 26


_FT_U = _FT_DU * np.arange(_FT_NU)  # eps 0 .. 0.99945 (u 0 .. 7.5)


#: delta nodes cluster at pi/2 (where the half circle's end crosses the minimum
#: film and (a, b) change over a width ~sqrt(1 - eps) in delta):
#: delta = pi/2 + (pi/2) sinh(beta x)/sinh(beta), x uniform in [-1, 1];
#: steps 0.55 deg at pi/2, 15 deg at 0 and pi.
_FT_ND = 49


_FT_BETA = 4.0


_FT_DX = 2.0 / (_FT_ND - 1)


_FT_SB = math.sinh(_FT_BETA)


_FT_D = 0.5 * math.pi * (1.0 + np.sinh(_FT_BETA * np.linspace(-1.0, 1.0, _FT_ND)) / _FT_SB)


_FT_D[0], _FT_D[-1] = 0.0, math.pi


_FT_LAM = np.linspace(0.2, 1.0, 9)  # L/D 0.2 .. 1.0


_FT_UMAX = _FT_DU * (_FT_NU - 1)


#: Validity range of the finite model.
FINITE_LD_RANGE = (0.2, 1.0)


FINITE_EPS_MAX = 1.0 - math.exp(-_FT_UMAX)


#: SHA-256 of the table contents (``a`` then ``b`` as little-endian float64).
#: numba freezes the table into the compiled (and disk-cached) functions, and
#: its cache is invalidated only when *this file* changes: regenerating the
#: table therefore requires updating this constant, which the import check
#: below enforces.
_FINITE_TABLE_SHA256 = "5a213daa676b1bb619a38dfda85cc8f5388fb519b39254367e91323b2edefa9b"


def _table_digest(a, b):
    import hashlib

    return hashlib.sha256(
        np.ascontiguousarray(a, dtype="<f8").tobytes()
        + np.ascontiguousarray(b, dtype="<f8").tobytes()
    ).hexdigest()


def _load_finite_table(path=FINITE_TABLE_PATH, check=True):
    shape = (_FT_U.size, _FT_D.size, _FT_LAM.size)
    with np.load(path) as z:
        a = np.ascontiguousarray(z["a"], dtype=np.float64)
        b = np.ascontiguousarray(z["b"], dtype=np.float64)
    if a.shape != shape or b.shape != shape:
        raise RuntimeError(f"{path}: table shape {a.shape} != expected {shape}")
    if check and _table_digest(a, b) != _FINITE_TABLE_SHA256:
        raise RuntimeError(
            f"{path} does not match _FINITE_TABLE_SHA256 in {__file__}; after "
            "regenerating the table update the constant (this also invalidates "
            "numba's on-disk cache)"
        )
    return a, b


_FT_A, _FT_B = _load_finite_table()


@njit(cache=True)
def _lagr4(x, x0, dx, n):
    """Start index and 4-point Lagrange weights on a uniform grid (clamped)."""
    s = (x - x0) / dx
    if s < 0.0:
        s = 0.0
    if s > n - 1.0:
        s = n - 1.0
    i0 = int(math.floor(s)) - 1
    if i0 < 0:
        i0 = 0
    if i0 > n - 4:
        i0 = n - 4
    t = s - i0
    w0 = -(t - 1.0) * (t - 2.0) * (t - 3.0) / 6.0
    w1 = t * (t - 2.0) * (t - 3.0) / 2.0
    w2 = -t * (t - 1.0) * (t - 3.0) / 2.0
    w3 = t * (t - 1.0) * (t - 2.0) / 6.0
    return i0, w0, w1, w2, w3


@njit(cache=True)
def _ft_dmap(dlt):
    """Table coordinate x in [-1, 1] of delta in [0, pi] and dx/d delta."""
    q = _FT_SB * (dlt - 0.5 * _PI) / (0.5 * _PI)
    x = min(max(math.asinh(q) / _FT_BETA, -1.0), 1.0)
    return x, _FT_SB / (_FT_BETA * 0.5 * _PI * math.sqrt(1.0 + q * q))


@njit(cache=True)
def _finite_correction(eps, dlt, L, R, order):
    """The table correction at eccentricity ratio ``eps``, signed angle ``dlt`` of
    ``v_s`` from ``e`` and ``L/D``, with its derivatives by ``order`` (see
    :func:`_finite_ratio`): the table is read at ``|delta|`` (``a`` and ``d a/du`` are
    even in delta, ``b`` and ``d a/d delta`` odd; ``d b/d delta`` even) and
    ``L/D < 0.2`` blends quadratically to the short bearing (``a = 1, b = 0``). Shared
    by the force and both Jacobians.

    Returns
    -------
    a, b, da, db, ua, ub : float
        As :func:`_finite_ratio`, at the signed delta and the actual L/D.
    """
    sgn = 1.0
    if dlt < 0.0:
        dlt = -dlt
        sgn = -1.0
    u = -math.log1p(-eps)
    lam = L / (2.0 * R)
    if lam < 0.2:
        a, b, da, db, ua, ub = _finite_ratio(u, dlt, 0.2, _FT_A, _FT_B, order)
        s2 = (lam / 0.2) * (lam / 0.2)
        a = 1.0 + (a - 1.0) * s2
        b = b * s2
        da = da * s2
        db = db * s2
        ua = ua * s2
        ub = ub * s2
    else:
        a, b, da, db, ua, ub = _finite_ratio(u, dlt, lam, _FT_A, _FT_B, order)
    return a, b * sgn, da * sgn, db, ua, ub * sgn


@njit(cache=True)
def finite_squeeze_force(ex, ey, vx, vy, R, L, c, mu):
    """Finite-length film force from an FD-computed impedance table.

    ``F = |F_s| (a u_hat + b u_hat_perp)`` where ``F_s`` is the short-bearing
    force (:func:`short_squeeze_force`, same arguments), ``u_hat`` its unit
    vector and ``u_hat_perp = z_hat x u_hat``.  The correction ``(a, b)`` was
    computed once with :func:`simulator.bearing.reynolds.solve_reynolds`
    (half-Sommerfeld, Richardson-extrapolated from two grids, theta refined
    near contact) over ``eps`` in [0, 0.99945] (uniform in ``-ln(1 - eps)``),
    the angle ``delta`` of ``v_s`` from ``e`` in [0, pi] (``delta < 0`` by
    reflection; nodes clustered at pi/2) and ``L/D`` in [0.2, 1.0], and is
    interpolated tricubically.  Outside the table: ``eps > 0.99945`` scales
    the last row's correction by ``(1 - eps)/(1 - 0.99945)`` (the locally
    long film of the contact limit, where ``(a, b) ~ 1 - eps``);
    ``L/D < 0.2`` blends quadratically to the short bearing, ``a = 1, b = 0``;
    ``L/D > 1`` keeps the L/D = 1 correction: smooth, never NaN, but only
    validated inside the table.

    Parameters
    ----------
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    vx, vy : float
        Pure-squeeze velocity ``v_s`` [m/s].
    R, L, c : float
        Radius, length and radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].

    Returns
    -------
    Fx, Fy : float
        Film force on the journal [N].
    """
    # short-bearing force (same values as short_squeeze_force) and the angles
    fx, fy, _, _, _, _, eps, dlt = _short_jac_core(ex, ey, vx, vy, R, L, c, mu)
    fm = math.hypot(fx, fy)
    if fm == 0.0:
        return 0.0, 0.0
    a, b, _, _, _, _ = _finite_correction(eps, dlt, L, R, 0)
    ux = fx / fm
    uy = fy / fm
    return fm * (a * ux - b * uy), fm * (a * uy + b * ux)


@njit(cache=True)
def _lagr4_d(x, x0, dx, n):
    """As :func:`_lagr4`, plus the x-derivatives of the four weights (0 where clamped)."""
    s = (x - x0) / dx
    clamped = False
    if s < 0.0:
        s = 0.0
        clamped = True
    if s > n - 1.0:
        s = n - 1.0
        clamped = True
    i0 = int(math.floor(s)) - 1
    if i0 < 0:
        i0 = 0
    if i0 > n - 4:
        i0 = n - 4
    t = s - i0
    a = t - 1.0
    b = t - 2.0
    d = t - 3.0
    w0 = -a * b * d / 6.0
    w1 = t * b * d / 2.0
    w2 = -t * a * d / 2.0
    w3 = t * a * b / 6.0
    if clamped:
        return i0, w0, w1, w2, w3, 0.0, 0.0, 0.0, 0.0
    g = 1.0 / dx
    d0 = -(b * d + a * d + a * b) / 6.0 * g
    d1 = (b * d + t * d + t * b) / 2.0 * g
    d2 = -(a * d + t * d + t * a) / 2.0 * g
    d3 = (a * b + t * b + t * a) / 6.0 * g
    return i0, w0, w1, w2, w3, d0, d1, d2, d3


@njit(cache=True)
def _finite_ratio(u, dlt, lam, A, B, order):
    """Tricubic (Lagrange) interpolation of the (a, b) correction table and, by
    ``order``, its derivatives: 0 the values only, 1 also d/d delta, 2 also d/du.

    One kernel for the three uses (the film force, its velocity Jacobian, its radial
    derivative): the Lagrange sums over the table are shared, the derivative weights
    and their sums are formed only at the orders that ask for them.

    Returns
    -------
    a, b, da, db, ua, ub : float
        Correction, its delta-derivative [1/rad] (zero at order 0) and its
        u-derivative (zero below order 2).
    """
    if order >= 2:
        iu, u0, u1, u2, u3, h0, h1, h2, h3 = _lagr4_d(u, 0.0, _FT_DU, _FT_NU)
    else:
        iu, u0, u1, u2, u3 = _lagr4(u, 0.0, _FT_DU, _FT_NU)
        h0 = h1 = h2 = h3 = 0.0
    x, xd = _ft_dmap(dlt)
    if order >= 1:
        idl, d0, d1, d2, d3, g0, g1, g2, g3 = _lagr4_d(x, -1.0, _FT_DX, _FT_ND)
    else:
        idl, d0, d1, d2, d3 = _lagr4(x, -1.0, _FT_DX, _FT_ND)
        g0 = g1 = g2 = g3 = 0.0
    il, l0, l1, l2, l3 = _lagr4(lam, 0.2, 0.1, 9)
    wu = (u0, u1, u2, u3)
    hu = (h0, h1, h2, h3)
    wd = (d0, d1, d2, d3)
    gd = (g0, g1, g2, g3)
    a = 0.0
    b = 0.0
    da = 0.0
    db = 0.0
    ua = 0.0
    ub = 0.0
    for p in range(4):
        for q in range(4):
            i = iu + p
            j = idl + q
            sa = l0 * A[i, j, il] + l1 * A[i, j, il + 1]
            sa = sa + l2 * A[i, j, il + 2] + l3 * A[i, j, il + 3]
            sb = l0 * B[i, j, il] + l1 * B[i, j, il + 1]
            sb = sb + l2 * B[i, j, il + 2] + l3 * B[i, j, il + 3]
            wpq = wu[p] * wd[q]
            a += wpq * sa
            b += wpq * sb
            if order >= 1:
                gpq = wu[p] * gd[q]
                da += gpq * sa
                db += gpq * sb
            if order >= 2:
                hpq = hu[p] * wd[q]
                ua += hpq * sa
                ub += hpq * sb
    da *= xd
    db *= xd
    if u > _FT_UMAX:
        # beyond the last row: the film is locally long, (a, b) ~ (1 - eps)
        f = math.exp(_FT_UMAX - u)
        a *= f
        b *= f
        da *= f
        db *= f
        if order >= 2:
            ua = -a
            ub = -b
    return a, b, da, db, ua, ub


def _finite_grid_factor(eps):
    """Refinement of the FD grid in theta for a table row at eccentricity ``eps``.

    The pressure peak narrows like ``sqrt(1 - eps)``: the base grids (adequate to
    eps = 0.98) are refined in theta by the smallest power of two
    ``>= sqrt((1 - eps_ref) / (1 - eps))``, ``eps_ref = 1 - exp(-3.9)`` (the old
    table's last row), so the rows up to eps = 0.98 use the base grids.
    """
    r = math.sqrt(math.exp(-3.9) / max(1.0 - eps, 1e-300))
    m = 1
    while m < r * (1.0 - 1e-9):
        m *= 2
    return m


def _finite_table_row(u, n_theta, n_z):
    """(a, b) of one table row (fixed ``u``), shape (n_delta, n_lam) each."""
    from simulator.bearing.reynolds import solve_reynolds

    R, c, mu, V = 1.0, 1.0, 1.0, 1.0
    eps = -math.expm1(-u)
    m = _finite_grid_factor(eps)
    # positive part of the linear interpolant: smooth in delta (the table is differentiated)
    quad = dict(force_quadrature="linear")
    A = np.empty((_FT_D.size, _FT_LAM.size))
    B = np.empty_like(A)
    for j, dl in enumerate(_FT_D):
        vx, vy = V * math.cos(dl), V * math.sin(dl)  # e along +x
        for k, lam in enumerate(_FT_LAM):
            L = 2.0 * R * lam
            fs = np.array(short_squeeze_force.py_func(eps * c, 0.0, vx, vy, R, L, c, mu))
            fr = []
            for nt, nz in zip(n_theta, n_z, strict=True):
                s = solve_reynolds(
                    eps * c, 0.0, vx, vy, 0.0, 0.0, R, L, c, mu, n_theta=m * nt, n_z=nz, **quad
                )
                fr.append(np.array([s.Fx, s.Fy]))
            F = (4.0 * fr[1] - fr[0]) / 3.0
            fm = float(np.hypot(*fs))
            ux, uy = fs / fm
            A[j, k] = (F[0] * ux + F[1] * uy) / fm
            B[j, k] = (-F[0] * uy + F[1] * ux) / fm
    return A, B


def build_finite_table(
    path=FINITE_TABLE_PATH, n_theta=(128, 256), n_z=(16, 32), progress=False, keep_rows_from=None
):
    """Recompute the finite-bearing correction table and save it as ``.npz``.

    For each grid point ``(u, delta, lam)`` the FD Reynolds solver
    (half-Sommerfeld) is run on two grids, ``(m n_theta[0], n_z[0])`` and
    ``(m n_theta[1], n_z[1])`` (each finer grid halves both spacings), the
    force is Richardson-extrapolated (second order) and expressed in the
    frame of the short-bearing force: ``a = F.u_hat / |F_s|``,
    ``b = F.u_hat_perp / |F_s|``.  Dimensionless: independent of R, c, mu and
    |v_s| (the model is linear in those scales).  ``m`` (1 up to eps = 0.98,
    8 at the last rows) refines theta for the narrowing pressure peak near
    contact (:func:`_finite_grid_factor`); the force is integrated with
    ``force_quadrature="linear"`` (smooth in delta).  About 9 min on one core.

    Parameters
    ----------
    path : str
        Output file.
    n_theta, n_z : tuple of int
        Coarse and fine base grids of the solver [-].
    progress : bool
        Print progress.
    keep_rows_from : str or None
        An existing table file whose ``u`` grid is a prefix of this one: its
        rows are copied, only the missing (higher-eps) rows are computed.

    Returns
    -------
    dict
        The arrays written (``a``, ``b``, ``u``, ``delta``, ``lam``).
    """
    A = np.empty((_FT_U.size, _FT_D.size, _FT_LAM.size))
    B = np.empty_like(A)
    n_keep = 0
    if keep_rows_from is not None:
        with np.load(keep_rows_from) as z:
            ka, kb, ku = z["a"], z["b"], z["u"]
        n_keep = ku.size
        if (
            n_keep > _FT_U.size
            or ka.shape[1:] != A.shape[1:]
            or not np.allclose(ku, _FT_U[:n_keep], rtol=0.0, atol=1e-12)
        ):
            raise ValueError(f"{keep_rows_from}: its grid is not a prefix of the table's")
        A[:n_keep] = ka
        B[:n_keep] = kb
    for i in range(n_keep, _FT_U.size):
        A[i], B[i] = _finite_table_row(float(_FT_U[i]), n_theta, n_z)
        if progress:
            print(f"finite table: eps={-math.expm1(-_FT_U[i]):.5f} done", flush=True)
    out = dict(
        a=A, b=B, u=_FT_U, delta=_FT_D, lam=_FT_LAM, n_theta=np.array(n_theta), n_z=np.array(n_z)
    )
    np.savez_compressed(path, **out)
    return out
