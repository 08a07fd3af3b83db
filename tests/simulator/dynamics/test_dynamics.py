"""Coupled (stiff) and mobility dynamics of the engine-bearing model.

Each test names what it checks and why its tolerance; the operating points are the
seed paper's (Table III grid) unless said otherwise.
"""

import math

import numpy as np
import pytest

from simulator.bearing.contact import _asperity_d, asperity_force_gt
from simulator.bearing.film_jacobians import squeeze_force_jac, squeeze_force_jac_r
from simulator.bearing.films import squeeze_force
from simulator.dynamics.coupled import (
    _coupled_jac,
    _film_linearization,
    _journal_kin,
    _rhs_ctx,
    coupled_rhs,
    journal_film_array,
)
from simulator.dynamics.cycle import simulate
from simulator.dynamics.param_vector import parameter_vector
from simulator.dynamics.reference import reference_cycle, time_domain_functions
from simulator.dynamics.rodas import _rodas_matrix, _rodas_solve
from simulator.engine.combustion import calibrate_pressure
from simulator.engine.crank import tdc_cos_sin, theta_context_d
from simulator.layout import N_P
from simulator.params import OperatingPoint, default_preset, paper_preset


@pytest.fixture(scope="module")
def worst_short():
    """3000 rpm / 110 N m / 400 um (the paper's worst case), short film, coupled."""
    p = default_preset(options__force_model="short", bearing__clearance=400e-6)
    return simulate(OperatingPoint(3000, 110), p)


def test_coupled_matches_tight_radau_reference(worst_short):
    """RODAS3 (rtol 1e-6) against SciPy Radau at rtol 1e-8 on the same equations, from the
    same state, over the reported cycle: hmin within 1 % (the issue's accuracy target;
    measured 5e-6 relative)."""
    r = worst_short
    th0 = 4 * math.pi * r.params.solver.warmup_cycles
    ref = reference_cycle(r.op, r.params, th0, r.state_start, rtol=1e-8)
    assert r.hmin_um == pytest.approx(ref["hmin_um"], rel=0.01)
    assert abs(r.hmin_crank_deg - ref["hmin_crank_deg"]) < 2.0


def test_time_domain_jacobian_is_that_of_the_time_domain_rhs(worst_short):
    """The Jacobian handed to Radau for the benchmark's ``reference_compiled`` is the
    derivative of the right-hand side Radau integrates (``dY/dt`` with the crank angle as
    a state): against central differences of that right-hand side at states along the
    simulated cycle, every column. Tolerance as for the crank-angle Jacobian above
    (1e-6 of each row's largest scaled entry, short film): the mapping multiplies by
    theta_dot and adds f, both exact."""
    r = worst_short
    op = r.op
    _, p, table, P = _coupled_setup("short", 400e-6)
    rhs, jac = time_domain_functions(P, table)
    c = 400e-6
    sc = np.array([1.0, op.omega, c, c, c * op.omega, c * op.omega, 1.0])
    for k in range(3, 1441, 160):
        Y = np.array(
            [math.radians(r.crank_deg[k]) + 1e-3, r.crank_speed[k], r.ex[k], r.ey[k],
             r.dex[k], r.dey[k], 0.01]
        )  # fmt: skip
        J = jac(0.0, Y)
        Jfd = np.zeros((7, 7))
        for j in range(7):
            d = 1e-7 * max(abs(Y[j]), sc[j]) if j else 1e-7
            yp, ym = Y.copy(), Y.copy()
            yp[j] += d
            ym[j] -= d
            Jfd[:, j] = (rhs(0.0, yp) - rhs(0.0, ym)) / (2 * d)
        for i in range(7):
            ref = np.abs(Jfd[i] * sc).max()
            assert np.abs((J[i] - Jfd[i]) * sc).max() <= 1e-6 * ref + 1e-300


