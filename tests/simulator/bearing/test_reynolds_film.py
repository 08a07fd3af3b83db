"""The FD Reynolds solver in the loop (``force_model="reynolds"``, mobility dynamics).

Each test names what it checks and why its tolerance.
"""

import dataclasses
import math

import numpy as np
import pytest

from simulator.bearing.reynolds import solve_reynolds
from simulator.bearing.reynolds_film import ReynoldsFilm
from simulator.dynamics.cycle import simulate
from simulator.dynamics.result import CycleResult
from simulator.dynamics.reynolds_cycle import simulate_reynolds
from simulator.params import OperatingPoint, default_preset

R, L, C, MU = 0.024, 0.02, 1e-4, 0.03


def test_operator_is_solve_reynolds():
    """The per-eccentricity operator built in the loop is solve_reynolds' discretization
    (squeeze form, no rotation, half-Sommerfeld): same force to rounding."""
    film = ReynoldsFilm(R, L, C, MU, 32, 8)
    rng = np.random.default_rng(3)
    for _ in range(6):
        eps, ph = rng.uniform(0.0, 0.97), rng.uniform(-math.pi, math.pi)
        ex, ey = eps * C * math.cos(ph), eps * C * math.sin(ph)
        vx, vy = rng.normal(size=2) * 0.01
        F = film.film_force(ex, ey, vx, vy)
        s = solve_reynolds(ex, ey, vx, vy, 0.0, 0.0, R, L, C, MU, n_theta=32, n_z=8)
        np.testing.assert_allclose(F, [s.Fx, s.Fy], rtol=1e-10, atol=1e-12 * np.hypot(s.Fx, s.Fy))


def test_inversion_is_exact():
    """Newton on the piecewise-linear FD force finds the squeeze velocity whose force is
    the target (to 1e-10 relative: the pressurised set repeats, then it is exact), from a
    cold start."""
    film = ReynoldsFilm(R, L, C, MU, 32, 8)
    ex, ey = 0.6 * C, -0.5 * C
    target = np.array([300.0, -4000.0])
    v, it = film.invert(ex, ey, *target, np.zeros(2))
    assert it <= 20
    np.testing.assert_allclose(film.film_force(ex, ey, *v), target, rtol=1e-9)
    # homogeneity: twice the load, twice the velocity
    v2, _ = film.invert(ex, ey, *(2 * target), v)
    np.testing.assert_allclose(v2, 2 * v, rtol=1e-9)


def test_coupled_is_refused_with_a_clear_error():
    p = default_preset(options__force_model="reynolds")  # default dynamics: coupled
    with pytest.raises(ValueError, match="dynamics='mobility' only"):
        simulate(OperatingPoint(2000, 80), p)


def test_smoke_coarse_grid():
    """Coarse FD grid (32 x 8), 10 deg steps, one cycle, through simulate's dispatch:
    a finite, proper CycleResult with the mobility branch's fields (and shapes)."""
    p = default_preset(
        options__force_model="reynolds",
        options__dynamics="mobility",
        bearing__clearance=100e-6,
        solver__warmup_cycles=0,
    )
    op = OperatingPoint(2000, 80)
    r = simulate_reynolds(op, p, 1, n_theta=32, n_z=8, step_deg=10.0)
    assert isinstance(r, CycleResult)
    assert r.crank_deg.shape == (73,) and r.crank_deg[-1] == pytest.approx(720.0)
    assert np.all(np.isfinite(r.to_dataframe().to_numpy()))
    assert 0.0 < r.hmin_um < 100.0
    rm = simulate(op, p.with_(options__force_model="finite", solver__mobility_points=72))
    names = [f.name for f in dataclasses.fields(CycleResult)]
    for name in names:
        a, b = getattr(r, name), getattr(rm, name)
        if isinstance(b, np.ndarray):
            assert isinstance(a, np.ndarray) and a.shape == b.shape, name
    # the rigid load is the film force in the mobility method, whichever film
    np.testing.assert_allclose(r.fx, rm.fx, rtol=1e-12)
    np.testing.assert_allclose(r.state_end[1:3], [r.ex[-1], r.ey[-1]])
    assert r.stats["fd_grid"] == (32, 8)
    assert r.stats["factorizations"] == 4 * 72 + 1


def test_hmin_agrees_with_the_finite_table():
    """Default grid (64 x 16), 5 deg steps, 3 cycles at 1500 rpm / 50 N m / 100 um (the
    orbit stays at eps <= 0.95, inside the table's validated range): hmin within the
    finite table's stated tolerance (2 % on the force; the mobility hmin moves ~1:1 with
    the film force, measured 0.8-1.0 % per 1 %) plus the FD grid error (64 x 16 vs
    128 x 32 changes this hmin by < 0.01 %, allowed 0.5 %): 2.5 %. Measured 0.7 %.
    (At 3000 rpm / 110 N m / 100 um the orbit reaches eps 0.977, the table's edge, and
    the two differ by 2.6 %: docs/films.md.) Both with the same crank step, so the
    RK4 error cancels."""
    op = OperatingPoint(1500, 50)
    p = default_preset(options__dynamics="mobility", bearing__clearance=100e-6)
    r = simulate(op, p.with_(options__force_model="reynolds"))
    rf = simulate(op, p.with_(solver__mobility_points=144))
    assert r.eccentricity.max() < 0.96
    assert r.hmin_um == pytest.approx(rf.hmin_um, rel=0.025)
    assert abs(r.hmin_crank_deg - rf.hmin_crank_deg) <= 10.0


def test_grid_convergence():
    """64 x 16 against 128 x 32 (both spacings halved) at the same point: hmin within
    0.5 % (the grid error allowed above; measured < 0.01 %). About 9 s."""
    op = OperatingPoint(1500, 50)
    p = default_preset(
        options__dynamics="mobility", options__force_model="reynolds", bearing__clearance=100e-6
    )
    a = simulate_reynolds(op, p, 3)
    b = simulate_reynolds(op, p, 3, n_theta=128, n_z=32)
    assert a.hmin_um == pytest.approx(b.hmin_um, rel=0.005)
