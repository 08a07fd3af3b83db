"""The surrogate's minimum film thickness between the table nodes (``envs._interp``, module
docstring "Minimum film thickness"): the lower envelope of two branches, the compiled
kernel against its plain-Python twin, the nodes, the degradation kernel's film-collapse
clearance, and the default table against the full simulator off the nodes."""

import math

import numpy as np
import pytest

from envs import _interp as I
from envs import degradation as D
from envs.backend import EnvPhysics
from envs.surrogate import GRIDS, ResponseTable


@pytest.fixture(scope="module")
def table():
    """The shipped default table (loads in under a second; nothing is built)."""
    return ResponseTable.load_or_build(GRIDS["default"], EnvPhysics(), progress=False)


def _two_branch_table():
    """A table whose h_min is the lower envelope of two branches, each exactly linear in
    log speed, load, log clearance and viscosity (closed form), with the shell angle of
    each branch's minimum (355 and 330 deg): branch A rises with speed, branch B falls,
    and they cross at 2000 rpm, inside the speed interval (1900, 2100) rpm."""
    speed = np.array([1500.0, 1700.0, 1900.0, 2100.0, 2400.0, 2700.0, 3000.0])
    load = np.array([50.0, 70.0, 90.0, 110.0])
    logc = np.log(np.array([100e-6, 200e-6, 400e-6]))
    visc = np.array([0.008, 0.010, 0.012, 0.015])
    ls = np.log(speed / 2000.0)

    def common(load_, logc_, visc_):
        return (
            math.log(0.5e-6)
            - 0.004 * (load_ - 80.0)
            - 1.0 * (logc_ - math.log(200e-6))
            + (60.0 * (visc_ - 0.011))
        )

    def envelope(ls_):
        return min(1.2 * ls_, -1.5 * ls_), (355.0 if 1.2 * ls_ <= -1.5 * ls_ else 330.0)

    shape = (len(speed), len(load), len(logc), len(visc))
    lh = np.empty(shape)
    ang = np.empty(shape)
    for idx in np.ndindex(shape):
        i, j, k, m = idx
        e, g = envelope(ls[i])
        lh[idx] = common(load[j], logc[k], visc[m]) + e
        ang[idx] = g
    return (speed, load, logc, visc), lh, ang, common, envelope


def test_lower_envelope_of_two_branches_is_reproduced_across_the_kink():
    """h_min = min of two branches linear in log speed (closed form above): between the
    two nodes around the crossing the scheme takes the smaller of the two branches, each
    extrapolated from its own two nodes, so it reproduces the envelope exactly (to
    rounding, 1e-12 relative); multilinear interpolation of the same nodes cuts the corner
    there (by 5-9 % at these slopes: the check that this test can fail)."""
    (speed, load, logc, visc), lh, ang, common, envelope = _two_branch_table()
    la0 = np.log(speed)
    lt = np.ascontiguousarray(I.speed_lines(lh, ang, la0, load))
    rng = np.random.default_rng(0)
    n = 200
    q = np.column_stack(
        [
            rng.uniform(1900.0, 2100.0, n),
            rng.uniform(50.0, 110.0, n),
            rng.uniform(logc[0], logc[-1], n),
            rng.uniform(0.008, 0.015, n),
        ]
    )
    out = np.empty(n)
    I.interp_hmin(lt, 0, la0, load, logc, visc, q, out)
    exact = np.array(
        [math.exp(common(r[1], r[2], r[3]) + envelope(math.log(r[0] / 2000.0))[0]) for r in q]
    )
    np.testing.assert_allclose(out, exact, rtol=1e-12)
    # multilinear in h (the old scheme) over the crossing interval: well off
    f = (q[:, 0] - 1900.0) / 200.0
    h_lo = np.exp([common(r[1], r[2], r[3]) + envelope(math.log(1900.0 / 2000.0))[0] for r in q])
    h_hi = np.exp([common(r[1], r[2], r[3]) + envelope(math.log(2100.0 / 2000.0))[0] for r in q])
    lin = (1 - f) * h_lo + f * h_hi
    assert np.max(np.abs(lin / exact - 1)) > 0.05


def test_compiled_kernel_equals_its_plain_python_twin(table):
    """:func:`envs._interp.interp_hmin` (through :meth:`ResponseTable.query`) against
    :func:`envs._interp.hmin_reference`, the scheme written plainly, at 300 random points
    of the default table (which has 421 branch switches along speed and 287 along load):
    equal to rounding (1e-12 relative; the two sum in different orders)."""
    rng = np.random.default_rng(1)
    n = 300
    s, l_ = rng.uniform(1500, 3000, n), rng.uniform(50, 110, n)
    c = np.exp(rng.uniform(math.log(85e-6), math.log(470e-6), n))
    mu = rng.uniform(0.008, 0.015, n)
    h = table.query(s, l_, c, mu, np.full(n, 0.35e-6))["hmin"]
    ref = [
        I.hmin_reference(
            table.d["hmin"],
            table.d["hmin_shell_deg"],
            table.axes,
            (s[i], l_[i], math.log(c[i]), mu[i]),
        )
        for i in range(n)
    ]
    np.testing.assert_allclose(h, ref, rtol=1e-12)