def test_radau_with_the_analytic_jacobian_solves_the_same_cycle(worst_short):
    """``reference_compiled``: Radau at rtol 1e-8 handed that Jacobian against Radau
    differencing the right-hand side, same equations and start. The Jacobian only steers
    the Newton iterations and the step sequence, not the equations: hmin agrees within
    1e-5 relative (1000 rtol: room for the global error of two step sequences, still
    1000x inside the 1 % accuracy target of the coupled solver)."""
    r = worst_short
    th0 = 4 * math.pi * r.params.solver.warmup_cycles
    fd = reference_cycle(r.op, r.params, th0, r.state_start, rtol=1e-8)
    an = reference_cycle(r.op, r.params, th0, r.state_start, rtol=1e-8, analytic_jacobian=True)
    assert an["hmin_um"] == pytest.approx(fd["hmin_um"], rel=1e-5)


def test_coupled_converges_with_tolerance(worst_short):
    """hmin changes by < 0.1 % from rtol 1e-6 to 1e-8 (integration error is not the result)."""
    tight = simulate(worst_short.op, worst_short.params.with_(solver__rtol=1e-8))
    assert worst_short.hmin_um == pytest.approx(tight.hmin_um, rel=1e-3)


@pytest.mark.parametrize("clearance", [100e-6, 400e-6])
def test_mobility_agrees_with_coupled(clearance):
    """Booker's massless journal vs the journal with mass: hmin within 2 % at normal and 4x
    clearance at 3000 rpm / 110 N m. The journal-in-clearance inertia (0.9 kg effective)
    adds impacts to the force but moves the film by only ~0.5 % here; 2 % leaves room for
    the mobility table's 2 deg resolution."""
    op = OperatingPoint(3000, 110)
    base = default_preset(options__force_model="short", bearing__clearance=clearance)
    rc = simulate(op, base)
    rm = simulate(op, base.with_(options__dynamics="mobility"))
    assert rm.hmin_um == pytest.approx(rc.hmin_um, rel=0.02)
    assert abs(rm.hmin_crank_deg - rc.hmin_crank_deg) < 5.0


@pytest.mark.parametrize("dyn", ["coupled", "mobility"])
@pytest.mark.parametrize("rpm,load", [(1500, 50), (3000, 110)])
def test_speed_and_torque_balance(dyn, rpm, load):
    """Calibrated fuelling plus the dynamometer: mean speed within 1 % of the set-point and
    mean brake torque within 2 % of the requested load (issue item 2)."""
    p = default_preset(
        options__force_model="short", options__dynamics=dyn, bearing__clearance=200e-6
    )
    r = simulate(OperatingPoint(rpm, load), p)
    assert r.mean_speed_rpm == pytest.approx(rpm, rel=0.01)
    assert r.mean_brake_torque == pytest.approx(load, rel=0.02)


def test_sliding_velocity_maxima_against_paper():
    """Seed Figs 7-8 (80 N m, 200 um): U_max 6.7012 m/s at 2000 rpm within 5 %. At 3000 rpm
    the paper's 10.5508 m/s lies 6 % above the held-speed kinematic bound
    R_b (w + w R/b) = 9.94 m/s at 3000 rpm (9.97 at 315 rad/s, physics notes): we assert
    the bound within 1 % instead and document the gap (docs/physics.md) rather than
    redefine U."""
    p = paper_preset(bearing__clearance=200e-6)
    r2 = simulate(OperatingPoint(2000, 80), p)
    r3 = simulate(OperatingPoint(3000, 80), p)
    assert r2.summary()["U_max_m_s"] == pytest.approx(6.7012, rel=0.05)
    w = 3000 * math.pi / 30
    bound = 0.024 * (w + w * 0.043 / 0.135)
    assert r3.summary()["U_max_m_s"] == pytest.approx(bound, rel=0.01)
    assert r3.summary()["U_max_m_s"] == pytest.approx(10.5508, rel=0.06)


def test_results_export_and_shapes(worst_short):
    """CycleResult covers 720 deg uniformly and exports with unit-suffixed columns."""
    r = worst_short
    assert r.crank_deg[0] == 0.0 and r.crank_deg[-1] == pytest.approx(720.0)
    df = r.to_dataframe()
    for col in ("crank_deg", "force_N", "hmin_um", "U_m_s", "V_m_s", "crank_speed_rpm"):
        assert col in df.columns
    psi, h = r.film_thickness(72)
    # film thickness around the shell: its minimum over the shell is hmin at every angle
    assert np.allclose(h.min(axis=1), r.hmin, rtol=0, atol=r.params.bearing.clearance * 2e-3)
    assert np.all(np.isfinite(df.to_numpy()))


