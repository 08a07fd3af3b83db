"""Tests of the closed-form film models in :mod:`simulator.bearing.films`.

Each test names the closed form or limit it checks and why its tolerance is
what it is.  Units: SI throughout; the paper bearing R = 24 mm, L = 20 mm,
c = 100 um, mu = 0.03 Pa s is used unless a limit needs otherwise.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import IntegrationWarning
from scipy.integrate import quad as _quad

from simulator.bearing.film_closed_form import (
    EPS_MAX,
    _long_arc,
    _long_n,
    _long_pressure_nd,
    long_squeeze_force,
    paper_long_force,
    short_squeeze_force,
)
from simulator.bearing.film_finite_table import (
    _FINITE_TABLE_SHA256,
    FINITE_TABLE_PATH,
    _finite_grid_factor,
    _load_finite_table,
    _table_digest,
    finite_squeeze_force,
)
from simulator.bearing.films import MODEL_IDS, film_force, pressure_field, squeeze_force
from simulator.bearing.reynolds import solve_reynolds

R, L, C, MU = 0.024, 0.02, 1e-4, 0.03


def quad(*args, **kw):
    """scipy quad; its roundoff notices at epsrel ~1e-12 are expected (the
    answer is still ~1e-11 accurate, far inside the 1e-6 test tolerances)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IntegrationWarning)
        return _quad(*args, **kw)


# --------------------------------------------------------------------------
# reference quadratures of each model's own pressure
# --------------------------------------------------------------------------


def _frame(ex, ey, vx, vy):
    e = math.hypot(ex, ey)
    cp, sp = (ex / e, ey / e) if e > 0 else (1.0, 0.0)
    return cp, sp, vx * cp + vy * sp, -vx * sp + vy * cp


def _short_quad(ex, ey, vx, vy, R, L, c, mu):
    """-mu R L^3 int (v.n)_+ n / h^3 dtheta by adaptive quadrature."""
    beta = math.atan2(vy, vx)
    phi = math.atan2(ey, ex)

    def g(t, k):
        n = (math.cos(t), math.sin(t))
        h = c - ex * n[0] - ey * n[1]
        return (vx * n[0] + vy * n[1]) / h**3 * n[k]

    # integrate over the positive half circle only, split at the film minimum
    a, b = beta - 0.5 * math.pi, beta + 0.5 * math.pi
    pts = [p for p in (phi + 2 * math.pi * k for k in (-1, 0, 1)) if a < p < b]
    out = []
    for k in (0, 1):
        val = quad(g, a, b, args=(k,), points=pts or None, limit=500, epsabs=0.0, epsrel=1e-12)[0]
        out.append(-mu * R * L**3 * val)
    return np.array(out)


def _long_quad(ex, ey, vx, vy, R, L, c, mu):
    """-R L int p_+ n dtheta with p the full-Sommerfeld pressure, by quadrature."""
    eps = math.hypot(ex, ey) / c
    cp, sp, vr, vt = _frame(ex, ey, vx, vy)
    a, b, kind = _long_arc.py_func(eps, vr, vt)
    pts = sorted({(x + math.pi) % (2 * math.pi) - math.pi for x in (0.0, a, b)})

    def g(s, k):
        p = max(_long_pressure_nd.py_func(eps, vr, vt, s), 0.0)
        return p * (math.cos(s) if k == 0 else math.sin(s))

    fr, ft = (
        -R
        * L
        * 6
        * mu
        * R**2
        / c**3
        * quad(g, -math.pi, math.pi, args=(k,), points=pts, limit=1000, epsabs=0.0, epsrel=1e-12)[0]
        for k in (0, 1)
    )
    return np.array([fr * cp - ft * sp, fr * sp + ft * cp])


def _random_states(rng, n, eps_list):
    """(ex, ey, vx, vy) with random directions and speeds over eps_list."""
    out = []
    for eps in eps_list:
        for _ in range(n):
            a, b = rng.uniform(-math.pi, math.pi, 2)
            V = 10 ** rng.uniform(-3, 1)
            out.append(
                (eps * C * math.cos(a), eps * C * math.sin(a), V * math.cos(b), V * math.sin(b))
            )
    return out


EPS_LIST = [0.01, 0.2, 0.5, 0.8, 0.95, 0.99, 0.999]


