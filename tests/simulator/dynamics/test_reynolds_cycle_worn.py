"""The worn bore in the FD cycle driver (``simulate_reynolds(..., wear_depth=...)``).

Each test names what it checks and why its tolerance. The operating point of the
physics tests is the v1 nominal unit (100 um, 11.5 mPa s, 0.35 um roughness) at
3000 rpm / 110 N m, where the Greenwood-Tripp asperities share the load in the loop, so
the worn asperity force is exercised too.
"""

import numpy as np
import pytest

from simulator.bearing.reynolds_film import ReynoldsFilm, WornBore
from simulator.bearing.wear import cycle_wear
from simulator.dynamics.param_vector import parameter_vector
from simulator.dynamics.reynolds_cycle import simulate_reynolds
from simulator.layout import PI
from simulator.params import OperatingPoint, default_preset

C = 100e-6
OP = OperatingPoint(3000, 110)


def _params(clearance=C):
    return default_preset(
        options__dynamics="mobility",
        options__force_model="reynolds",
        bearing__clearance=clearance,
        bearing__viscosity=0.0115,
        surface__roughness=0.35e-6,
    )


def test_zero_profile_is_the_round_bore_bit_for_bit():
    """Definition: delta = 0 is the round bore; None and zeros give the same arrays, bit
    for bit (coarse grid, one cycle: the identity does not depend on resolution)."""
    p = _params()
    kw = dict(n_theta=32, n_z=8, step_deg=10.0)
    a = simulate_reynolds(OP, p, 1, **kw)
    b = simulate_reynolds(OP, p, 1, wear_depth=np.zeros(360), **kw)
    for name in ("ex", "ey", "dex", "dey", "hmin", "hmin_shell_deg", "fx", "fy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert "wear_depth" not in b.stats


def test_uniform_profile_is_the_larger_clearance():
    """Definition: a uniform depth delta0 everywhere is the round bore of clearance
    c + delta0 (same film thickness at every node, same asperity arc and quadrature, same
    cap). The two runs differ only by rounding in the interpolated depth, which the
    Newton inversion (1e-10 relative force residual per stage) may turn into a different
    iterate: over 4 x 72 stages of a contracting orbit that bounds the orbit's relative
    difference by about 3e-8; allowed 1e-7 on e and h_min. The asperities carry load in
    this cycle (h_min < 6 sigma), so the worn asperity force is in the comparison; so is
    the cycle's wear (cycle_wear on the carried profile, same tolerance)."""
    d0 = 2e-6
    kw = dict(n_theta=32, n_z=8, step_deg=10.0)
    a = simulate_reynolds(OP, _params(C + d0), 2, **kw)
    b = simulate_reynolds(OP, _params(C), 2, wear_depth=np.full(360, d0), **kw)
    assert a.hmin.min() < 6 * 0.35e-6
    np.testing.assert_allclose(b.ex, a.ex, rtol=0, atol=1e-7 * (C + d0))
    np.testing.assert_allclose(b.ey, a.ey, rtol=0, atol=1e-7 * (C + d0))
    np.testing.assert_allclose(b.hmin, a.hmin, rtol=1e-7, atol=1e-7 * 1e-6)
    wa, wb = cycle_wear(a), cycle_wear(b)
    assert wb.mean_rate_mixed == pytest.approx(wa.mean_rate_mixed, rel=1e-6)


def test_scar_at_the_minimum_film_raises_it():
    """Physics (film conformity): the scar this cycle wears (the shape of its mean
    depth-rate map, 0.5 um deep, peaked at the shell angle of its minimum film) raises
    the cycle's h_min, here by several per cent (measured 8 %): the journal is carried
    on a conforming film. Required: more than 2 %, well above the FD grid error of h_min
    (64 x 16 against 128 x 32: < 0.01 %, tests/simulator/bearing/test_reynolds_film.py).
    The same scar 180 deg away, in the unloaded half of the shell, changes h_min by less
    than a fifth of that (measured 0.05 %). Checks the shell-angle mapping: a scar placed
    by cycle_wear's convention sits under the journal in the FD solve. About 6 s."""
    p = _params()
    r0 = simulate_reynolds(OP, p, 2)
    w = cycle_wear(r0).mean_depth_rate
    i0 = int(np.argmin(r0.hmin))
    peak = np.argmax(w) * 360.0 / w.size
    assert abs((peak - r0.hmin_shell_deg[i0] + 180.0) % 360.0 - 180.0) < 5.0
    scar = 0.5e-6 * w / w.max()
    r_at = simulate_reynolds(OP, p, 2, initial_state=r0.state_end, wear_depth=scar)
    r_op = simulate_reynolds(OP, p, 2, initial_state=r0.state_end, wear_depth=np.roll(scar, 180))
    rise = r_at.hmin.min() / r0.hmin.min() - 1.0
    assert rise > 0.02
    assert abs(r_op.hmin.min() / r0.hmin.min() - 1.0) < 0.2 * rise
    # conformity also lowers the asperity wear
    assert cycle_wear(r_at).mean_rate_mixed < cycle_wear(r0).mean_rate_mixed


def test_the_fd_frame_is_the_shell_frame_of_the_result():
    """Frame consistency (definition of the shell angle, ``result._derive``): at every
    output sample the global angle the FD solver gives shell angle 0 (``WornBore.alpha``,
    the rod axis) plus the reported shell angle of e is the global angle of e (to
    rounding, 1e-9 rad), and that frame turns with the sleeve: ``d alpha/dt`` equals
    ``omega_b = -phi_dot`` of the rigid engine (central differences on the 10 deg output
    grid; their error ``(d theta)^2 / 6`` of the third derivative bounds the difference by
    2 % of max |phi_dot|)."""
    p = _params()
    depth = np.full(360, 1e-6)
    depth[100:140] += 2e-6
    r = simulate_reynolds(OP, p, 1, n_theta=32, n_z=8, step_deg=10.0, wear_depth=depth)
    P = parameter_vector(p, OP)
    bore = WornBore(depth, ReynoldsFilm(0.024, 0.02, C, 0.01, 32, 8), P[PI["R"]], P[PI["b"]])
    crank = np.radians(r.crank_deg)
    alpha = np.array([bore.alpha(t, x) for t, x in zip(crank, r.ex, strict=True)])
    g = alpha + np.radians(r.stats["e_shell_deg"]) - np.arctan2(r.ey, r.ex)
    np.testing.assert_allclose(np.angle(np.exp(1j * g)), 0.0, atol=1e-9)
    au = np.unwrap(alpha)
    rate = (au[2:] - au[:-2]) / (r.time_s[2:] - r.time_s[:-2])
    omega_b = -r.rod_speed[1:-1]
    assert np.max(np.abs(rate - omega_b)) < 0.02 * np.max(np.abs(r.rod_speed))


def test_cycle_wear_reads_the_carried_profile():
    """cycle_wear on a worn-bore cycle uses the profile it was run on: passing it again
    gives the same wear, passing another raises naming the parameter."""
    p = _params()
    depth = np.full(360, 1e-6)
    r = simulate_reynolds(OP, p, 1, n_theta=32, n_z=8, step_deg=10.0, wear_depth=depth)
    a, b = cycle_wear(r), cycle_wear(r, wear_depth=depth)
    assert a.mean_rate_mixed == b.mean_rate_mixed
    with pytest.raises(ValueError, match="wear_depth"):
        cycle_wear(r, wear_depth=2 * depth)


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros((2, 360)), "1-D array"),
        (np.zeros(4), "n_shell >= 8"),
        (np.full(360, np.nan), "finite"),
        (np.full(360, -1e-6), r"\[0, 4 c\]"),
        (np.full(360, 5 * C), r"\[0, 4 c\]"),
    ],
)
def test_bad_wear_depth_is_refused_by_name(bad, match):
    """Bad input raises a ValueError naming wear_depth and what is allowed."""
    with pytest.raises(ValueError, match="wear_depth") as ei:
        simulate_reynolds(OP, _params(), 1, n_theta=32, n_z=8, step_deg=10.0, wear_depth=bad)
    assert ei.match(match)