def test_force_is_rigid_load_on_average(worst_short):
    """Over a periodic cycle the film transmits, on time average, the same force as the
    ideal joint would: the journal's mean momentum change is zero. Compared against the
    mobility (rigid-load) force mean within 2 % of the peak force."""
    r = worst_short
    rm = simulate(r.op, r.params.with_(options__dynamics="mobility"))
    tc = r.time_s
    tm = rm.time_s
    mean_c = np.trapezoid(r.fy, tc) / tc[-1]
    mean_m = np.trapezoid(rm.fy, tm) / tm[-1]
    assert abs(mean_c - mean_m) < 0.02 * rm.force.max()


@pytest.mark.parametrize(
    "rpm,load,c_um", [(1000, 0, 50), (3500, 130, 500), (1000, 130, 500), (3500, 0, 50)]
)
def test_corners_of_the_sweep_stay_finite(rpm, load, c_um):
    """No NaN at the corners of the issue's sweep (1000-3500 rpm, 0-130 N m, 50-500 um)."""
    for dyn in ("coupled", "mobility"):
        p = default_preset(
            options__force_model="short", options__dynamics=dyn, bearing__clearance=c_um * 1e-6
        )
        r = simulate(OperatingPoint(rpm, load), p)
        assert np.all(np.isfinite(r.to_dataframe().to_numpy()))
        assert 0.0 < r.hmin_um < c_um


@pytest.mark.slow
def test_full_sweep_stays_finite():
    """The issue's whole sweep on a 4 x 4 x 4 grid, every film model, both dynamics."""
    for fm in ("short", "long", "finite"):
        for dyn in ("coupled", "mobility"):
            for rpm in (1000, 1800, 2600, 3500):
                for load in (0, 40, 90, 130):
                    for c_um in (50, 150, 300, 500):
                        p = default_preset(
                            options__force_model=fm,
                            options__dynamics=dyn,
                            bearing__clearance=c_um * 1e-6,
                        )
                        r = simulate(OperatingPoint(rpm, load), p)
                        assert np.all(np.isfinite(r.to_dataframe().to_numpy()))


# ---------------------------------------------------------------------------
# Analytic Jacobians behind the compiled integrators (issue: speed without new physics)
# ---------------------------------------------------------------------------

_RB, _LB, _CB, _MU = 0.024, 0.02, 1e-4, 0.03


def _random_states(n, seed, eps_hi=0.98):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        eps, ph = rng.uniform(0.05, eps_hi), rng.uniform(-math.pi, math.pi)
        vx, vy = rng.normal(size=2) * 0.01
        yield eps * _CB * math.cos(ph), eps * _CB * math.sin(ph), vx, vy


@pytest.mark.parametrize("model", [0, 1, 2])
def test_film_velocity_jacobian(model):
    """squeeze_force_jac returns squeeze_force's force bit for bit, J v = F (degree-1
    homogeneity) to 1e-9, and J against central differences (step 1e-4 |v|) to 1e-4
    relative (short/finite: exact, the differences' error; long: one-sided difference
    inside, 1e-6 step)."""
    for ex, ey, vx, vy in _random_states(200, model):
        r = squeeze_force_jac(model, ex, ey, vx, vy, _RB, _LB, _CB, _MU)
        F = np.array(squeeze_force(model, ex, ey, vx, vy, _RB, _LB, _CB, _MU))
        assert np.array_equal(np.array(r[:2]), F)
        J = np.array(r[2:]).reshape(2, 2)
        np.testing.assert_allclose(J @ [vx, vy], F, rtol=1e-9, atol=1e-9 * np.abs(F).max())
        d = 1e-4 * math.hypot(vx, vy)
        Jfd = np.empty((2, 2))
        for j, (dx, dy) in enumerate(((d, 0.0), (0.0, d))):
            fp = squeeze_force(model, ex, ey, vx + dx, vy + dy, _RB, _LB, _CB, _MU)
            fm = squeeze_force(model, ex, ey, vx - dx, vy - dy, _RB, _LB, _CB, _MU)
            Jfd[:, j] = (np.array(fp) - np.array(fm)) / (2 * d)
        assert np.abs(J - Jfd).max() <= 2e-4 * np.abs(Jfd).max()