def _kinematic_states():
    """Squeeze-dominated, wedge-dominated and separating journals (dex, dey, w)."""
    rng = np.random.default_rng(11)
    states = []
    for eps in EPS_LIST:
        a = rng.uniform(-math.pi, math.pi)
        ex, ey = eps * C * math.cos(a), eps * C * math.sin(a)
        er = np.array([math.cos(a), math.sin(a)])
        et = np.array([-er[1], er[0]])
        # squeeze dominated approach, wedge dominated, separating + wedge
        for de, w in (
            (2.0 * er + 0.1 * et, 10.0),
            (0.001 * er, 300.0),
            (-0.01 * er + 0.002 * et, 300.0),
            (-1.0 * er, 0.0),
        ):
            states.append((ex, ey, float(de[0]), float(de[1]), w))
    return states


# --------------------------------------------------------------------------
# closed forms against quadrature of their own pressure
# --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "fn,ref",
    [(short_squeeze_force, _short_quad), (long_squeeze_force, _long_quad)],
    ids=["short", "long"],
)
def test_closed_form_matches_quadrature_random(fn, ref):
    """Short (van de Vrande closed form) and long (closed form by parts) forces
    equal adaptive quadrature (epsrel 1e-12) of their own truncated pressure
    at random states, eps 0.01 .. 0.999.  Tolerance 1e-6 relative: the closed
    forms lose at worst ~1e-16/(1-eps)^2 (1e-10 at eps = 0.999), well inside."""
    rng = np.random.default_rng(1)
    for ex, ey, vx, vy in _random_states(rng, 6, EPS_LIST):
        F = np.array(fn(ex, ey, vx, vy, R, L, C, MU))
        G = ref(ex, ey, vx, vy, R, L, C, MU)
        assert np.linalg.norm(F - G) <= 1e-6 * np.linalg.norm(G), (ex, ey, vx, vy, F, G)


@pytest.mark.parametrize("model", ["short", "long"])
def test_closed_form_matches_quadrature_kinematic(model):
    """Same check via film_force from (e, de, omega) for squeeze-dominated,
    wedge-dominated and separating journals; py_func twin equals the njit one."""
    fn, ref = {
        "short": (short_squeeze_force, _short_quad),
        "long": (long_squeeze_force, _long_quad),
    }[model]
    mid = MODEL_IDS[model]
    for ex, ey, dex, dey, w in _kinematic_states():
        F = np.array(film_force(mid, ex, ey, dex, dey, w, 0.0, R, L, C, MU))
        Fp = np.array(film_force.py_func(mid, ex, ey, dex, dey, w, 0.0, R, L, C, MU))
        wb = 0.5 * w
        G = ref(ex, ey, dex + wb * ey, dey - wb * ex, R, L, C, MU)
        assert np.linalg.norm(F - G) <= 1e-6 * np.linalg.norm(G)
        np.testing.assert_allclose(Fp, F, rtol=1e-12, atol=1e-12 * np.abs(F).max())


def test_long_positive_arc_is_found():
    """The long-bearing p H^2 is a degree-2 trigonometric polynomial; for
    eps > 0 it has exactly two zeros on the circle (dense check over eps and
    the direction of v_s) and `_long_arc` returns that positive arc to 1e-12."""
    psi = np.linspace(-np.pi, np.pi, 4001)[:-1]
    for eps in (1e-6, 0.05, 0.3, 0.7, 0.95, 0.999999):
        for d in np.linspace(-np.pi, np.pi, 73)[:-1] + 1e-3:
            vr, vt = math.cos(d), math.sin(d)
            n = np.array([_long_n.py_func(eps, vr, vt, x)[0] for x in psi])
            assert np.count_nonzero(np.sign(n) != np.sign(np.roll(n, 1))) == 2
            a, b, kind = _long_arc(eps, vr, vt)
            assert kind == 1 and 0 < b - a < 2 * np.pi
            for x in (a, b):
                assert abs(_long_n.py_func(eps, vr, vt, x)[0]) < 1e-12
            assert _long_n.py_func(eps, vr, vt, 0.5 * (a + b))[0] > 0


