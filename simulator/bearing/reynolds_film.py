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
    "WornBore",
    "WEAR_DEPTH_MAX_C",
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
        h = self.c - ex * np.cos(self.theta) - ey * np.sin(self.theta)
        hf = self.c - ex * np.cos(self.theta_f) - ey * np.sin(self.theta_f)
        lu = self._factor(h, hf, ex, ey)
        return lu.solve(self.f_x), lu.solve(self.f_y)

    def bases_worn(self, ex, ey, worn):
        """:meth:`bases` on a worn bore, and the pressure of the wear wedge.

        With ``h = c - e . n + delta(theta)`` (``delta`` carried by the sleeve) the right
        side of :func:`~simulator.bearing.reynolds.solve_reynolds` is, with the squeeze
        velocity ``v_s = de - omega_bar x e`` of Booker's method,
        ``-12 mu v_s . n + 6 mu (omega_j - omega_b) d delta/d theta``: the wedge of the
        worn profile is driven by the journal's speed relative to the sleeve that
        carries it (the ``6 mu (omega_j + omega_b) d delta/d theta`` of the wedge term
        plus the ``-12 mu omega_b d delta/d theta`` of ``dh/dt``). The operator sees the
        worn film; the pressure stays affine in ``v_s``: ``p = vx p_x + vy p_y + p_w``.

        Parameters
        ----------
        ex, ey : float
            Journal centre [m].
        worn : tuple (delta_n, delta_f, w_rel)
            Wear depth at the nodes ``theta`` and the faces ``theta + dtheta/2`` [m]
            (global angles at this instant), and ``omega_j - omega_b`` [rad/s].

        Returns
        -------
        p_x, p_y, p_w : ndarray (n_theta * n_z/2,)
            Unit-squeeze pressures [Pa per m/s] and the wear-wedge pressure [Pa].
        """
        dn, df, w_rel = worn
        h = self.c - ex * np.cos(self.theta) - ey * np.sin(self.theta) + dn
        hf = self.c - ex * np.cos(self.theta_f) - ey * np.sin(self.theta_f) + df
        lu = self._factor(h, hf, ex, ey)
        # f = -rhs, as solve_reynolds (face difference of delta at the nodes)
        rhs_w = 6.0 * self.mu * float(w_rel) * (df - np.roll(df, 1)) / self.dth
        f_w = np.kron(self.wz, -rhs_w)
        return lu.solve(self.f_x), lu.solve(self.f_y), lu.solve(f_w)

    def _factor(self, h, hf, ex, ey):
        """LU factorization of the discrete operator for nodal / face film h, hf [m]."""
        R, dth, nt = self.R, self.dth, self.n_theta
        if np.any(h <= 0.0) or np.any(hf <= 0.0):
            raise ValueError(
                f"film thickness h <= 0 somewhere (eps={math.hypot(ex, ey) / self.c!r}); "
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
        return lu

    @staticmethod
    def force(v, p_x, p_y, w_cos, w_sin, p_w=None):
        """Half-Sommerfeld force on the journal at v, its velocity Jacobian ``J`` and the
        pressurised set; with the wear-wedge pressure ``p_w`` the force is
        ``J v + G`` and ``G`` (the wedge's part, on the same set) is returned as well."""
        p = v[0] * p_x + v[1] * p_y
        if p_w is not None:
            p = p + p_w
        m = p > 0.0
        J = -np.array(
            [
                [np.dot(p_x[m], w_cos[m]), np.dot(p_y[m], w_cos[m])],
                [np.dot(p_x[m], w_sin[m]), np.dot(p_y[m], w_sin[m])],
            ]
        )
        if p_w is None:
            return J @ v, J, m
        G = -np.array([np.dot(p_w[m], w_cos[m]), np.dot(p_w[m], w_sin[m])])
        return J @ v + G, J, m, G

    def film_force(self, ex, ey, vx, vy, worn=None):
        """FD squeeze-film force on the journal at (e, v_s) [N] (half-Sommerfeld);
        ``worn`` as :meth:`bases_worn` (None: the round bore)."""
        v = np.array([vx, vy])
        if worn is None:
            p_x, p_y = self.bases(ex, ey)
            F, _, _ = self.force(v, p_x, p_y, self.w_cos, self.w_sin)
            return F
        p_x, p_y, p_w = self.bases_worn(ex, ey, worn)
        return self.force(v, p_x, p_y, self.w_cos, self.w_sin, p_w)[0]

    def invert(self, ex, ey, Fx, Fy, v0, tol=1e-10, max_iter=50, worn=None):
        """Squeeze velocity whose FD film force equals (Fx, Fy) at e.

        Newton with the exact (piecewise-constant) Jacobian of the piecewise-linear
        force: ``v <- J(v)^-1 F`` (``J v = F``), converged when the pressurised set
        repeats (then exact) or the residual is below ``tol`` relative. On a worn bore
        (``worn`` as :meth:`bases_worn`) the force is piecewise affine, ``J v + G``, and
        the step is ``v <- J^-1 (F - G)``, exact in the same way.

        Returns
        -------
        v : ndarray (2,)
            Pure-squeeze velocity [m/s].
        iterations : int
        """
        Ft = np.array([Fx, Fy])
        fn = float(np.hypot(Fx, Fy))
        if worn is None:
            if fn == 0.0:
                return np.zeros(2), 0
            p_x, p_y = self.bases(ex, ey)
            p_w = None
            fs = fn
        else:
            p_x, p_y, p_w = self.bases_worn(ex, ey, worn)
            fs = fn if fn > 0.0 else 1.0  # [N]: an unloaded worn bore still has a wedge

        def ev(v):
            out = self.force(v, p_x, p_y, self.w_cos, self.w_sin, p_w)
            if p_w is None:
                return out[0], out[1], 0.0
            return out[0], out[1], out[3]

        v = np.array(v0, dtype=float)
        vn = float(np.hypot(*v))
        if vn == 0.0 or not np.isfinite(vn):
            v = -Ft / fs * 1e-3 if fn > 0.0 else np.array([1e-3, 0.0])
            vn = 1e-3
        it = 0
        for it in range(1, max_iter + 1):
            F, J, G = ev(v)
            if np.hypot(*(Ft - F)) <= tol * fs:
                return v, it
            try:
                vnew = np.linalg.solve(J, Ft - G)
            except np.linalg.LinAlgError:
                break
            dv = vnew - v
            nv = float(np.hypot(*dv))
            if nv > 2.0 * vn:  # damp a step that would flip the squeeze direction
                vnew = v + dv * (2.0 * vn / nv)
            v = vnew
            vn = float(np.hypot(*v))
            if vn == 0.0:
                v = -Ft / fs * 1e-6 if fn > 0.0 else np.array([1e-6, 0.0])
                vn = 1e-6
        F, _, _ = ev(v)
        if np.hypot(*(Ft - F)) > 1e-6 * fs:
            raise RuntimeError(
                f"FD mobility inversion did not converge at eps={math.hypot(ex, ey) / self.c:.6f} "
                f"(residual {np.hypot(*(Ft - F)) / fs:.2e} after {it} iterations)"
            )
        return v, it


#: Deepest wear the worn-bore path takes, in units of the unworn clearance [-]: past the
#: v1 service limit (mean depth 1.5 c) with room for a local scar twice as deep; beyond
#: it the shell's lining (0.2-0.3 mm) would be worn through at a production clearance.
WEAR_DEPTH_MAX_C = 4.0


class WornBore:
    """A shell-frame wear profile and its image on the FD grid at each instant.

    The profile is carried by the shell (fixed to the connecting rod); the FD solver's
    angles are global (engine frame). A shell angle ``psi`` (counter-clockwise from the
    rod axis pointing at the piston pin, the convention of
    :attr:`~simulator.dynamics.result.CycleResult.hmin_shell_deg`) is at the global
    angle ``alpha + psi``, ``alpha`` the direction of that rod axis,
    ``(-sin phi, -cos phi)`` with ``sin phi = (R sin theta - e_x) / b``
    (:func:`~simulator.dynamics.result._derive`), so ``d alpha/dt = -phi_dot = omega_b``.

    Parameters
    ----------
    depth : ndarray (n_shell,)
        Wear depth at the shell angles ``360 k / n_shell`` deg [m]; linear in between
        (periodic).
    film : ReynoldsFilm
        The FD film (grid and unworn clearance ``c``).
    crank_r, rod_b : float
        Crank radius and rod length [m] (the rod angle).
    """

    def __init__(self, depth, film, crank_r, rod_b):
        self.depth = np.ascontiguousarray(depth, dtype=float)
        self.n_shell = self.depth.size
        self.dpsi = 2.0 * math.pi / self.n_shell
        self.film = film
        self.crank_r = float(crank_r)
        self.rod_b = float(rod_b)
        self.nodes = np.concatenate((film.theta, film.theta_f))

    def interp(self, psi):
        """Depth at shell angles ``psi`` [rad] (periodic linear interpolation) [m]."""
        u = np.mod(psi, 2.0 * math.pi) / self.dpsi
        k = np.floor(u).astype(np.int64)
        f = u - k
        k %= self.n_shell
        d = self.depth
        return d[k] * (1.0 - f) + d[(k + 1) % self.n_shell] * f

    def alpha(self, crank, ex):
        """Global angle of the rod axis (shell angle 0) at crank angle ``crank`` [rad]."""
        s = (self.crank_r * math.sin(crank) - ex) / self.rod_b
        s = min(1.0, max(-1.0, s))
        return math.atan2(math.sqrt(1.0 - s * s), -s)

    def on_grid(self, alpha):
        """Depth at the FD nodes and faces (faces: the mean of the two nodes, as
        :func:`~simulator.bearing.reynolds.solve_reynolds` for an array) [m]."""
        dn = self.interp(self.film.theta - alpha)
        df = 0.5 * (dn + np.roll(dn, -1))
        return dn, df

    def e_max(self, gamma, alpha, dn, df):
        """Largest journal excursion along the global direction ``gamma`` [m]:
        ``REYNOLDS_EPS_CAP`` times the distance to the worn bore over the nodes, the
        faces and ``gamma`` itself (a uniform depth delta0 gives exactly the round cap
        of the clearance ``c + delta0``)."""
        c = self.film.c
        best = c + float(self.interp(np.array([gamma - alpha]))[0])  # at gamma, cos = 1
        cs = np.cos(self.nodes - gamma)
        d = np.concatenate((dn, df))
        m = cs > 0.0
        if np.any(m):
            best = min(best, float(np.min((c + d[m]) / cs[m])))
        return REYNOLDS_EPS_CAP * best

    def hmin(self, e, psi_e):
        """Minimum of the worn film ``c + delta(psi) - e cos(psi - psi_e)`` over the
        shell, exact for the piecewise-linear profile, and its shell angle.

        Parameters
        ----------
        e, psi_e : ndarray (n,)
            Eccentricity [m] and its shell angle [rad].

        Returns
        -------
        hmin : ndarray (n,)
            [m]
        psi_min : ndarray (n,)
            [rad], in [0, 2 pi).
        """
        c, d, dpsi = self.film.c, self.depth, self.dpsi
        psi_k = dpsi * np.arange(self.n_shell)
        e = np.asarray(e, dtype=float)[:, None]
        pe = np.asarray(psi_e, dtype=float)[:, None]
        h_end = c + d[None, :] - e * np.cos(psi_k[None, :] - pe)
        # interior stationary point of each segment: slope + e sin(psi - psi_e) = 0
        slope = (np.roll(d, -1) - d) / dpsi
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where(e > 0.0, slope[None, :] / np.where(e > 0.0, e, 1.0), np.inf)
        ok = np.abs(ratio) < 1.0
        star = pe - np.arcsin(np.where(ok, ratio, 0.0))
        off = np.mod(star - psi_k[None, :], 2.0 * math.pi)
        ok &= off <= dpsi
        h_star = np.where(ok, c + d[None, :] + slope[None, :] * off - e * np.cos(star - pe), np.inf)
        i_end = np.argmin(h_end, axis=1)
        i_star = np.argmin(h_star, axis=1)
        r = np.arange(h_end.shape[0])
        he, hs = h_end[r, i_end], h_star[r, i_star]
        use = hs < he
        hmin = np.where(use, hs, he)
        psi = np.where(use, np.mod(star[r, i_star], 2.0 * math.pi), psi_k[i_end])
        return hmin, psi


def _asperity_worn(ex, ey, alpha, bore, P):
    """Greenwood-Tripp asperity force on the journal in a worn bore [N].

    ``F = -R L integral p_a(h(psi)) n dpsi`` with ``h = c + delta(psi) - e cos(psi -
    psi_e)``, by the Gauss-Legendre rule of :func:`~simulator.bearing.contact.asperity_force`
    (the nodes and the ``F_5/2`` table of ``P``) over an arc about ``psi_e`` that holds
    every point with ``h < GT_LAMBDA_MAX sigma``: its half-width is
    ``acos((c + delta_min - 6 sigma) / e)`` with ``delta_min`` the least depth over the
    arc, found by shrinking from the whole-shell minimum (each pass keeps every contact
    point, so the fixed point does). A uniform depth is the round bore of ``c + delta0``.
    """
    from simulator import layout as ix
    from simulator.bearing.contact import GT_LAMBDA_MAX, _f52

    if P.shape[0] < ix.N_P + ix.GT_HEAD or P[ix.N_P + ix.GT_ON] == 0.0:
        return 0.0, 0.0
    e = math.hypot(ex, ey)
    if e == 0.0:
        return 0.0, 0.0
    gt = P[ix.N_P :]
    c, R, L = P[ix.BRG_C], P[ix.BRG_R], P[ix.BRG_L]
    sigma, pscale = gt[ix.GT_SIGMA], gt[ix.GT_PSCALE]
    table = gt[ix.GT_TABLE : ix.GT_GLX]
    glx = gt[ix.GT_GLX : ix.GT_GLW]
    glw = gt[ix.GT_GLW : ix.GT_LEN]
    gamma = math.atan2(ey, ex)
    psi_e = gamma - alpha
    cut = GT_LAMBDA_MAX * sigma
    dmin = float(bore.depth.min())
    if c + dmin - e >= cut:
        return 0.0, 0.0
    half = math.pi
    for _ in range(8):
        cosd = (c + dmin - cut) / e
        new = math.acos(-1.0 if cosd < -1.0 else cosd)
        if new >= half and half < math.pi:
            break
        half = new
        k = np.arange(bore.n_shell)
        off = np.mod(bore.dpsi * k - psi_e + math.pi, 2.0 * math.pi) - math.pi
        inside = np.abs(off) <= half
        ends = bore.interp(np.array([psi_e - half, psi_e + half, psi_e]))
        dm = float(ends.min())
        if np.any(inside):
            dm = min(dm, float(bore.depth[inside].min()))
        if dm <= dmin:
            break
        dmin = dm
        if c + dmin - e >= cut:
            return 0.0, 0.0
    psi = half * glx
    d = bore.interp(psi_e + psi)
    sx = 0.0
    sy = 0.0
    for k in range(glx.shape[0]):
        h = c + d[k] - e * math.cos(psi[k])
        w = glw[k] * _f52(h / sigma, table)
        sx += w * math.cos(gamma + psi[k])
        sy += w * math.sin(gamma + psi[k])
    f = pscale * R * L * half
    return -f * sx, -f * sy


def _orbit(film, fx, fy, wbar, dtdk, periods, P, e0=(0.0, 0.0), worn=None):
    """Periodic mobility orbit with the FD film, RK4 in table index (as
    :func:`simulator.bearing.mobility.mobility_orbit`, one substep).

    ``worn``: None (round bore) or ``(bore, w_rel)``, a :class:`WornBore` and
    ``omega_j - omega_b`` at the table points [rad/s]; the crank angle of table index
    ``x`` is ``4 pi x / n``."""
    from simulator.bearing.contact import _asperity

    n = fx.shape[0]
    c = film.c
    emax = c * REYNOLDS_EPS_CAP
    E = np.empty((n + 1, 4))
    ex, ey = float(e0[0]), float(e0[1])
    vg = np.zeros(2)
    iters = 0
    calls = 0
    bore, w_rel = (None, None) if worn is None else worn
    dk = 4.0 * math.pi / n

    def cap(x, ex, ey):
        """The stage point held inside the bore, and the worn grid there."""
        if bore is None:
            e = math.hypot(ex, ey)
            if e > emax:
                ex *= emax / e
                ey *= emax / e
            return ex, ey, None, None
        alpha = bore.alpha(dk * x, ex)
        dn, df = bore.on_grid(alpha)
        e = math.hypot(ex, ey)
        if e > 0.0:
            em = bore.e_max(math.atan2(ey, ex), alpha, dn, df)
            if e > em:
                ex *= em / e
                ey *= em / e
        return ex, ey, alpha, (dn, df)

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
        if bore is None:
            e = math.hypot(ex, ey)
            if e > emax:
                ex *= emax / e
                ey *= emax / e
            ax, ay = _asperity(ex, ey, P)  # zero unless Greenwood-Tripp is in the loop
            v, it = film.invert(ex, ey, Fx - ax, Fy - ay, vg)
        else:
            ex, ey, alpha, (dn, df) = cap(x, ex, ey)
            wr = w_rel[i] * (1.0 - f) + w_rel[j] * f
            ax, ay = _asperity_worn(ex, ey, alpha, bore, P)
            v, it = film.invert(ex, ey, Fx - ax, Fy - ay, vg, worn=(dn, df, wr))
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
            ex, ey, _, _ = cap(x + 1.0, ex, ey)
    E[n, 0] = ex
    E[n, 1] = ey
    rate(float(n), ex, ey)
    E[n, 2:4] = vg
    return E, iters, calls