@pytest.mark.parametrize("model", [1, 2])
def test_film_radial_derivative(model):
    """squeeze_force_jac_r's dF/d|e| (moments' eps-derivative, table's u-derivative)
    against central differences (step 1e-5 of the film thickness): 1e-4 relative,
    eps <= 0.98 (beyond, the antiderivative's rounding makes the differences noisy)."""
    for ex, ey, vx, vy in _random_states(200, 10 + model):
        r = squeeze_force_jac_r(model, ex, ey, vx, vy, _RB, _LB, _CB, _MU)
        assert r[8]
        e = math.hypot(ex, ey)
        n = np.array([ex, ey]) / e
        d = 1e-5 * (_CB - e)
        fp = squeeze_force(model, *(np.array([ex, ey]) + d * n), vx, vy, _RB, _LB, _CB, _MU)
        fm = squeeze_force(model, *(np.array([ex, ey]) - d * n), vx, vy, _RB, _LB, _CB, _MU)
        D_fd = (np.array(fp) - np.array(fm)) / (2 * d)
        assert np.abs(np.array(r[6:8]) - D_fd).max() <= 1e-4 * np.abs(D_fd).max()


def test_asperity_derivative_matches_wear_module():
    """The integrator's asperity force with its radial derivative gives
    simulator.bearing.wear's force bit for bit, and the derivative agrees with central
    differences to 1e-6 at the median, 1e-3 at worst (the log-linear F_5/2 table has
    slope jumps at its nodes, which a difference straddles)."""
    p = default_preset(bearing__clearance=300e-6, surface__roughness=0.45e-6)
    P = parameter_vector(p, OperatingPoint(3000, 110))
    c, sig = P[10], 0.45e-6
    rng = np.random.default_rng(7)
    errs = []
    for _ in range(500):
        hm, ph = rng.uniform(-2.5, 6.2) * sig, rng.uniform(-math.pi, math.pi)
        e = c - hm
        ex, ey = e * math.cos(ph), e * math.sin(ph)
        a = asperity_force_gt(ex, ey, c, P[8], P[9], P[N_P:])
        b = _asperity_d(ex, ey, P)
        assert a == b[:2]
        d = 1e-5 * sig
        fp = math.hypot(
            *asperity_force_gt(
                (e + d) * math.cos(ph), (e + d) * math.sin(ph), c, P[8], P[9], P[N_P:]
            )
        )
        fm = math.hypot(
            *asperity_force_gt(
                (e - d) * math.cos(ph), (e - d) * math.sin(ph), c, P[8], P[9], P[N_P:]
            )
        )
        if fp > 0 and fm > 0:
            dfd = -(fp - fm) / (2 * d)
            errs.append(abs(b[2] - dfd) / abs(dfd))
    assert np.median(errs) < 1e-6 and max(errs) < 1e-3


def _coupled_setup(fm, c):
    op = OperatingPoint(3000, 110)
    p = default_preset(bearing__clearance=c, options__force_model=fm)
    pres = calibrate_pressure(op, p.engine, p.combustion, p.friction)
    table = np.ascontiguousarray(pres.p)
    return op, p, table, parameter_vector(p, op)