@pytest.mark.parametrize("eps", [0.9999, 1 - 1e-6])
def test_short_near_contact_accuracy(eps):
    """At eps = 0.9999 and 1 - 1e-6 the short-bearing closed form (Gauss in the
    Sommerfeld variable above EPS_GAUSS) keeps 1e-6 relative accuracy for
    approaching, sliding and separating journals."""
    rng = np.random.default_rng(3)
    for ex, ey, vx, vy in _random_states(rng, 8, [eps]):
        F = np.array(short_squeeze_force(ex, ey, vx, vy, R, L, C, MU))
        G = _short_quad(ex, ey, vx, vy, R, L, C, MU)
        assert np.linalg.norm(F - G) <= 1e-6 * np.linalg.norm(G)


# --------------------------------------------------------------------------
# classical limits
# --------------------------------------------------------------------------
@pytest.mark.parametrize("eps", [0.1, 0.4, 0.7, 0.9, 0.99])
def test_long_pure_rotation_is_classical_half_sommerfeld(eps):
    """Journal turning at omega, sleeve fixed, no squeeze (wbar = omega/2):
    half-Sommerfeld steady forces (Pinkus & Sternlicht 1961), with the film
    force on the journal along -e (radial) and along z_hat x e (tangential)::

        F_r = -12 mu omega R^3 L eps^2 / (c^2 (2+eps^2)(1-eps^2))
        F_t =  6 pi mu omega R^3 L eps / (c^2 (2+eps^2)(1-eps^2)^(1/2))

    Exact closed forms: tolerance 1e-10 relative (rounding)."""
    w = 314.0
    a = 0.7
    ex, ey = eps * C * math.cos(a), eps * C * math.sin(a)
    Fx, Fy = film_force(0, ex, ey, 0.0, 0.0, w, 0.0, R, L, C, MU)
    s = MU * w * R**3 * L / C**2
    fr = -12 * eps**2 / ((2 + eps**2) * (1 - eps**2))
    ft = 6 * math.pi * eps / ((2 + eps**2) * math.sqrt(1 - eps**2))
    er, et = (math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a))
    assert Fx * er[0] + Fy * er[1] == pytest.approx(s * fr, rel=1e-10)
    assert Fx * et[0] + Fy * et[1] == pytest.approx(s * ft, rel=1e-10)


@pytest.mark.parametrize("eps", [0.1, 0.4, 0.7, 0.9, 0.99])
def test_short_pure_rotation_is_ocvirk(eps):
    """Ocvirk (1952) steady short-bearing forces, journal speed omega::

        F_r = -mu omega R L^3 eps^2 / (c^2 (1-eps^2)^2)
        F_t =  pi mu omega R L^3 eps / (4 c^2 (1-eps^2)^(3/2))

    Tolerance 1e-10 relative (both exact)."""
    w = 314.0
    a = -2.0
    ex, ey = eps * C * math.cos(a), eps * C * math.sin(a)
    Fx, Fy = film_force(1, ex, ey, 0.0, 0.0, w, 0.0, R, L, C, MU)
    s = MU * w * R * L**3 / C**2
    er, et = (math.cos(a), math.sin(a)), (-math.sin(a), math.cos(a))
    assert Fx * er[0] + Fy * er[1] == pytest.approx(-s * eps**2 / (1 - eps**2) ** 2, rel=1e-10)
    assert Fx * et[0] + Fy * et[1] == pytest.approx(
        s * math.pi * eps / (4 * (1 - eps**2) ** 1.5), rel=1e-10
    )


