"""Finite-difference solution of the 2-D Reynolds equation of a journal bearing.

The reference against which the closed-form film models of
:mod:`simulator.bearing.films` are checked, and the only model that takes a worn
(non-round) bore.  Conventions are those of :mod:`simulator.bearing.films`: sleeve
centre at the origin, journal centre at ``e``, shell angle ``theta`` with
outward normal ``n = (cos theta, sin theta)``, force returned is the force of
the film **on the journal**.

Equation (global frame, both surfaces moving tangentially)::

    (1/R^2) d/dtheta(h^3 dp/dtheta) + d/dz(h^3 dp/dz)
        = 6 mu (omega_j + omega_b) dh/dtheta + 12 mu dh/dt

with ``h = c - e . n + delta(theta)``.  The wear profile ``delta`` is carried
by the sleeve, which turns at ``omega_b``, so ``dh/dt = -de . n - omega_b
d delta/dtheta`` (``theta`` is the angle at this instant, in the global frame).

Discretisation: cell-centred conservative five-point stencil, second order,
periodic in ``theta``, ``p = 0`` at ``z = +-L/2``; the symmetry about
``z = 0`` is used (only ``0 <= z <= L/2`` is solved).  Film thickness is
evaluated at the cell faces, so the wedge term is in flux form.

Cavitation
----------
``"half-sommerfeld"``
    Solve the linear problem, then set the negative pressure to zero (the
    assumption of the closed forms).
``"swift-stieber"``
    Reynolds condition: ``p >= 0`` and ``dp/dn = 0`` at the film rupture
    boundary, posed as the linear complementarity problem
    ``p >= 0, K p - f >= 0, p (K p - f) = 0`` (``K`` the negative discrete
    Reynolds operator, an M-matrix) and solved exactly by the primal-dual
    active-set method (finite convergence for M-matrices).

References
----------
.. [1] Pinkus, O. and Sternlicht, B. (1961). Theory of Hydrodynamic
   Lubrication. McGraw-Hill.
.. [2] Hintermueller, M., Ito, K. and Kunisch, K. (2003). The primal-dual
   active set strategy as a semismooth Newton method. SIAM J. Optim. 13(3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from simulator._validation import check_bearing_state, check_choice, check_finite_array, check_range

__all__ = [
    "ReynoldsSolution",
    "solve_reynolds",
]


_CAVITATION = ("half-sommerfeld", "swift-stieber")


@dataclass(frozen=True)
class ReynoldsSolution:
    """Result of :func:`solve_reynolds`.

    Attributes
    ----------
    theta : ndarray, shape (n_theta,)
        Shell angles of the grid nodes [rad].
    z : ndarray, shape (n_z + 1,)
        Axial node positions from ``-L/2`` to ``L/2`` [m].
    p : ndarray, shape (n_theta, n_z + 1)
        Film pressure, cavitation condition applied [Pa].
    h : ndarray, shape (n_theta,)
        Film thickness at the nodes [m].
    Fx, Fy : float
        Film force on the journal [N].
    iterations : int
        Active-set iterations (1 for half-Sommerfeld).
    residual : float
        Relative residual of the discrete equations on the pressurised nodes.
    """

    theta: np.ndarray
    z: np.ndarray
    p: np.ndarray
    h: np.ndarray
    Fx: float
    Fy: float
    iterations: int
    residual: float


def _wear_at(wear_depth, theta, theta_face, n_theta):
    """Wear depth at nodes and faces [m]."""
    if wear_depth is None:
        return np.zeros(n_theta), np.zeros(n_theta)
    if callable(wear_depth):
        dn = np.asarray(wear_depth(theta), dtype=float) * np.ones(n_theta)
        df = np.asarray(wear_depth(theta_face), dtype=float) * np.ones(n_theta)
    else:
        dn = np.asarray(wear_depth, dtype=float)
        if dn.shape != (n_theta,):
            raise ValueError(
                f"wear_depth must have shape (n_theta,) = ({n_theta},), got {dn.shape}"
            )
        df = 0.5 * (dn + np.roll(dn, -1))
    check_finite_array("wear_depth", dn)
    check_finite_array("wear_depth", df)
    return dn, df


def solve_reynolds(
    ex,
    ey,
    dex,
    dey,
    omega_j,
    omega_b,
    R,
    L,
    c,
    mu,
    *,
    n_theta=128,
    n_z=32,
    cavitation="half-sommerfeld",
    wear_depth=None,
    tol=1e-12,
    max_iter=200,
    force_quadrature="nodal",
):
    """Solve the finite-length Reynolds equation by finite differences.

    Parameters
    ----------
    ex, ey : float
        Journal-centre position relative to the sleeve centre [m].
    dex, dey : float
        Journal-centre velocity relative to the sleeve centre [m/s].
    omega_j, omega_b : float
        Absolute angular velocities of journal and sleeve [rad/s].
    R : float
        Journal radius [m].
    L : float
        Bearing length [m].
    c : float
        Radial clearance [m].
    mu : float
        Dynamic viscosity [Pa s].
    n_theta : int, default 128
        Number of circumferential nodes (periodic) [-].
    n_z : int, default 32
        Number of axial intervals over the full length; must be even [-].
    cavitation : {"half-sommerfeld", "swift-stieber"}
        Cavitation condition (see module docstring).
    wear_depth : array of shape (n_theta,), callable or None
        Extra clearance ``delta(theta)`` added to the film thickness at the
        node angles ``2 pi i / n_theta`` (array) or as a function of the
        shell angle (callable, vectorised) [m].  Carried by the sleeve.
    tol : float, default 1e-12
        Relative tolerance of the complementarity test (Swift-Stieber) [-].
    max_iter : int, default 200
        Maximum active-set iterations [-].
    force_quadrature : {"nodal", "linear"}, default "nodal"
        ``"nodal"``: trapezoid rule on the cut nodal pressures.  ``"linear"``
        (half-Sommerfeld only): per theta interval the positive part of the
        linear interpolant of the uncut solution, so the force is nearly
        smooth as the cavitation boundary moves across the nodes (used for
        the finite table, whose values are differentiated).

    Returns
    -------
    ReynoldsSolution
        Grid, pressure [Pa], film thickness [m] and force on the journal [N].
    """
    R, L, c, mu = check_bearing_state(R, L, c, mu, ex, ey, dex, dey, omega_j, omega_b)
    n_theta = int(check_range("n_theta", n_theta, 8, 1 << 16))
    n_z = int(check_range("n_z", n_z, 2, 1 << 14))
    if n_z % 2:
        raise ValueError(f"n_z={n_z} must be even")
    check_choice("cavitation", cavitation, _CAVITATION)
    tol = check_range("tol", tol, 0.0, 1.0)
    max_iter = int(check_range("max_iter", max_iter, 1, 100000))
    check_choice("force_quadrature", force_quadrature, ("nodal", "linear"))
    if force_quadrature == "linear" and cavitation != "half-sommerfeld":
        raise ValueError("force_quadrature='linear' needs cavitation='half-sommerfeld'")

    dth = 2.0 * np.pi / n_theta
    theta = dth * np.arange(n_theta)
    theta_f = theta + 0.5 * dth  # face i+1/2
    dn, df = _wear_at(wear_depth, theta, theta_f, n_theta)
    h = c - ex * np.cos(theta) - ey * np.sin(theta) + dn
    hf = c - ex * np.cos(theta_f) - ey * np.sin(theta_f) + df
    if np.any(h <= 0.0) or np.any(hf <= 0.0):
        raise ValueError(
            "film thickness h <= 0 somewhere: journal penetrates the bore "
            f"(eps={np.hypot(ex, ey) / c!r}); allowed: h > 0 everywhere"
        )

    nzh = n_z // 2  # unknown axial nodes j = 0..nzh-1
    dz = 0.5 * L / nzh
    # circumferential operator (periodic), flux form: a_i = h^3_{i+1/2}/(R dth)^2
    af = hf**3 / (R * dth) ** 2
    a_m = np.roll(af, 1)  # face i-1/2
    diag_t = af + a_m
    T = sp.diags([diag_t, -af[:-1], -a_m[1:]], [0, 1, -1], shape=(n_theta, n_theta), format="lil")
    T[n_theta - 1, 0] = -af[-1]
    T[0, n_theta - 1] = -a_m[0]
    T = T.tocsr()
    # axial operator on j = 0..nzh-1 with symmetry at j=0 (ghost p_{-1}=p_1) and
    # p_nzh = 0; scaled by 1/2 in row 0 to keep the matrix symmetric (control
    # volume of half width at the symmetry plane).
    main = np.full(nzh, 2.0)
    off = np.full(nzh - 1, -1.0)
    Z = sp.diags([main, off, off], [0, 1, -1], format="lil")
    Z[0, 0] = 1.0
    Z = Z.tocsr() / dz**2
    wz = np.ones(nzh)
    wz[0] = 0.5
    Wz = sp.diags(wz)
    H3 = sp.diags(h**3)
    K = (sp.kron(Wz, T) + sp.kron(Z, H3)).tocsc()  # index k = j*n_theta + i
    # right-hand side f = -RHS
    wsum = float(omega_j) + float(omega_b)
    wedge = 6.0 * mu * wsum * (hf - np.roll(hf, 1)) / dth
    squeeze = -12.0 * mu * (dex * np.cos(theta) + dey * np.sin(theta))
    wear_t = -12.0 * mu * float(omega_b) * (df - np.roll(df, 1)) / dth
    rhs = wedge + squeeze + wear_t
    f = np.kron(wz, -rhs)

    fscale = float(np.linalg.norm(f)) or 1.0
    if cavitation == "half-sommerfeld":
        p = spla.spsolve(K, f)
        res = float(np.linalg.norm(K @ p - f)) / fscale
        p_lin = p
        p = np.maximum(p, 0.0)
        iters = 1
    else:
        p = spla.spsolve(K, f)
        free = p > 0.0
        iters = 0
        res = 0.0
        for it in range(1, max_iter + 1):
            iters = it
            p = np.zeros_like(f)
            idx = np.flatnonzero(free)
            if idx.size:
                Kff = K[idx][:, idx]
                p[idx] = spla.spsolve(Kff.tocsc(), f[idx])
            r = K @ p - f  # multiplier on the contact set
            thr = tol * float(np.max(np.abs(f)) or 1.0)
            new_free = (free & (p > 0.0)) | ((~free) & (r < -thr))
            if np.array_equal(new_free, free):
                break
            free = new_free
        else:
            raise RuntimeError(f"swift-stieber active set did not converge in max_iter={max_iter}")
        res = float(np.linalg.norm(r[free])) / fscale if np.any(free) else 0.0
        p = np.maximum(p, 0.0)
    check_finite_array("p", p)

    P = p.reshape(nzh, n_theta).T  # (n_theta, nzh)
    # trapezoid in theta (periodic) and z (p = 0 at z = L/2), doubled by symmetry
    wzq = np.full(nzh, dz)
    wzq[0] = 0.5 * dz
    pz = 2.0 * (P @ wzq)  # integral over z, per theta [Pa m]
    Fx = -float(np.sum(pz * np.cos(theta)) * R * dth)
    Fy = -float(np.sum(pz * np.sin(theta)) * R * dth)
    if force_quadrature == "linear":
        P0 = p_lin.reshape(nzh, n_theta).T
        P1 = np.roll(P0, -1, axis=0)
        c0, s0 = np.cos(theta)[:, None], np.sin(theta)[:, None]
        c1, s1 = np.roll(c0, -1, axis=0), np.roll(s0, -1, axis=0)
        pos0, pos1 = P0 > 0.0, P1 > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            t0 = np.where(pos0 & ~pos1, P0 / (P0 - P1), 0.0)
            t1 = np.where(pos1 & ~pos0, P1 / (P1 - P0), 0.0)
        both = pos0 & pos1
        gx = np.where(both, P0 * c0 + P1 * c1, t0 * P0 * c0 + t1 * P1 * c1)
        gy = np.where(both, P0 * s0 + P1 * s1, t0 * P0 * s0 + t1 * P1 * s1)
        Fx = -float(np.sum(gx @ (2.0 * wzq)) * 0.5 * R * dth)
        Fy = -float(np.sum(gy @ (2.0 * wzq)) * 0.5 * R * dth)
    z = np.linspace(-0.5 * L, 0.5 * L, n_z + 1)
    half = np.concatenate([P, np.zeros((n_theta, 1))], axis=1)  # z = 0..L/2
    full = np.concatenate([half[:, :0:-1], half], axis=1)
    return ReynoldsSolution(
        theta=theta, z=z, p=full, h=h, Fx=Fx, Fy=Fy, iterations=int(iters), residual=res
    )