@pytest.mark.parametrize("fm,c", [("finite", 400e-6), ("short", 100e-6), ("long", 200e-6)])
def test_coupled_jacobian_and_solve(fm, c):
    """Along a simulated cycle: the compiled right-hand side (theta-only terms once per
    angle, angle addition for the other cylinders) equals the plain coupled_accel to
    1e-12; its analytic Jacobian (columns w, e, e_dot, z) and theta column agree with
    central differences of the plain right-hand side to 1e-6 (1e-4 for the long film,
    whose velocity Jacobian is itself a difference); the 3 x 3 reduced solve equals a
    dense solve of I/(gamma h) - J to 1e-12."""
    op, p, table, P = _coupled_setup(fm, c)
    r = simulate(op, p)
    cs = tdc_cos_sin(P)
    tol = 1e-4 if fm == "long" else 1e-6
    sc = np.array([op.omega, c, c, c * op.omega, c * op.omega, 1.0, 1.0])
    out, f1, f2 = np.empty(7), np.empty(7), np.empty(7)
    for k in range(3, 1441, 97):
        th = math.radians(r.crank_deg[k]) + 1e-3
        y = np.array([r.crank_speed[k], r.ex[k], r.ey[k], r.dex[k], r.dey[k], 0.01, 0.0])
        ctx, dctx = theta_context_d(th, P, table, cs)
        f0 = np.empty(7)
        _rhs_ctx(ctx, y, P, f0)
        coupled_rhs(th, y, P, table, out)
        np.testing.assert_allclose(f0, out, rtol=1e-12, atol=1e-12 * np.abs(out).max())
        xb, vxb, vsx, vsy = _journal_kin(ctx, y, P)
        lin = np.zeros(14)
        _film_linearization(y, vsx, vsy, P, lin)
        Jm, fth = np.zeros((7, 7)), np.zeros(7)
        _coupled_jac(ctx, dctx, y, P, lin, f0, Jm, fth)
        Jfd = np.zeros((7, 7))
        for j in range(6):
            d = 1e-7 * max(abs(y[j]), sc[j])
            yp, ym = y.copy(), y.copy()
            yp[j] += d
            ym[j] -= d
            coupled_rhs(th, yp, P, table, f1)
            coupled_rhs(th, ym, P, table, f2)
            Jfd[:, j] = (f1 - f2) / (2 * d)
        for i in (0, 3, 4):
            ref = np.abs(Jfd[i] * sc).max()
            assert np.abs((Jm[i] - Jfd[i]) * sc).max() <= tol * ref
        np.testing.assert_allclose(Jm[[1, 2, 5, 6]], Jfd[[1, 2, 5, 6]], rtol=1e-6, atol=1e-9)
        coupled_rhs(th + 1e-7, y, P, table, f1)
        coupled_rhs(th - 1e-7, y, P, table, f2)
        ft = (f1 - f2) / 2e-7
        assert np.abs(fth - ft)[[0, 3, 4]].max() <= 10 * tol * np.abs(ft)[[0, 3, 4]].max()
        hs = 1e-3
        S, piv, rr = np.empty((3, 3)), np.empty(3, dtype=np.int64), np.empty(3)
        assert _rodas_matrix(Jm, 0.5 * hs, S, piv)
        b = np.random.default_rng(k).normal(size=7)
        x = b.copy()
        _rodas_solve(Jm, 0.5 * hs, S, piv, x, rr)
        xd = np.linalg.solve(np.eye(7) / (0.5 * hs) - Jm, b)
        np.testing.assert_allclose(x, xd, rtol=1e-12, atol=1e-12 * np.abs(xd).max())


def test_coupled_forces_are_the_film_at_the_samples(worst_short):
    """The force the coupled integrator reports at each sample (from the evaluation its
    next step makes there) is journal_film of the sample state, bit for bit."""
    r = worst_short
    P = parameter_vector(r.params, r.op)
    fx, fy = np.empty(r.ex.size), np.empty(r.ex.size)
    journal_film_array(r.ex, r.ey, r.dex, r.dey, -r.crank_speed, -r.rod_speed, P, fx, fy)
    assert np.array_equal(fx, r.fx) and np.array_equal(fy, r.fy)


def test_mobility_orbit_converges_with_table_resolution():
    """The mobility Newton (exact film Jacobian, extrapolated starting guess) converges
    the orbit to the RK4 table's resolution: the 2 deg (default) and 1 deg tables agree
    to 0.2 %, and the squeeze velocities are finite everywhere."""
    op = OperatingPoint(3000, 110)
    p = default_preset(options__dynamics="mobility", bearing__clearance=100e-6)
    a = simulate(op, p)
    b = simulate(op, p.with_(solver__mobility_points=720))
    assert a.hmin_um == pytest.approx(b.hmin_um, rel=2e-3)
    assert np.all(np.isfinite(a.dex)) and np.all(np.isfinite(a.dey))