def test_hmin_is_continuous_along_speed_and_load(table):
    """h_min is a continuous function of the set-point (every decision of the scheme is
    fixed per node interval, the load decisions blended across the speed interval, the
    envelope kept above the chord): along 60 random lines in speed and 60 in load, 4000
    points each, no step of log h_min exceeds 1e-3. A smooth h_min moves less: its
    steepest dependences on the table are |d log h / d log speed| < 2 (the branches'
    slopes) and |d log h / d load| < 0.03 per N m, so under 3.5e-4 and 4.5e-4 per step; the
    jumps of up to 1.7 % that deciding from the speed-reduced lines' angles made would
    fail it."""
    rng = np.random.default_rng(4)
    n = 4000
    for axis, (lo, hi) in ((0, (1500.0, 3000.0)), (1, (50.0, 110.0))):
        for _ in range(60):
            cols = [
                np.full(n, rng.uniform(1500, 3000)),
                np.full(n, rng.uniform(50, 110)),
                np.full(n, math.exp(rng.uniform(math.log(85e-6), math.log(470e-6)))),
                np.full(n, rng.uniform(0.008, 0.015)),
            ]
            cols[axis] = np.geomspace(lo, hi, n) if axis == 0 else np.linspace(lo, hi, n)
            h = table.query(*cols, np.full(n, 0.35e-6))["hmin"]
            assert np.max(np.abs(np.diff(np.log(h)))) < 1e-3, (axis, [c[0] for c in cols])


def test_interpolant_passes_through_every_node(table):
    """An interpolant reproduces the node values (definition): all 5440 nodes of the
    default table, to rounding (1e-12 relative)."""
    g = table.grid
    idx = list(np.ndindex(g.shape))
    q = np.array(
        [[g.speed_rpm[i], g.load_nm[j], g.clearance[k], g.viscosity[m]] for i, j, k, m in idx]
    )
    h = table.query(q[:, 0], q[:, 1], q[:, 2], q[:, 3], np.full(len(q), 0.35e-6))["hmin"]
    np.testing.assert_allclose(h, [table.d["hmin"][t] for t in idx], rtol=1e-12)


def test_degradation_kernel_film_collapse_uses_the_envs_h_min(table):
    """The kernel's film-collapse clearance (:func:`envs.degradation._collapse_u` on the
    profile of :func:`envs.degradation.life_profile`) is where the env's h_min
    (:meth:`ResponseTable.query`) equals the threshold: both interpolate the same log
    h_min the same way, so to rounding (1e-9 relative in h_min); and the profile's nodes
    are the env's h_min there (1e-12)."""
    lt, (a0, a1, a2, a3), rax = table.life_table()
    n2 = a2.shape[0]
    lr, hm = np.empty(n2), np.empty(n2)
    rng = np.random.default_rng(2)
    for _ in range(20):
        s, l_, mu = rng.uniform(1500, 3000), rng.uniform(50, 110), rng.uniform(0.008, 0.015)
        D.life_profile(lt, a0, a1, a2, a3, rax, s, l_, mu, math.log(0.35e-6), lr, hm)
        at_nodes = table.query(
            np.full(n2, s), np.full(n2, l_), np.exp(a2), np.full(n2, mu), np.full(n2, 0.35e-6)
        )["hmin"]
        np.testing.assert_allclose(np.exp(hm), at_nodes, rtol=1e-12)
        c_star = math.exp(rng.uniform(math.log(150e-6), math.log(450e-6)))
        hcrit = float(table.query([s], [l_], [c_star], [mu], [0.35e-6])["hmin"][0])
        u = D._collapse_u(a2, hm, a2[0], a2[-1], hcrit)
        assert u <= math.log(c_star) + 1e-12
        h_u = float(table.query([s], [l_], [math.exp(u)], [mu], [0.35e-6])["hmin"][0])
        assert abs(h_u / hcrit - 1) < 1e-9, (h_u, hcrit)


def test_default_grid_hmin_within_3_percent_of_full_off_the_nodes(table):
    """The issue's bound: h_min within 3 % of the full fidelity's at 100 random off-node
    states (the env's box, drawn after the scheme was fixed; seed 2027) on the default
    grid, the full fidelity as ``BearingWearEnv(fidelity="full")`` computes it (the
    unit's roughness, rtol 3e-4; :func:`tests.envs._two_sample.full_sample`, cycle only).

    Why 3 %: film collapse is h_min at half the composite roughness; h_min falls about as
    1 / c with clearance (the table's log-log slope, -0.9 to -1.2), so 3 % in h_min moves
    the collapse clearance by about 3 %, a fraction of one 25 h step's clearance growth
    near the end of life. The error left has two parts: interpolation (against the full
    fidelity at the table's roughness: at most 2.1 % at 120 uniform random states, 3.1 %
    at the worst of 80 below 1625 rpm; ``experiments/surrogate_fidelity.py``) and the
    unit's roughness, which the table's
    h_min does not follow (it is simulated at the nominal 0.33 um; up to 2.8 % at thin
    films, measured). Measured: 2.1 % at most here; 2.8 % at most over the fast
    two-sample test's 120 states, 2.8 % and 2.1 % over two other sets of 100 (seeds 123
    and 777). Before the grid's nodes at 1562.5 rpm and 55 N m, one state here was 4.0 %
    low (1509 rpm, 54 N m)."""
    from tests.envs._two_sample import hmin_errors

    errs = hmin_errors(table, 100, 2027)
    assert max(errs) < 0.03, np.sort(errs)[-3:]