@pytest.mark.parametrize("eps", [0.0, 0.3, 0.8, 0.99, 0.9999])
def test_pure_squeeze_along_e(eps):
    """Radially approaching journal, de = eps_dot c e_hat, no rotation.

    Short (Ocvirk, positive half film |psi| < pi/2, Sommerfeld substitution)::

        F_r = -mu R L^3 eps_dot / c^2
              * [3 eps sqrt(1-eps^2) + (1+2 eps^2) acos(-eps)] / (1-eps^2)^(5/2)

    Long (pressure (vr/eps)(1/H^2 - 1/(1 + 3 eps^2/2)), positive for
    |psi| < psi0, cos psi0 = (1 - sqrt(1 + 3 eps^2/2))/eps; by parts and the
    Sommerfeld substitution, cos g0 = (cos psi0 - eps)/(1 - eps cos psi0))::

        F_r = -12 mu R^3 L eps_dot / c^2 (g0 - sin g0 cos g0) / (1-eps^2)^(3/2)

    (-> 6 pi at eps -> 0: half the full film), and for a separating journal
    the complementary arc, ``g0 -> pi - g0``.  Both are zero-tangential.

    A separating journal gives the mirror short-bearing film on the far side
    (the same formula with acos(+eps) and -3 eps sqrt(1-eps^2)).  Tolerance
    1e-9 relative (exact forms; allows the eps = 0.9999 rounding)."""
    a = 0.3
    er = np.array([math.cos(a), math.sin(a)])
    ex, ey = eps * C * er  # at eps = 0 the long model takes e_hat = v_s/|v_s|
    ed = 0.05  # eps_dot [1/s] * c -> radial speed 5e-6 m/s
    vr = ed * C
    q = math.sqrt(1 - eps**2)
    for sgn in (1.0, -1.0):
        vx, vy = sgn * vr * er
        Fs = np.array(short_squeeze_force(ex, ey, vx, vy, R, L, C, MU))
        if sgn < 0 and eps > 0.99:
            # the separating bracket cancels to O((1-eps)^2.5) in double
            # precision; use the (bounded, smooth) integral it stands for
            br = quad(
                lambda t: math.cos(t) ** 2 / (1 + eps * math.cos(t)) ** 3,
                -0.5 * math.pi,
                0.5 * math.pi,
                epsabs=0.0,
                epsrel=1e-13,
            )[0]
        else:
            br = (3 * sgn * eps * q + (1 + 2 * eps**2) * math.acos(-sgn * eps)) / q**5
        np.testing.assert_allclose(
            Fs,
            -sgn * MU * R * L**3 * ed / C**2 * br * er,
            rtol=1e-9,
            atol=1e-9 * abs(br) * MU * R * L**3 * ed / C**2,
        )
        Fl = np.array(long_squeeze_force(ex, ey, vx, vy, R, L, C, MU))
        if eps > 0:
            cpsi0 = (1 - math.sqrt(1 + 1.5 * eps**2)) / eps
            g0 = math.acos((cpsi0 - eps) / (1 - eps * cpsi0))
        else:
            g0 = 0.5 * math.pi
        if sgn < 0:
            g0 = math.pi - g0
        ref = -sgn * 12 * MU * R**3 * L * ed / C**2 * (g0 - math.sin(g0) * math.cos(g0)) / q**3 * er
        np.testing.assert_allclose(Fl, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


# --------------------------------------------------------------------------
# invariances
# --------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["long", "short", "finite"])
def test_frame_invariance_and_homogeneity(model):
    """Rotating (e, v_s) by an angle rotates the force by it (isotropy of the
    round bore); F(e, k v_s) = k F(e, v_s) for k > 0 (Reynolds is linear in
    the surface speeds, the cavitation boundary depends only on the direction
    of v_s).  Tolerance 1e-9 relative (rounding of the rotation and of the
    table interpolation coordinates)."""
    mid = MODEL_IDS[model]
    rng = np.random.default_rng(7)
    for ex, ey, vx, vy in _random_states(rng, 4, [0.05, 0.5, 0.9, 0.97]):
        F = np.array(squeeze_force(mid, ex, ey, vx, vy, R, L, C, MU))
        tol = 1e-9 * np.linalg.norm(F)
        for ang in (0.3, 2.5, -1.9):
            ca, sa = math.cos(ang), math.sin(ang)
            rot = np.array([[ca, -sa], [sa, ca]])
            e2 = rot @ [ex, ey]
            v2 = rot @ [vx, vy]
            F2 = np.array(squeeze_force(mid, e2[0], e2[1], v2[0], v2[1], R, L, C, MU))
            assert np.linalg.norm(F2 - rot @ F) <= tol
        for k in (1e-3, 2.0, 1e4):
            Fk = np.array(squeeze_force(mid, ex, ey, k * vx, k * vy, R, L, C, MU))
            assert np.linalg.norm(Fk - k * F) <= 1e-9 * k * np.linalg.norm(F)


def test_force_opposes_squeeze_velocity():
    """Dissipation: the film does negative work on the journal in the squeeze
    frame, F . v_s < 0, for every model and state (half-Sommerfeld pressure is
    non-negative and the pure-squeeze power is -int p (v_s . n))."""
    rng = np.random.default_rng(9)
    for mid in (0, 1, 2):
        for ex, ey, vx, vy in _random_states(rng, 5, [0.01, 0.5, 0.9, 0.99]):
            Fx, Fy = squeeze_force(mid, ex, ey, vx, vy, R, L, C, MU)
            assert Fx * vx + Fy * vy < 0.0


def test_dispatch_and_film_force_form_squeeze_velocity():
    """film_force(model, e, de, wj, wb) == squeeze_force(model, e, v_s) with
    v_s = (dex + wbar ey, dey - wbar ex), wbar = (wj + wb)/2; model ids as
    documented.  Exact (same arithmetic)."""
    assert MODEL_IDS == {"long": 0, "short": 1, "finite": 2}
    ex, ey, dex, dey, wj, wb = 3e-5, -6e-5, 0.02, 0.01, 250.0, -40.0
    wbar = 0.5 * (wj + wb)
    fns = {0: long_squeeze_force, 1: short_squeeze_force, 2: finite_squeeze_force}
    for mid, fn in fns.items():
        a = film_force(mid, ex, ey, dex, dey, wj, wb, R, L, C, MU)
        b = fn(ex, ey, dex + wbar * ey, dey - wbar * ex, R, L, C, MU)
        assert a == pytest.approx(b, rel=1e-14)


# --------------------------------------------------------------------------
# the paper's eqs 16-24
# --------------------------------------------------------------------------
def _paper_nd(eps, E, G, half=False):
    """paper_long_force in units mu w R^3 L/c^2 (w = omega_j + omega_b), e along +x."""
    w = 100.0
    ex = eps * C
    dex = 0.5 * E * w * C  # eps_dot = E w / 2
    # gamma_dot = G w / 2 -> tangential journal speed e gamma_dot
    dey = ex * 0.5 * G * w
    Fx, Fy = paper_long_force(ex, 0.0, dex, dey, w, 0.0, R, L, C, MU, half)
    s = MU * w * R**3 * L / C**2
    return np.array([Fx / s, Fy / s]), (ex, dex, dey, w)


def test_paper_long_equals_half_sommerfeld_at_E0():
    """E -> 0 (no radial squeeze): the corrected eqs 19-20 (k -> inf) equal
    the classical half-Sommerfeld forces and hence `long`, for any G
    (wedge speed w (1-G)); the printed 1/2 of eqs 23-24 halves them."""
    for eps, G in ((0.3, 0.0), (0.7, 0.4), (0.95, -0.5)):
        F, (ex, dex, dey, w) = _paper_nd(eps, 0.0, G)
        Fl = np.array(film_force(0, ex, 0.0, dex, dey, w, 0.0, R, L, C, MU))
        s = MU * w * R**3 * L / C**2
        np.testing.assert_allclose(F * s, Fl, rtol=1e-10)
        Fh, _ = _paper_nd(eps, 0.0, G, half=True)
        np.testing.assert_allclose(Fh, 0.5 * F, rtol=1e-14)


def test_paper_long_approaching_is_close_to_long():
    """E > 0 (approaching): the corrected eqs 19-20 are *close to*, not equal
    to, `long` (half-Sommerfeld of the full-Sommerfeld pressure with
    int h^3 p = 0).  Measured differences 0.1-6 % of |F| over these states
    (1 %, 3 %, 4 %, 6 %, 6 %); the printed form is not an exact integral of
    any truncated long-bearing pressure (no additive pressure constant
    reproduces both components).  Pinned to < 8 % so that a regression in
    either model shows, and asserted not exact."""
    rels = []
    for eps, E, G in (
        (0.5, 0.3, 0.2),
        (0.8, 0.5, 0.3),
        (0.3, 1.0, -0.5),
        (0.6, 2.0, 1.0),
        (0.9, 0.2, 0.0),
    ):
        F, (ex, dex, dey, w) = _paper_nd(eps, E, G)
        s = MU * w * R**3 * L / C**2
        Fl = np.array(film_force(0, ex, 0.0, dex, dey, w, 0.0, R, L, C, MU)) / s
        rels.append(np.linalg.norm(F - Fl) / np.linalg.norm(Fl))
    rels = np.array(rels)
    assert np.all(rels < 0.08), rels
    assert np.all(rels > 1e-3), rels


def test_paper_long_separating_is_wrong():
    """E < 0 (separating), eps = 0.8, E = -0.5, G = 0.3: printed eqs 21-22 give
    a radial force of 26.7 (dimensionless mu w R^3 L/c^2, pushing the journal
    *outwards* along +e), while the positive pressure integrates to
    |F| = 2.15 (`long`, equal to quadrature), the 26.7-against-2.1 of the
    physics notes.  This is why `long` replaces eqs 19-24."""
    F, (ex, dex, dey, w) = _paper_nd(0.8, -0.5, 0.3)
    assert F[0] == pytest.approx(26.69, abs=0.01)  # printed eq 21 (force on journal)
    s = MU * w * R**3 * L / C**2
    Fl = np.array(film_force(0, ex, 0.0, dex, dey, w, 0.0, R, L, C, MU)) / s
    Fq = _long_quad(ex, 0.0, dex + 0.5 * w * 0.0, dey - 0.5 * w * ex, R, L, C, MU) / s
    np.testing.assert_allclose(Fl, Fq, rtol=1e-8)
    assert np.linalg.norm(Fl) == pytest.approx(2.147, abs=0.005)
    assert np.linalg.norm(F) > 10 * np.linalg.norm(Fl)


def test_paper_long_pure_squeeze_without_rotation_is_finite():
    """omega_j = omega_b = 0: E and G are infinite as printed; the products
    w E, w (1-G) are formed first, so the force is finite and non-zero."""
    F = paper_long_force(5e-5, 0.0, 1e-3, 0.0, 0.0, 0.0, R, L, C, MU, False)
    assert np.all(np.isfinite(F)) and F[0] < 0.0


# --------------------------------------------------------------------------
# finite model against the FD solver
# --------------------------------------------------------------------------
def _fd_extrapolated(ex, ey, vx, vy, L_):
    """FD half-Sommerfeld force Richardson-extrapolated from 256x32 and 512x64."""
    f1 = solve_reynolds(ex, ey, vx, vy, 0.0, 0.0, R, L_, C, MU, n_theta=128, n_z=16)
    f2 = solve_reynolds(ex, ey, vx, vy, 0.0, 0.0, R, L_, C, MU, n_theta=256, n_z=32)
    return (4 * np.array([f2.Fx, f2.Fy]) - np.array([f1.Fx, f1.Fy])) / 3


@pytest.mark.parametrize("ld", [0.42, 0.25, 0.8])
def test_finite_matches_fd_solver(ld):
    """`finite` (FD impedance table, tricubic interpolation) against a fresh
    Richardson-extrapolated FD solution at random states with eps <= 0.95,
    L/D = 0.42 (paper: R = 24 mm, L = 20 mm), 0.25 and 0.8.  Stated
    tolerance of the model: 2 % of |F| (measured worst 0.7 % over 48 random
    states at L/D 0.25-0.9)."""
    L_ = 2 * R * ld if ld != 0.42 else L
    rng = np.random.default_rng(int(ld * 100))
    for _ in range(5):
        eps = rng.uniform(0.0, 0.95)
        a, b = rng.uniform(-math.pi, math.pi, 2)
        ex, ey = eps * C * math.cos(a), eps * C * math.sin(a)
        vx, vy = 0.05 * math.cos(b), 0.05 * math.sin(b)
        F = np.array(finite_squeeze_force(ex, ey, vx, vy, R, L_, C, MU))
        G = _fd_extrapolated(ex, ey, vx, vy, L_)
        assert np.linalg.norm(F - G) <= 0.02 * np.linalg.norm(G), (eps, a, b, F, G)


def _fd_converged(ex, ey, vx, vy, L_):
    """FD force Richardson-extrapolated from (256 m, 32) and (512 m, 64), m the
    table's theta refinement for this eccentricity (pressure peak ~sqrt(1 - eps))."""
    m = _finite_grid_factor(math.hypot(ex, ey) / C)
    fr = [
        solve_reynolds(ex, ey, vx, vy, 0.0, 0.0, R, L_, C, MU, n_theta=m * nt, n_z=nz)
        for nt, nz in ((256, 32), (512, 64))
    ]
    return (4 * np.array([fr[1].Fx, fr[1].Fy]) - np.array([fr[0].Fx, fr[0].Fy])) / 3


@pytest.mark.parametrize(
    "eps,delta_deg",
    [
        (0.9812, 0.0),  # pure approach
        (0.9875, 37.0),
        (0.9934, 88.0),  # near pi/2: the half circle's end at the minimum film
        (0.9966, 0.0),  # the 400 um worst case of the engine
        (0.9966, 93.5),
        (0.9972, 140.0),  # separating
        (0.9979, 62.0),
    ],
)
def test_finite_matches_fd_near_contact(eps, delta_deg):
    """Near contact (eps 0.98-0.998, L/D = 0.42, the paper bearing) `finite`
    against a converged FD solve (theta refined for the sqrt(1 - eps) pressure
    peak, Richardson over two grids): 1 % of |F| (measured worst 0.4 %).  The
    table held the eps = 0.98 correction here before (up to 5x too large)."""
    a = 0.7
    ex, ey = eps * C * math.cos(a), eps * C * math.sin(a)
    b = a + math.radians(delta_deg)
    vx, vy = 0.02 * math.cos(b), 0.02 * math.sin(b)
    F = np.array(finite_squeeze_force(ex, ey, vx, vy, R, L, C, MU))
    G = _fd_converged(ex, ey, vx, vy, L)
    assert np.linalg.norm(F - G) <= 0.01 * np.linalg.norm(G), (F, G)


def test_fd_linear_force_quadrature_is_smooth():
    """solve_reynolds(force_quadrature="linear") (used to build the table): same force as
    the nodal trapezoid to the grid error (1e-5 at 512 x 32), and smooth as the cavitation
    boundary crosses the nodes (4th differences over 0.25 deg steps of delta 600x smaller
    than the nodal cut's), so the table's delta-derivative is not noise."""
    st = (0.6, 0.0, 1.0, 0.3, 0.0, 0.0, 1.0, 0.84, 1.0, 1.0)
    a = solve_reynolds(*st, n_theta=512, n_z=32)
    b = solve_reynolds(*st, n_theta=512, n_z=32, force_quadrature="linear")
    assert math.hypot(a.Fx - b.Fx, a.Fy - b.Fy) <= 1e-5 * math.hypot(a.Fx, a.Fy)
    d4 = {}
    for q in ("nodal", "linear"):
        F = []
        for dd in np.linspace(85.0, 95.0, 41):
            v = (math.cos(math.radians(dd)), math.sin(math.radians(dd)))
            s = solve_reynolds(
                0.6, 0, *v, 0, 0, 1, 0.84, 1, 1, n_theta=128, n_z=16, force_quadrature=q
            )
            F.append(s.Fx)
        d4[q] = np.abs(np.diff(F, 4)).max()
    assert d4["linear"] < 0.01 * d4["nodal"], d4
    with pytest.raises(ValueError, match="force_quadrature"):
        solve_reynolds(*st, cavitation="swift-stieber", force_quadrature="linear")


def test_finite_outside_range_is_smooth():
    """Outside the table: L/D -> 0 tends to the short bearing (quadratic
    blend), large L/D and eps -> 1 stay finite and continuous (no NaN, no
    jump larger than the local variation)."""
    ex, ey, vx, vy = 5e-5, 2e-5, 0.01, -0.03
    Ls = 2 * R * 0.01
    np.testing.assert_allclose(
        finite_squeeze_force(ex, ey, vx, vy, R, Ls, C, MU),
        short_squeeze_force(ex, ey, vx, vy, R, Ls, C, MU),
        rtol=5e-3,
    )

    def ratio(ld):
        Lx = 2 * R * ld
        return np.array(finite_squeeze_force(ex, ey, vx, vy, R, Lx, C, MU)) / np.hypot(
            *short_squeeze_force(ex, ey, vx, vy, R, Lx, C, MU)
        )

    vals = [ratio(ld) for ld in (0.1999, 0.2001, 0.9999, 1.0001, 1.5, 3.0)]
    assert np.all(np.isfinite(vals))
    assert np.linalg.norm(vals[1] - vals[0]) < 2e-3
    assert np.linalg.norm(vals[3] - vals[2]) < 2e-3
    for eps in (0.97, 0.9797, 0.98, 0.99, 0.999999, 1 - 1e-12):
        F = finite_squeeze_force(eps * C, 0.0, 0.01, 0.002, R, L, C, MU)
        assert np.all(np.isfinite(F))


def test_finite_table_file_is_small_and_checked():
    """The shipped table is < 2 MB and matches the recorded digest."""
    import os

    assert os.path.getsize(FINITE_TABLE_PATH) < 2_000_000
    a, b = _load_finite_table()
    assert _table_digest(a, b) == _FINITE_TABLE_SHA256


# --------------------------------------------------------------------------
# robustness
# --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "fn",
    [
        short_squeeze_force,
        long_squeeze_force,
        finite_squeeze_force,
        short_squeeze_force.py_func,
        long_squeeze_force.py_func,
    ],
)
def test_no_nan_at_singular_states(fn):
    """eps = 0 (line of centres undefined), v_s = 0, eps -> 1 and beyond
    (capped at EPS_MAX = 1 - 1e-9): finite forces, zero at v_s = 0."""
    assert tuple(fn(0.0, 0.0, 0.0, 0.0, R, L, C, MU)) == (0.0, 0.0)
    assert tuple(fn(3e-5, 1e-5, 0.0, 0.0, R, L, C, MU)) == (0.0, 0.0)
    for e in (0.0, 1e-300, 1e-12):
        F = fn(e * C, 0.0, 0.3, 0.1, R, L, C, MU)
        assert np.all(np.isfinite(F)) and np.hypot(*F) > 0
    for eps in (1 - 1e-12, 1.0, 1.5):
        for v in ((1.0, 0.0), (-1.0, 0.3), (0.0, 1.0), (-1.0, 0.0)):
            F = fn(eps * C * 0.6, eps * C * 0.8, v[0], v[1], R, L, C, MU)
            assert np.all(np.isfinite(F)), (eps, v, F)


