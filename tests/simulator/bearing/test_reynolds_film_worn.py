"""The FD film on a worn bore (:meth:`ReynoldsFilm.bases_worn`, :class:`WornBore`).

Each test names what it checks and why its tolerance.
"""

import math

import numpy as np
import pytest

from simulator.bearing.reynolds import solve_reynolds
from simulator.bearing.reynolds_film import REYNOLDS_EPS_CAP, ReynoldsFilm, WornBore

R, L, C, MU = 0.024, 0.02, 1e-4, 0.03


def _scar(n, center_deg, depth, half_deg):
    """A smooth local scar of ``depth`` [m] over +-``half_deg`` about ``center_deg``."""
    psi = np.arange(n) * 360.0 / n
    d = (psi - center_deg + 180.0) % 360.0 - 180.0
    return depth * np.maximum(0.0, np.cos(np.radians(d) * 90.0 / half_deg)) * (np.abs(d) < half_deg)


def test_worn_operator_is_solve_reynolds_with_booker_transformation():
    """Definition: on a worn bore, solve_reynolds (journal and sleeve both turning, the
    wear term of the sleeve-carried profile in its right side) and the in-loop film
    (squeeze velocity plus the wedge of the profile driven by omega_j - omega_b) solve
    the same discrete equations. The discrete wedge of ``-e.n`` is the face difference,
    ``-k e.n'`` with ``k = sin(dth/2) / (dth/2)``, so the squeeze velocity of Booker's
    transformation carries that k: ``v_s = de - k omega_bar x e``. Same force to
    rounding (rtol 1e-9: two sparse solves of one well-conditioned M-matrix)."""
    nt, nz = 32, 8
    film = ReynoldsFilm(R, L, C, MU, nt, nz)
    dth = 2 * math.pi / nt
    k = math.sin(dth / 2) / (dth / 2)
    rng = np.random.default_rng(7)
    for _ in range(5):
        eps, ph = rng.uniform(0.2, 0.9), rng.uniform(-math.pi, math.pi)
        ex, ey = eps * C * math.cos(ph), eps * C * math.sin(ph)
        dex, dey = rng.normal(size=2) * 0.01
        wj, wb = rng.uniform(-500, 500, size=2)
        dn = _scar(nt, rng.uniform(0, 360), rng.uniform(0.05, 0.5) * C, 60.0)
        s = solve_reynolds(ex, ey, dex, dey, wj, wb, R, L, C, MU, n_theta=nt, n_z=nz, wear_depth=dn)
        wbar = 0.5 * (wj + wb)
        df = 0.5 * (dn + np.roll(dn, -1))
        vx, vy = dex + k * wbar * ey, dey - k * wbar * ex
        F = film.film_force(ex, ey, vx, vy, worn=(dn, df, wj - wb))
        np.testing.assert_allclose(F, [s.Fx, s.Fy], rtol=1e-9, atol=1e-11 * np.hypot(s.Fx, s.Fy))


def test_worn_inversion_is_exact():
    """Newton on the piecewise-affine worn-bore force (``J v + G``) finds the squeeze
    velocity whose force is the target: residual below the 1e-10 relative tolerance of
    :meth:`ReynoldsFilm.invert` (exact once the pressurised set repeats)."""
    film = ReynoldsFilm(R, L, C, MU, 32, 8)
    dn = _scar(32, 300.0, 0.3 * C, 50.0)
    worn = (dn, 0.5 * (dn + np.roll(dn, -1)), -600.0)
    ex, ey = 0.6 * C, -0.5 * C
    target = np.array([300.0, -4000.0])
    v, it = film.invert(ex, ey, *target, np.zeros(2), worn=worn)
    assert it <= 30
    F = film.film_force(ex, ey, *v, worn=worn)
    assert np.hypot(*(F - target)) <= 1e-10 * np.hypot(*target)
    # the wedge term is a real force: the round bore needs another velocity
    v0, _ = film.invert(ex, ey, *target, np.zeros(2))
    assert np.hypot(*(v - v0)) > 1e-3 * np.hypot(*v0)


def test_worn_hmin_is_the_minimum_over_the_shell():
    """Definition: the worn film's minimum ``min (c + delta - e cos(psi - psi_e))`` of the
    piecewise-linear profile, against a brute-force search on a 100x finer grid of the
    same interpolant (tolerance: that grid's sampling error, ``e (1 - cos(dpsi/2))`` plus
    the profile's slope times dpsi/2)."""
    film = ReynoldsFilm(R, L, C, MU, 32, 8)
    n = 360
    depth = _scar(n, 40.0, 0.2 * C, 25.0) + _scar(n, 200.0, 0.05 * C, 60.0)
    bore = WornBore(depth, film, 0.04, 0.14)
    rng = np.random.default_rng(1)
    e = rng.uniform(0.5, 1.15, 40) * C
    pe = rng.uniform(0, 2 * math.pi, 40)
    h, psi = bore.hmin(e, pe)
    fine = np.linspace(0, 2 * math.pi, 100 * n, endpoint=False)
    hf = C + bore.interp(fine)[None, :] - e[:, None] * np.cos(fine[None, :] - pe[:, None])
    dpsi = fine[1]
    slope = np.max(np.abs(np.diff(depth))) / (2 * math.pi / n)
    tol = C * 1.2 * (1 - math.cos(dpsi / 2)) + slope * dpsi / 2
    assert np.all(h <= hf.min(axis=1) + 1e-18)
    np.testing.assert_allclose(h, hf.min(axis=1), atol=tol)
    # the reported angle is where that minimum is
    np.testing.assert_allclose(C + bore.interp(psi) - e * np.cos(psi - pe), h, atol=1e-12 * C)


def test_uniform_depth_hmin_and_cap_are_the_larger_round_bore():
    """Definition: a uniform depth delta0 is the round bore of clearance c + delta0: its
    minimum film is c + delta0 - e at psi_e, and the journal is held at
    ``REYNOLDS_EPS_CAP (c + delta0)`` (rounding: 1e-15 relative)."""
    film = ReynoldsFilm(R, L, C, MU, 32, 8)
    d0 = 0.3 * C
    bore = WornBore(np.full(360, d0), film, 0.04, 0.14)
    e = np.array([0.2, 0.9, 1.2]) * C
    pe = np.radians([10.0, 123.4, 359.9])
    h, psi = bore.hmin(e, pe)
    np.testing.assert_allclose(h, C + d0 - e, rtol=1e-12)
    np.testing.assert_allclose(psi, pe, atol=1e-9)
    dn, df = bore.on_grid(0.7)
    em = bore.e_max(2.1, 0.7, dn, df)
    assert em == pytest.approx(REYNOLDS_EPS_CAP * (C + d0), rel=1e-15)
