"""Tests of the finite-difference Reynolds solver :mod:`simulator.bearing.reynolds`.

Each test names the limit it checks and justifies its tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.bearing.films import film_force
from simulator.bearing.reynolds import ReynoldsSolution, solve_reynolds

R, L, C, MU = 0.024, 0.02, 1e-4, 0.03


def _force(s):
    return np.array([s.Fx, s.Fy])


def _richardson(*args, grids=((128, 16), (256, 32)), **kw):
    """Second-order Richardson extrapolation from two grids (both spacings halved)."""
    f = [_force(solve_reynolds(*args, n_theta=nt, n_z=nz, **kw)) for nt, nz in grids]
    return (4.0 * f[1] - f[0]) / 3.0


def test_solution_structure():
    """Shapes, symmetry about z = 0, p = 0 at the ends, p >= 0, h = c - e.n."""
    s = solve_reynolds(4e-5, 3e-5, 0.01, 0.0, 300.0, 0.0, R, L, C, MU, n_theta=64, n_z=16)
    assert isinstance(s, ReynoldsSolution)
    assert s.p.shape == (64, 17) and s.z.shape == (17,) and s.h.shape == (64,)
    np.testing.assert_allclose(s.p, s.p[:, ::-1], rtol=0, atol=0)
    assert np.all(s.p[:, 0] == 0) and np.all(s.p[:, -1] == 0) and np.all(s.p >= 0)
    np.testing.assert_allclose(s.h, C - 4e-5 * np.cos(s.theta) - 3e-5 * np.sin(s.theta))
    assert s.residual < 1e-10 and s.iterations == 1


@pytest.mark.parametrize("eps,ang", [(0.3, 1.0), (0.6, -2.0), (0.8, 0.3)])
def test_short_bearing_limit(eps, ang):
    """L/D = 0.05: the FD solution (Richardson-extrapolated) tends to the
    short (Ocvirk) closed form with the exact Guembel region.  The neglected
    circumferential flow is O((L/D)^2 / (1-eps)) relative: measured 0.2 %,
    0.6 %, 1.4 % at eps 0.3, 0.6, 0.8; tolerance 2 %."""
    Ls = 0.05 * 2 * R
    st = (eps * C * math.cos(ang), eps * C * math.sin(ang), 0.01, -0.02, 300.0, 0.0, R, Ls, C, MU)
    G = _richardson(*st)
    F = np.array(film_force(1, *st))
    assert np.linalg.norm(F - G) <= 0.02 * np.linalg.norm(F)


@pytest.mark.parametrize("eps", [0.3, 0.6])
def test_long_bearing_limit(eps):
    """L/D -> inf: the FD force per unit length tends to the long
    (Sommerfeld) closed form, whose pressure constant (int h^3 p = 0) is the
    one the finite bearing selects.  End effects decay as D/L (measured 4.7 %
    at L/D = 20, 2.4 % at 40), so the two are extrapolated linearly in D/L to
    D/L = 0; tolerance 1 % (measured < 0.3 %)."""
    out = []
    for ld in (20.0, 40.0):
        Lx = ld * 2 * R
        st = (eps * C, 0.0, 0.001, 0.0, 300.0, 0.0, R, Lx, C, MU)
        G = _richardson(*st, grids=((64, 64), (128, 128)))
        out.append(G / Lx)
    ext = 2 * out[1] - out[0]
    F = np.array(film_force(0, eps * C, 0.0, 0.001, 0.0, 300.0, 0.0, R, 1.0, C, MU))
    assert np.linalg.norm(ext - F) <= 0.01 * np.linalg.norm(F)


def test_grid_convergence_second_order():
    """Half-Sommerfeld force on four grids (spacings halved each time): the
    observed order log2(|F1-F2|/|F2-F3|) is ~2 (measured 1.8 and 2.0; the
    cavitation kink makes the coarsest pair slightly lower); asserted in
    [1.6, 2.4].  Richardson from the two finest grids agrees with the finest
    to < 0.5 %."""
    st = (0.6 * C, 0.2 * C, 0.01, -0.02, 300.0, 0.0, R, L, C, MU)
    grids = ((32, 4), (64, 8), (128, 16), (256, 32))
    F = [_force(solve_reynolds(*st, n_theta=nt, n_z=nz)) for nt, nz in grids]
    orders = [
        math.log2(np.linalg.norm(F[i] - F[i + 1]) / np.linalg.norm(F[i + 1] - F[i + 2]))
        for i in (0, 1)
    ]
    assert all(1.6 <= o <= 2.4 for o in orders), orders
    rich = (4 * F[3] - F[2]) / 3
    assert np.linalg.norm(rich - F[3]) <= 5e-3 * np.linalg.norm(rich)


@pytest.mark.parametrize(
    "eps,de,w", [(0.5, (0.0, 0.0), 300.0), (0.8, (0.005, 0.01), 300.0), (0.7, (-0.02, 0.0), 50.0)]
)
def test_swift_stieber(eps, de, w):
    """Reynolds (Swift-Stieber) cavitation: p >= 0 everywhere, complementarity
    (the discrete equation holds on the pressurised nodes, residual < 1e-10),
    and a load of the same order as half-Sommerfeld: the rupture boundary
    moves downstream and the film re-forms later, so |F_SS|/|F_HS| in
    [0.7, 1.5] (measured 0.98-1.3)."""
    st = (eps * C * 0.6, eps * C * 0.8, de[0], de[1], w, 0.0, R, L, C, MU)
    hs = solve_reynolds(*st)
    ss = solve_reynolds(*st, cavitation="swift-stieber")
    assert np.all(ss.p >= 0)
    assert ss.residual < 1e-10
    assert 1 <= ss.iterations < 50
    ratio = np.linalg.norm(_force(ss)) / np.linalg.norm(_force(hs))
    assert 0.7 <= ratio <= 1.5, ratio


def test_swift_stieber_close_to_half_sommerfeld_for_pure_approach():
    """Pure radial approach: the film ruptures only in the far, low-pressure
    half, where both conditions give p ~ 0, so the loads agree closely
    (measured 0.1 %; tolerance 1 %) and the side force vanishes by symmetry."""
    st = (0.5 * C, 0.0, 0.01, 0.0, 0.0, 0.0, R, L, C, MU)
    hs = solve_reynolds(*st)
    ss = solve_reynolds(*st, cavitation="swift-stieber")
    assert ss.Fx == pytest.approx(hs.Fx, rel=1e-2)
    assert abs(ss.Fy) < 1e-9 * abs(ss.Fx)


def test_wear_depth_zero_and_uniform():
    """wear_depth = 0 is the round bore (identical arrays); a uniform wear
    depth d equals a round bore of clearance c + d to rounding (the same
    discrete h at every node and face; tolerance 1e-10 relative)."""
    st = (5e-5, -2e-5, 0.01, 0.02, 250.0, 20.0)
    base = solve_reynolds(*st, R, L, C, MU, n_theta=96, n_z=16)
    zero = solve_reynolds(*st, R, L, C, MU, n_theta=96, n_z=16, wear_depth=np.zeros(96))
    np.testing.assert_array_equal(base.p, zero.p)
    d = 2e-5
    worn = solve_reynolds(*st, R, L, C, MU, n_theta=96, n_z=16, wear_depth=np.full(96, d))
    worn_c = solve_reynolds(
        *st, R, L, C, MU, n_theta=96, n_z=16, wear_depth=lambda th: np.full_like(th, d)
    )
    big = solve_reynolds(*st, R, L, C + d, MU, n_theta=96, n_z=16)
    np.testing.assert_allclose(_force(worn), _force(big), rtol=1e-10)
    np.testing.assert_allclose(_force(worn_c), _force(big), rtol=1e-10)


def test_local_wear_scar_reduces_load():
    """A worn arc (Dufrane-like scar, 5 um deep, 60 deg wide) centred at the
    minimum film thickens the film there: the load drops, the solution stays
    finite, and array and callable inputs agree to discretisation (the array
    is sampled at nodes and averaged to faces: 2nd order, 1 %)."""

    def scar(th):
        x = (th + np.pi) % (2 * np.pi) - np.pi  # around theta = 0
        return np.where(np.abs(x) < np.pi / 6, 5e-6 * np.cos(3 * x), 0.0)

    st = (0.8 * C, 0.0, 0.0, 0.0, 300.0, 0.0, R, L, C, MU)
    round_ = solve_reynolds(*st)
    worn = solve_reynolds(*st, wear_depth=scar)
    worn_a = solve_reynolds(*st, wear_depth=scar(2 * np.pi * np.arange(128) / 128))
    assert np.linalg.norm(_force(worn)) < np.linalg.norm(_force(round_))
    np.testing.assert_allclose(_force(worn_a), _force(worn), rtol=1e-2)


def test_sleeve_rotation_only_matters_through_wbar_for_round_bore():
    """Round bore: only wbar = (wj + wb)/2 enters (Booker's pure-squeeze
    velocity), so (wj, wb) = (300, 0) and (150, 150) give the same force."""
    a = solve_reynolds(4e-5, 1e-5, 0.0, 0.0, 300.0, 0.0, R, L, C, MU)
    b = solve_reynolds(4e-5, 1e-5, 0.0, 0.0, 150.0, 150.0, R, L, C, MU)
    np.testing.assert_allclose(_force(a), _force(b), rtol=1e-12)


def test_no_nan_centred_and_near_contact():
    """eps = 0 with no motion gives zero; eps = 0.99 stays finite."""
    s = solve_reynolds(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, R, L, C, MU)
    assert s.Fx == 0.0 and s.Fy == 0.0
    s = solve_reynolds(0.99 * C, 0.0, 0.0, 0.0, 300.0, 0.0, R, L, C, MU, n_theta=256)
    assert np.isfinite(s.Fx) and np.isfinite(s.Fy)


def test_validation_errors():
    """Errors name the parameter and the allowed range."""
    with pytest.raises(ValueError, match="cavitation"):
        solve_reynolds(0, 0, 0, 0, 1, 0, R, L, C, MU, cavitation="elrod")
    with pytest.raises(ValueError, match="n_z"):
        solve_reynolds(0, 0, 0, 0, 1, 0, R, L, C, MU, n_z=7)
    with pytest.raises(ValueError, match="h <= 0"):
        solve_reynolds(1.01 * C, 0, 0, 0, 1, 0, R, L, C, MU)
    with pytest.raises(ValueError, match="wear_depth"):
        solve_reynolds(0, 0, 0, 0, 1, 0, R, L, C, MU, wear_depth=np.zeros(5))
    with pytest.raises(ValueError, match="L"):
        solve_reynolds(0, 0, 0, 0, 1, 0, R, -1.0, C, MU)