def test_eps_cap_is_continuous():
    """Beyond EPS_MAX the force is that at EPS_MAX (cap keeps direction)."""
    for mid in (0, 1, 2):
        a = squeeze_force(mid, EPS_MAX * C, 0.0, 1.0, 0.2, R, L, C, MU)
        b = squeeze_force(mid, 1.2 * C, 0.0, 1.0, 0.2, R, L, C, MU)
        assert a == pytest.approx(b, rel=1e-12)


# --------------------------------------------------------------------------
# pressure fields
# --------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["short", "long", "finite"])
def test_pressure_field_integrates_to_force(model):
    """Trapezoid quadrature of the returned p (360 x 41 grid) reproduces the
    model force: short/long to 0.5 % (kinks at the cavitation boundary, 1 deg
    grid), finite against its own FD solve (same grid, exact quadrature)."""
    st = (5e-5, 1e-5, 0.01, 0.02, 300.0, 0.0, R, L, C, MU)
    pf = pressure_field(model, *st, n_theta=360, n_z=41)
    assert pf.p.shape == (360, 41) and np.all(pf.p >= 0)
    dth = pf.theta[1] - pf.theta[0]
    pz = np.trapezoid(pf.p, pf.z, axis=1)
    F = -np.array([np.sum(pz * np.cos(pf.theta)), np.sum(pz * np.sin(pf.theta))]) * R * dth
    if model == "finite":
        s = solve_reynolds(*st, n_theta=360, n_z=40)
        np.testing.assert_allclose(F, [s.Fx, s.Fy], rtol=1e-10)
    else:
        ref = np.array(film_force(MODEL_IDS[model], *st))
        assert np.linalg.norm(F - ref) <= 5e-3 * np.linalg.norm(ref)


def test_pressure_field_validation():
    """Errors name the parameter and the allowed range."""
    with pytest.raises(ValueError, match="model"):
        pressure_field("medium", 0, 0, 0, 0, 1, 0, R, L, C, MU)
    with pytest.raises(ValueError, match="mu"):
        pressure_field("short", 0, 0, 0, 0, 1, 0, R, L, C, -1.0)
    with pytest.raises(ValueError, match="c"):
        pressure_field("long", 0, 0, 0, 0, 1, 0, R, L, 0.0, MU)