def test_reported_minimum_film_is_that_of_the_reported_cycle():
    """Regression (review finding): the step-resolved minimum film must come from the
    reported, periodic cycle, not from the warm-up's start-up transient. Paper preset,
    3000 rpm / 80 N m / 100 um: against Radau on the same cycle within 1 % (the warm-up
    transient reached 7.8 um where the periodic cycle's minimum is 8.5 um)."""
    p = paper_preset()
    r = simulate(OperatingPoint(3000, 80), p)
    th0 = 4 * math.pi * p.solver.warmup_cycles
    ref = reference_cycle(r.op, p, th0, r.state_start, rtol=1e-8)
    assert r.hmin_um == pytest.approx(ref["hmin_um"], rel=0.01)


def test_mobility_near_contact_with_the_finite_film():
    """Regression: with the finite film at 4x clearance the journal runs at eps ~0.999;
    a fixed 2-deg RK4 step overshot into the sleeve (h_min 4e-7 um). The locally refined
    step keeps mobility within 2 % of the coupled model (0.378 against 0.374 um)."""
    op = OperatingPoint(3000, 110)
    base = default_preset(bearing__clearance=400e-6)
    rc = simulate(op, base)
    rm = simulate(op, base.with_(options__dynamics="mobility"))
    assert rm.hmin_um == pytest.approx(rc.hmin_um, rel=0.02)


def test_dense_output_matches_stepping_to_every_output():
    """Dense output (steps by error control only, outputs interpolated: state by cubic
    Hermite, force through its step-end values) against stepping to each 0.5 deg output,
    at rtol 1e-6 and 3000 rpm / 110 N m / 400 um (the journal near the sleeve, an impact
    after TDC): the interpolation error must sit far below the integration tolerance.
    Force within 1e-4 of its peak, h_min and the mixed wear rate within 1e-4 (measured
    8.5e-6, 8e-6, 4e-7)."""
    from simulator.bearing.wear import mixed_wear_rate

    op = OperatingPoint(3000, 110)
    step = simulate(op, default_preset(bearing__clearance=400e-6))
    dense = simulate(op, default_preset(bearing__clearance=400e-6, solver__dense_output=True))
    assert np.max(np.abs(dense.force - step.force)) < 1e-4 * step.force.max()
    assert dense.hmin_um == pytest.approx(step.hmin_um, rel=1e-4)
    assert mixed_wear_rate(dense) == pytest.approx(mixed_wear_rate(step), rel=1e-4)
    with pytest.raises(ValueError, match="dense_output"):
        default_preset(solver__dense_output="yes")


def test_warm_start_with_a_lead_settles_before_the_cycle():
    """simulate(lead_deg=180) from the state 180 deg before the end of a cycle at another
    set-point (1500 rpm / 50 N m -> 3000 rpm / 110 N m, 470 um: the largest step the env
    can take) against a cold start with 3 warm-up cycles at rtol 1e-6: the settling after
    the set-point change (about 60 deg) is over before the reported cycle. Settings of the
    environment's full fidelity (rtol 3e-4, dense output). Wear rate within 3 % and h_min
    within 0.5 % (measured +1.3 %, -0.1 %), speed and brake torque at their set-points
    (1 % and 2 %, item 2 of the core issue); bad leads are refused."""
    from simulator.bearing.wear import mixed_wear_rate

    base = default_preset(bearing__clearance=470e-6)
    ref = simulate(OperatingPoint(3000, 110), base.with_(solver__warmup_cycles=3))
    env = base.with_(solver__rtol=3e-4, solver__dense_output=True)
    prev = simulate(OperatingPoint(1500, 50), env)
    r = simulate(
        OperatingPoint(3000, 110),
        env.with_(solver__warmup_cycles=0),
        initial_state=prev.state_at(540.0),
        lead_deg=180.0,
    )
    assert mixed_wear_rate(r) == pytest.approx(mixed_wear_rate(ref), rel=0.03)
    assert r.hmin_um == pytest.approx(ref.hmin_um, rel=5e-3)
    assert r.mean_speed_rpm == pytest.approx(3000, rel=0.01)
    assert r.mean_brake_torque == pytest.approx(110, rel=0.02)
    for bad in (-2.0, 720.0, 181.0):
        with pytest.raises(ValueError, match="lead_deg"):
            simulate(OperatingPoint(3000, 110), env, lead_deg=bad)
    with pytest.raises(ValueError, match="not an output sample"):
        r.state_at(540.1)