def test_simulate_passes_the_worn_bore_to_the_fd_driver_only():
    """``simulate(wear_depth=...)`` is ``simulate_reynolds(wear_depth=...)`` for
    ``force_model="reynolds"`` (the same call, so the same numbers bit for bit), and a
    round-bore film model refuses it by name (its closed forms have no bore profile)."""
    from simulator.dynamics.cycle import simulate

    p = _params()
    depth = np.full(72, 1e-6)
    a = simulate(OP, p, cycles=1, wear_depth=depth)
    b = simulate_reynolds(OP, p, 1, wear_depth=depth)
    assert np.array_equal(a.hmin, b.hmin) and np.array_equal(a.ex, b.ex)
    with pytest.raises(ValueError, match="wear_depth is taken only with force_model='reynolds'"):
        simulate(OP, p.with_(options__force_model="finite"), cycles=1, wear_depth=depth)


def test_film_thickness_of_a_worn_cycle_has_its_minimum_at_hmin():
    """``CycleResult.film_thickness`` of a cycle run on a worn bore (definition: ``c +
    delta - e cos(psi - psi_e)``): its minimum over the shell at each crank angle is the
    reported ``hmin``: never below it (hmin is the exact minimum of the piecewise-linear
    film), and above it by at most the grid's sampling error: the profile's nodes lie on
    the 0.25 deg grid, and between them the film's curvature is about e, so a minimum
    between two grid points is missed by at most e (dpsi / 2)^2 / 2 = 100 um x
    (2.2e-3 rad)^2 / 2 = 2.4e-10 m; 1e-9 m allows four times that."""
    p = _params()
    depth = np.zeros(72)
    depth[60:72] = np.linspace(0.0, 1.5e-6, 12)  # a ramp scar, shell 300-355 deg
    r = simulate_reynolds(OP, p, 1, wear_depth=depth)
    psi, h = r.film_thickness(n_shell=72 * 20)
    assert np.all(h.min(axis=1) >= r.hmin - 1e-15)
    np.testing.assert_allclose(h.min(axis=1), r.hmin, rtol=0, atol=1e-9)
