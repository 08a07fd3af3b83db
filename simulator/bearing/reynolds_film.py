"""The finite-difference Reynolds film in the loop: ``force_model="reynolds"``.

The FD film depends on the kinematics only through ``v_s`` (the Reynolds right side is
``-12 mu v_s . n``), and for a given eccentricity the discrete operator does not depend
on ``v_s`` at all: the linear pressure is ``p = vx p_x + vy p_y`` with ``p_x, p_y`` two
solves of one factorization, and the half-Sommerfeld force
``F(v) = -sum max(p, 0) n dA`` is piecewise linear in ``v``, ``F = J(v) v`` with ``J``
the sum over the currently pressurised nodes (homogeneity of degree 1). The inversion
``F(v) = F_target`` is therefore Newton's ``v <- J(v)^-1 F_target``, exact once the
pressurised set stops changing (two to four iterations, each a sum over the grid). One
sparse factorization per stage: slow (about 1 ms per stage at the default grid) but
independent of the table.

The discretization is that of :func:`~simulator.bearing.reynolds.solve_reynolds` with
``de = v_s`` and no rotation (as in
:func:`simulator.bearing.film_finite_table.build_finite_table`), built here once per
eccentricity so that the negative part of the linear pressure is available;
``tests/simulator/bearing/test_reynolds_film.py`` checks the two agree to rounding.
:class:`ReynoldsFilm` is the film, :func:`_orbit` Booker's mobility orbit with it; the
cycle driver is :func:`simulator.dynamics.reynolds_cycle.simulate_reynolds`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from simulator._validation import check_range

__all__ = [
    "REYNOLDS_N_THETA",
    "REYNOLDS_N_Z",
    "REYNOLDS_STEP_DEG",
    "REYNOLDS_EPS_CAP",
    "ReynoldsFilm",
]


#: Default FD grid: circumferential nodes and axial intervals over the full length.
REYNOLDS_N_THETA = 64


REYNOLDS_N_Z = 16


#: Default crank-angle step of the RK4 integration and of the output [deg].
REYNOLDS_STEP_DEG = 5.0


#: Stage points are evaluated at most at this eccentricity ratio (the FD operator needs
#: h > 0 at every node; beyond it the asperities carry the load anyway).
REYNOLDS_EPS_CAP = 1.0 - 1e-4


class ReynoldsFilm:
    """FD squeeze film of one bearing on one grid: operator, bases and quadrature.

    Parameters
    ----------
    R, L, c, mu : float
        Radius, length, radial clearance [m] and viscosity [Pa s].
    n_theta, n_z : int
        Circumferential nodes and axial intervals (even) of
        :func:`~simulator.bearing.reynolds.solve_reynolds`.
    """

    def __init__(self, R, L, c, mu, n_theta=REYNOLDS_N_THETA, n_z=REYNOLDS_N_Z):
        self.R = check_range("R", R, 0.0, None, lo_open=True, unit="m")
        self.L = check_range("L", L, 0.0, None, lo_open=True, unit="m")
        self.c = check_range("c", c, 0.0, None, lo_open=True, unit="m")
        self.mu = check_range("mu", mu, 0.0, None, lo_open=True, unit="Pa s")
        self.n_theta = nt = int(check_range("n_theta", n_theta, 8, 1 << 14))
        self.n_z = nz = int(check_range("n_z", n_z, 2, 1 << 12))
        if nz % 2:
            raise ValueError(f"n_z={nz} must be even")
        self.dth = dth = 2.0 * math.pi / nt
        self.theta = dth * np.arange(nt)
        self.theta_f = self.theta + 0.5 * dth
        self.nzh = nzh = nz // 2
        self.dz = dz = 0.5 * L / nzh
        wz = np.ones(nzh)
        wz[0] = 0.5
        self.wz = wz
        # axial operator (symmetry at z = 0, p = 0 at z = L/2), as solve_reynolds
        main = np.full(nzh, 2.0)
        main[0] = 1.0
        self._zmain = main / dz**2
        self._zoff = -1.0 / dz**2
        # squeeze right-hand sides for unit vx, vy: f = kron(wz, 12 mu n)
        self.f_x = np.kron(wz, 12.0 * mu * np.cos(self.theta))
        self.f_y = np.kron(wz, 12.0 * mu * np.sin(self.theta))
        # force quadrature: trapezoid in theta and z, doubled by symmetry
        wzq = np.full(nzh, dz)
        wzq[0] = 0.5 * dz
        w = np.kron(2.0 * wzq, np.full(nt, R * dth))
        self.w_cos = w * np.tile(np.cos(self.theta), nzh)
        self.w_sin = w * np.tile(np.sin(self.theta), nzh)
        # sparsity pattern of K = kron(Wz, T) + kron(Z, H3), index k = j * nt + i
        i = np.arange(nt)
        rows, cols, kinds = [], [], []
        for j in range(nzh):
            base = j * nt
            rows += [base + i, base + i, base + i]
            cols += [base + i, base + (i + 1) % nt, base + (i - 1) % nt]
            kinds += [np.full(nt, 0), np.full(nt, 1), np.full(nt, 2)]
            if j + 1 < nzh:
                rows += [base + i, base + nt + i]
                cols += [base + nt + i, base + i]
                kinds += [np.full(nt, 3), np.full(nt, 3)]
        self._rows = np.concatenate(rows)
        self._cols = np.concatenate(cols)
        self._kinds = np.concatenate(kinds)
        self._jrow = self._rows // nt
        self._irow = self._rows % nt
        self.n_factorizations = 0

    def bases(self, ex, ey):
        """Linear (uncavitated) pressures for unit squeeze velocity in x and in y.

        Returns
        -------
        p_x, p_y : ndarray (n_theta * n_z/2,)
            Nodal pressure [Pa per m/s], index ``j * n_theta + i`` (``j`` from the
            symmetry plane).
        """
        c, R, dth, nt = self.c, self.R, self.dth, self.n_theta
        h = c - ex * np.cos(self.theta) - ey * np.sin(self.theta)
        hf = c - ex * np.cos(self.theta_f) - ey * np.sin(self.theta_f)
        if np.any(h <= 0.0) or np.any(hf <= 0.0):
            raise ValueError(
                f"film thickness h <= 0 somewhere (eps={math.hypot(ex, ey) / c!r}); "
                "the FD film needs h > 0 everywhere"
            )
        af = hf**3 / (R * dth) ** 2  # face i+1/2
        am = np.roll(af, 1)  # face i-1/2
        h3 = h**3
        wzr = self.wz[self._jrow]
        i = self._irow
        k = self._kinds
        data = np.empty(k.size)
        m0 = k == 0
        data[m0] = wzr[m0] * (af[i[m0]] + am[i[m0]]) + self._zmain[self._jrow[m0]] * h3[i[m0]]
        m1 = k == 1
        data[m1] = -wzr[m1] * af[i[m1]]
        m2 = k == 2
        data[m2] = -wzr[m2] * am[i[m2]]
        m3 = k == 3
        data[m3] = self._zoff * h3[i[m3]]
        n = nt * self.nzh
        K = sp.csc_matrix((data, (self._rows, self._cols)), shape=(n, n))
        lu = spla.splu(K)
        self.n_factorizations += 1
        return lu.solve(self.f_x), lu.solve(self.f_y)

    @staticmethod
    def force(v, p_x, p_y, w_cos, w_sin):
        """Half-Sommerfeld force on the journal and its velocity Jacobian at v."""
        p = v[0] * p_x + v[1] * p_y
        m = p > 0.0
        J = -np.array(
            [
                [np.dot(p_x[m], w_cos[m]), np.dot(p_y[m], w_cos[m])],
                [np.dot(p_x[m], w_sin[m]), np.dot(p_y[m], w_sin[m])],
            ]
        )
        return J @ v, J, m

    def film_force(self, ex, ey, vx, vy):
        """FD squeeze-film force on the journal at (e, v_s) [N] (half-Sommerfeld)."""
        p_x, p_y = self.bases(ex, ey)
        F, _, _ = self.force(np.array([vx, vy]), p_x, p_y, self.w_cos, self.w_sin)
        return F

    def invert(self, ex, ey, Fx, Fy, v0, tol=1e-10, max_iter=50):
        """Squeeze velocity whose FD film force equals (Fx, Fy) at e.

        Newton with the exact (piecewise-constant) Jacobian of the piecewise-linear
        force: ``v <- J(v)^-1 F`` (``J v = F``), converged when the pressurised set
        repeats (then exact) or the residual is below ``tol`` relative.

        Returns
        -------
        v : ndarray (2,)
            Pure-squeeze velocity [m/s].
        iterations : int
        """
        Ft = np.array([Fx, Fy])
        fn = float(np.hypot(Fx, Fy))
        if fn == 0.0:
            return np.zeros(2), 0
        p_x, p_y = self.bases(ex, ey)
        v = np.array(v0, dtype=float)
        vn = float(np.hypot(*v))
        if vn == 0.0 or not np.isfinite(vn):
            v = -Ft / fn * 1e-3
            vn = 1e-3
        it = 0
        for it in range(1, max_iter + 1):
            F, J, m = self.force(v, p_x, p_y, self.w_cos, self.w_sin)
            if np.hypot(*(Ft - F)) <= tol * fn:
                return v, it
            try:
                vnew = np.linalg.solve(J, Ft)
            except np.linalg.LinAlgError:
                break
            dv = vnew - v
            nv = float(np.hypot(*dv))
            if nv > 2.0 * vn:  # damp a step that would flip the squeeze direction
                vnew = v + dv * (2.0 * vn / nv)
            v = vnew
            vn = float(np.hypot(*v))
            if vn == 0.0:
                v = -Ft / fn * 1e-6
                vn = 1e-6
        F, _, _ = self.force(v, p_x, p_y, self.w_cos, self.w_sin)
        if np.hypot(*(Ft - F)) > 1e-6 * fn:
            raise RuntimeError(
                f"FD mobility inversion did not converge at eps={math.hypot(ex, ey) / self.c:.6f} "
                f"(residual {np.hypot(*(Ft - F)) / fn:.2e} after {it} iterations)"
            )
        return v, it


def _orbit(film, fx, fy, wbar, dtdk, periods, P, e0=(0.0, 0.0)):
    """Periodic mobility orbit with the FD film, RK4 in table index (as
    :func:`simulator.bearing.mobility.mobility_orbit`, one substep)."""
    from simulator.bearing.contact import _asperity

    n = fx.shape[0]
    c = film.c
    emax = c * REYNOLDS_EPS_CAP
    E = np.empty((n + 1, 4))
    ex, ey = float(e0[0]), float(e0[1])
    vg = np.zeros(2)
    iters = 0
    calls = 0

    def rate(x, ex, ey):
        nonlocal vg, iters, calls
        i = int(math.floor(x))
        f = x - i
        i %= n
        j = (i + 1) % n
        Fx = fx[i] * (1.0 - f) + fx[j] * f
        Fy = fy[i] * (1.0 - f) + fy[j] * f
        wb = wbar[i] * (1.0 - f) + wbar[j] * f
        dt = dtdk[i] * (1.0 - f) + dtdk[j] * f
        e = math.hypot(ex, ey)
        if e > emax:
            ex *= emax / e
            ey *= emax / e
        ax, ay = _asperity(ex, ey, P)  # zero unless Greenwood-Tripp is in the loop
        v, it = film.invert(ex, ey, Fx - ax, Fy - ay, vg)
        vg = v
        iters += it
        calls += 1
        return (v[0] - wb * ey) * dt, (v[1] + wb * ex) * dt

    for p in range(periods):
        last = p == periods - 1
        for k in range(n):
            x = float(k)
            if last:
                E[k, 0] = ex
                E[k, 1] = ey
            a1x, a1y = rate(x, ex, ey)
            if last:
                E[k, 2:4] = vg
            a2x, a2y = rate(x + 0.5, ex + 0.5 * a1x, ey + 0.5 * a1y)
            a3x, a3y = rate(x + 0.5, ex + 0.5 * a2x, ey + 0.5 * a2y)
            a4x, a4y = rate(x + 1.0, ex + a3x, ey + a3y)
            ex += (a1x + 2.0 * a2x + 2.0 * a3x + a4x) / 6.0
            ey += (a1y + 2.0 * a2y + 2.0 * a3y + a4y) / 6.0
            e = math.hypot(ex, ey)
            if e > emax:
                ex *= emax / e
                ey *= emax / e
    E[n, 0] = ex
    E[n, 1] = ey
    rate(float(n), ex, ey)
    E[n, 2:4] = vg
    return E, iters, calls
