"""Archard wear (seed eq 28) and Greenwood-Tripp mixed lubrication."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from simulator.bearing.contact import (
    _GL_W,
    _GL_X,
    GT_LOG_TABLE,
    asperity_force,
    asperity_force_gt,
    asperity_force_tab,
    asperity_pressure,
    asperity_table,
    gt_f52,
    gt_f52_fit,
    gt_vector,
)
from simulator.bearing.wear import BearingWearState, advance_wear, cycle_wear, mixed_wear_rate
from simulator.dynamics.cycle import simulate
from simulator.params import OperatingPoint, SurfaceParams, default_preset, paper_preset


def _f52_quad(lam):
    f = lambda s: (s - lam) ** 2.5 * math.exp(-s * s / 2)
    return quad(f, lam, np.inf, epsabs=0, epsrel=1e-12)[0] / math.sqrt(2 * math.pi)


def _p_exact(h, sf):
    """Greenwood-Tripp pressure from the exact F_5/2 (h >= 0) [Pa]."""
    lam = h / sf.roughness
    return sf.gt_constant * sf.e_star * float(gt_f52(lam)) if lam < 6.0 else 0.0


@pytest.mark.parametrize("lam", [0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.5])
def test_f52_exact_against_its_integral(lam):
    """F_5/2 via the parabolic cylinder function equals the defining integral (1e-9)."""
    assert gt_f52(lam) == pytest.approx(_f52_quad(lam), rel=1e-9)


def test_f52_fit_against_tabulated_integral():
    """The 4.4086e-5 (4 - l)^6.804 fit is within 11 % of the integral for l <= 2 (measured
    max 10.7 %), and underestimates badly beyond 2.5 (factor 4 at l = 3), which is why the
    exact form is used in the kernels."""
    lam = np.linspace(0.0, 2.0, 21)
    ex = np.array([_f52_quad(v) for v in lam])
    assert np.max(np.abs(gt_f52_fit(lam) / ex - 1)) < 0.11
    assert gt_f52_fit(3.0) / _f52_quad(3.0) < 0.3


def test_asperity_force_against_quadrature():
    """16-point Gauss-Legendre over the contact arc on the tabulated F_5/2 vs adaptive
    quadrature of -R L int p_a(c - e cos psi) cos psi dpsi with the exact F_5/2
    (1e-4: the table's 1.2e-5 plus the Gauss rule on the smooth arc)."""
    sf = SurfaceParams()
    c, R, L = 400e-6, 0.024, 0.02
    for hmin in (0.1e-6, 0.5e-6, 1.0e-6, 1.5e-6):
        e = c - hmin
        fx, fy = asperity_force(
            e, 0.0, c, R, L, sf.roughness, sf.gt_constant * sf.e_star, GT_LOG_TABLE, _GL_X, _GL_W
        )

        def integrand(psi, e=e):
            return _p_exact(c - e * math.cos(psi), sf) * math.cos(psi)

        ref = -R * L * 2 * quad(integrand, 0, math.pi, limit=400, epsrel=1e-10)[0]
        assert fx == pytest.approx(ref, rel=1e-4)
        assert fy == 0.0


@pytest.mark.parametrize("clearance", [50e-6, 400e-6])
def test_tabulated_asperity_force_matches_quadrature(clearance):
    """The mobility orbit's asperity table (log |F| on lambda = 0, 0.1, ..., 4-point
    Lagrange cubics) against the 16-point quadrature it tabulates, at many film ratios
    and attitudes: 2e-5 relative from lambda 0 to 5 (the cubic error on a 0.1 grid is
    ~1e-7; what remains is the kink of the quadrature's log-linear F_5/2 table, 1e-5),
    and the quadrature itself outside that range (bit for bit)."""
    p = default_preset(bearing__clearance=clearance)
    gt = gt_vector(p)
    c, R, L, sigma = clearance, p.bearing.radius, p.bearing.length, p.surface.roughness
    tab = asperity_table(c, R, L, gt)
    rng = np.random.default_rng(7)
    for lam in np.concatenate((rng.uniform(0.0, 5.0, 400), [0.0, 0.05, 4.999])):
        e, a = c - lam * sigma, rng.uniform(0, 2 * math.pi)
        ref = asperity_force_gt(e * math.cos(a), e * math.sin(a), c, R, L, gt)
        got = asperity_force_tab(e * math.cos(a), e * math.sin(a), c, R, L, gt, tab)
        assert got == pytest.approx(ref, rel=2e-5, abs=1e-12 * abs(ref[0] + 1j * ref[1]))
    for lam in (-0.5, 5.01, 5.5, 5.99, 6.5):
        e = c - lam * sigma
        ref = asperity_force_gt(e * 0.6, e * 0.8, c, R, L, gt)
        assert asperity_force_tab(e * 0.6, e * 0.8, c, R, L, gt, tab) == ref


@pytest.fixture(scope="module")
def worn_mixed():
    p = default_preset(bearing__clearance=400e-6)
    return simulate(OperatingPoint(3000, 110), p)


def test_mixed_wear_rate_equals_shell_map_rate(worn_mixed):
    """The env's fast mixed rate (Gauss-Legendre over the contact arc at each instant)
    and cycle_wear's shell-map rate are the same time mean of (K/H) U_s W_a: at 400 um /
    3000 rpm / 110 N m they agree within 1e-3 on a 1440-point shell (rectangle rule on
    a periodic integrand resolved by ~20 points across the arc; measured 2e-5), and the
    rate is positive (the film is below 6 sigma there)."""
    fast = mixed_wear_rate(worn_mixed)
    assert fast > 0.0
    assert cycle_wear(worn_mixed, n_shell=1440).mean_rate_mixed == pytest.approx(fast, rel=1e-3)


def test_local_wear_integrates_to_volume_rate(worn_mixed):
    """Integral over the shell of the depth rate (K/H) p_a U_s equals (K/H) U_s W_a with W_a
    the asperity load from an independent adaptive quadrature of p_a at the worst instant
    (1e-3: the 3600-point shell grid resolves the contact arc to that; the exact F_5/2 is
    used in the quadrature)."""
    r = worn_mixed
    w = cycle_wear(r, n_shell=3600)
    i = int(np.argmax(w.rate_mixed))
    sf, bp = r.params.surface, r.params.bearing
    e = r.eccentricity[i] * bp.clearance
    wa = (
        bp.radius
        * bp.length
        * quad(
            lambda psi: _p_exact(bp.clearance - e * math.cos(psi), sf),
            -math.pi,
            math.pi,
            limit=500,
            points=[0.0],
        )[0]
    )
    us = bp.radius * abs(r.crank_speed[i] - r.rod_speed[i])
    kh = sf.wear_coefficient / sf.hardness_pa
    assert wa > 0
    assert w.rate_mixed[i] == pytest.approx(kh * us * wa, rel=1e-3)
    # and the time-mean depth map integrates to the time-mean volume rate
    dpsi = 2 * math.pi / w.shell_deg.size
    vol = w.mean_depth_rate.sum() * dpsi * bp.radius * bp.length
    assert vol == pytest.approx(w.mean_rate_mixed, rel=1e-9)


def test_zero_wear_with_thick_film():
    """Normal clearance at 1500 rpm / 50 N m: hmin well above 1 um and above 6 sigma, so
    both laws give exactly zero wear (the paper's Table III row 1)."""
    r = simulate(OperatingPoint(1500, 50), default_preset(bearing__clearance=100e-6))
    w = cycle_wear(r)
    assert r.hmin_um > 2.0
    assert w.mean_rate_paper == 0.0
    assert w.mean_rate_mixed == 0.0


def test_paper_rule_is_archard_below_one_micron():
    """Eq 28: W = K F U / H exactly where h_min < 1 um, zero elsewhere (hand formula)."""
    r = simulate(OperatingPoint(3000, 110), paper_preset(bearing__clearance=400e-6))
    w = cycle_wear(r)
    sf = r.params.surface
    kh = sf.wear_coefficient / (sf.hardness_hv * 9.80665e6)
    mask = r.hmin < 1e-6
    np.testing.assert_allclose(w.rate_paper[mask], kh * r.force[mask] * r.sliding_velocity[mask])
    assert np.all(w.rate_paper[~mask] == 0.0)


@pytest.mark.parametrize("growth", ["uniform", "profile"])
def test_clearance_growth_conserves_volume(worn_mixed, growth):
    """Volume added equals rate x time, and the clearance (uniform) or the depth map
    (profile) holds exactly that volume (V = 2 pi R L dc, or the integral of the depth)."""
    r = worn_mixed
    w = cycle_wear(r)
    bp = r.params.bearing
    st = BearingWearState(clearance0=bp.clearance, growth=growth)
    dt = 3600.0
    st2 = advance_wear(st, w, "mixed", dt, bp.radius, bp.length)
    assert st2.wear_volume == pytest.approx(w.mean_rate_mixed * dt, rel=1e-9)
    dc = st2.clearance(bp.radius, bp.length) - bp.clearance
    assert 2 * math.pi * bp.radius * bp.length * dc == pytest.approx(st2.wear_volume, rel=1e-9)


def test_worn_pocket_raises_local_film(worn_mixed):
    """A worn pocket where the journal runs closest deepens the film there: the minimum
    over the shell of h = c0 + delta - e cos(psi - psi_min) can only grow, and does grow
    at the worst instant (asperity pressure falls with it)."""
    r = worn_mixed
    n = 360
    w0 = cycle_wear(r, n_shell=n)
    i = int(np.argmin(r.hmin))
    depth = np.zeros(n)
    k = int(round(r.hmin_shell_deg[i])) % n
    for j in range(-10, 11):
        depth[(k + j) % n] = 0.5e-6 * math.cos(math.radians(9 * j))
    # the mean clearance c0 + mean(delta) stays the simulated one
    w1 = cycle_wear(r, wear_depth=depth, n_shell=n)
    assert w1.hmin_profile[i] > w0.hmin_profile[i]
    assert w1.rate_mixed[i] < w0.rate_mixed[i]


def test_tabulated_f52_matches_exact():
    """The log-linear table used in the kernels and maps equals the parabolic-cylinder
    form within 2e-5 on a dense grid: log-linear interpolation on the 0.01-spaced table
    errs by about (0.01)^2 / 8 |d2 ln F / d lambda2| (measured 1.2e-5)."""
    sf = SurfaceParams()
    lam = np.linspace(0.0, 5.9, 997)
    p = asperity_pressure(lam * sf.roughness, sf) / (sf.gt_constant * sf.e_star)
    np.testing.assert_allclose(p, gt_f52(lam), rtol=2e-5)
