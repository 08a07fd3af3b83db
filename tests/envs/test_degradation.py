"""v1 degradation: conformal scar geometry, exact within-step wear integration, failure
events, the stochastic wear coefficient and the honest RUL (issue 10's checks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from envs.bearing_wear import BearingWearEnv
from envs.degradation import EVENTS, scar_depth, scar_profile, scar_volume

COARSE = {"surrogate_grid": "coarse"}
R, L = 0.024, 0.020
#: v1's uniform growth and v2's run-in with abrasion: issue 10's checks hold for both.
GROWTHS = pytest.mark.parametrize("growth", ["uniform", "run-in"])


def test_scar_volume_limits():
    """Dufrane conformal scar: continuous at d = 2 c0, where the whole bore is worn and
    V = 2 pi R L c0 (uniform growth: mean depth c0); small scars follow the closed form
    V ~ (4/3) sqrt(2 / c0) R L d^1.5 (cos beta ~ 1 - beta^2/2); depth inverts volume."""
    c0 = 100e-6
    a = scar_volume(2 * c0 * (1 - 1e-9), c0, R, L)
    b = scar_volume(2 * c0, c0, R, L)
    assert a == pytest.approx(2 * math.pi * R * L * c0, rel=1e-6)
    assert b == pytest.approx(a, rel=1e-6)
    d = 1e-7
    small = 4.0 / 3.0 * math.sqrt(2.0 / c0) * R * L * d**1.5
    assert scar_volume(d, c0, R, L) == pytest.approx(small, rel=1e-3)  # O(d / c0) term
    for dd in (5e-6, 60e-6, 180e-6, 400e-6):
        assert scar_depth(scar_volume(dd, c0, R, L), c0, R, L) == pytest.approx(dd, rel=1e-9)


def test_scar_profile_holds_the_scar_volume():
    """The depth map of the conformal scar, max(0, d - c0 (1 - cos(psi - psi_c))), holds
    Dufrane's closed-form volume: mean depth x 2 pi R L = scar_volume(d). The periodic
    rectangle rule on 36,000 shell angles integrates this piecewise-smooth map (two kinks
    at +-beta) with a relative error of order (h / beta)^2, below 1e-6 for the scars here
    (beta >= 8 deg, h = 0.01 deg): tolerance 1e-5. Its deepest point is d, at the centre."""
    c0 = 100e-6
    n = 36000
    for d in (1e-6, 27e-6, 120e-6, 200e-6):
        prof = scar_profile(d, c0, n, centre_deg=333.0)
        area = 2 * math.pi * R * L
        assert prof.mean() * area == pytest.approx(scar_volume(d, c0, R, L), rel=1e-5)
        assert prof.max() == pytest.approx(d, rel=1e-12)
        assert abs(np.argmax(prof) * 360.0 / n - 333.0) < 1e-9
    with pytest.raises(ValueError, match="depth"):
        scar_profile(201e-6, c0)
    with pytest.raises(ValueError, match="n_shell"):
        scar_profile(1e-6, c0, n_shell=4)


def _held_life(env, seed, action, options):
    """Run a held set-point to failure; (rul predicted at the first step + its hours,
    realised failure hours, failure, failure_mode_next at the first step, infos)."""
    env.reset(seed=seed, options=options)
    a = np.asarray(action, dtype=np.float32)
    _, _, term, _, info = env.step(a)
    pred = info["rul_h"] + info["operating_hours"]
    mode = info["failure_mode_next"]
    infos = [info]
    for _ in range(20000):
        if term:
            break
        _, _, term, _, info = env.step(a)
        infos.append(info)
    return pred, info["operating_hours"], info["failure"], mode, infos


SETPOINTS = ([1.0, 1.0], [0.5, 0.5], [0.0, 0.0], [1.0, -0.5], [-0.5, 1.0])


@GROWTHS
@pytest.mark.parametrize("action", SETPOINTS)
def test_rul_equals_realised_failure_time(action, growth):
    """With the stochastic process off, the hours to failure predicted at the first step
    of a hold equal the realised ones within 2 % (issue 10; both integrate the same wear
    law, so the difference is the integrators': Gauss-Legendre G against the step walk),
    and the hold ends in the predicted failure mode. 10 units per set-point."""
    env = BearingWearEnv(**COARSE, physics={"hours_per_step": 50.0, "wear_growth": growth})
    n = 0
    for seed in range(10):
        pred, real, fail, mode, _ = _held_life(env, seed, action, {"stochastic": False})
        if not math.isfinite(pred):
            continue  # this unit never fails at this hold
        n += 1
        assert real == pytest.approx(pred, rel=0.02)
        assert fail == mode
    assert n >= 5


@GROWTHS
def test_step_halving_and_no_overshoot(growth):
    """Halving the step changes a held failure time by < 1 % (the integration is exact
    within a step); clearance never decreases; event_state is monotone and exactly 0 at
    failure; the failing step ends on the event's clearance, never beyond it."""
    lives = []
    for hps in (50.0, 25.0):
        env = BearingWearEnv(**COARSE, physics={"hours_per_step": hps, "wear_growth": growth})
        _, real, fail, _, infos = _held_life(env, 4, [0.5, 0.5], {"stochastic": False})
        lives.append(real)
        c = np.array([i["clearance_um"] for i in infos])
        es = np.array([i["event_state"] for i in infos])
        assert np.all(np.diff(c) >= 0)
        assert np.all(np.diff(es) <= 0)
        assert es[-1] == 0.0 and np.all(es[:-1] > 0)
        u = env.unwrapped._batch
        ce = u.c_events[0, EVENTS.index(fail)] * 1e6
        if fail != "film_collapse":
            assert c[-1] == pytest.approx(ce, rel=1e-9)
        assert infos[-1]["step_hours"] <= hps
    assert lives[1] == pytest.approx(lives[0], rel=0.01)


@GROWTHS
def test_stochastic_copies_bracket_the_prediction(growth):
    """200 copies of one unit (same unit options, different seeds of the process) fail at
    different times, and the RUL predicted at the first step under the expected wear
    coefficient lies between their 10th and 90th percentiles (issue 10)."""
    opts = {
        "clearance_um": 100.0,
        "viscosity_pas": 0.0115,
        "roughness_um": 0.35,
        "wear_multiplier": 1.0,
        "structure_seed": 7,
    }
    env = BearingWearEnv(**COARSE, physics={"hours_per_step": 50.0, "wear_growth": growth})
    preds, reals = [], []
    for seed in range(200):
        pred, real, _, _, _ = _held_life(env, seed, [0.5, 0.5], opts)
        preds.append(pred)
        reals.append(real)
    reals = np.array(reals)
    assert np.std(reals) > 0.01 * np.mean(reals)  # the copies diverge
    p10, p90 = np.percentile(reals, [10, 90])
    assert p10 <= preds[0] <= p90


def test_stepping_after_termination_raises():
    """A terminated episode cannot be stepped on (it would keep wearing past the limit)."""
    env = BearingWearEnv(**COARSE, physics={"hours_per_step": 2000.0})
    env.reset(seed=0)
    term = False
    for _ in range(200):
        _, _, term, _, _ = env.step(np.ones(2, dtype=np.float32))
        if term:
            break
    assert term
    with pytest.raises(RuntimeError, match="terminated"):
        env.step(np.ones(2, dtype=np.float32))


def test_reset_options_checked():
    """Bad reset options name the option and its range."""
    env = BearingWearEnv(**COARSE)
    for bad in (-5.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="operating_hours"):
            env.reset(seed=0, options={"operating_hours": bad})
    with pytest.raises(TypeError, match="stochastic"):
        env.reset(seed=0, options={"stochastic": "no"})
    with pytest.raises(ValueError, match="viscosity_pas"):
        env.reset(seed=0, options={"viscosity_pas": 0.004})


def test_a_hold_without_asperity_contact_does_not_wear():
    """Below the Greenwood-Tripp cut-off (film above 6 sigma all cycle: thick oil, smooth
    surfaces, gentle set-point) the mixed law's rate is 0: the clearance stays put (to the
    1e-9 of the interpolant's soft floor, RATE_EPS), the RUL is infinite and the hold ends
    in no event. (A regression: the step once jumped to the table's last clearance.)"""
    env = BearingWearEnv(**COARSE)
    opts = {"clearance_um": 90.0, "viscosity_pas": 0.015, "roughness_um": 0.25}
    _, info0 = env.reset(seed=0, options=opts)
    for _ in range(3):
        _, _, term, _, info = env.step(-np.ones(2, dtype=np.float32))
    assert info["wear_rate_mm3_h"] == 0.0
    assert not term
    assert info["clearance_um"] == pytest.approx(info0["clearance_um"], rel=1e-9)
    assert info["rul_h"] == math.inf and info["failure_mode_next"] is None


@GROWTHS
def test_cached_and_parallel_kernels_equal_the_plain_kernel(growth):
    """The per-unit profile cache (degradation_step_cached: the life profile and the
    node-interval life integrals kept while a unit's set-point is held) and the prange
    kernel (degradation_step_parallel) do the plain kernel's arithmetic on the same
    numbers, so every output and state is bit-identical to degradation_step (tolerance 0:
    the definition of an exact cache), through held steps, set-point changes, a unit
    replaced in its slot (the cache must be invalidated) and stochastic events."""
    from envs import degradation as D
    from envs.backend import sample_unit
    from envs.vector import BearingWearVectorEnv

    n = 12
    v = BearingWearVectorEnv(n, surrogate_grid="coarse", physics={"wear_growth": growth})
    v.reset(seed=5)
    b = v._batch
    a0, a1, a2, a3 = b._ax
    S_plain, S_par = b.S.copy(), b.S.copy()
    cache_par = D.new_cache(n, a2.shape[0])
    rng = np.random.default_rng(11)
    idx = np.arange(n)
    ones = np.ones((n, 2))
    speed = np.full(n, 2250.0)
    load = np.full(n, 80.0)
    for t in range(40):
        if t in (10, 25):  # new set-points for half the units
            speed[::2] = rng.uniform(1500.0, 3000.0, n // 2)
            load[::2] = rng.uniform(50.0, 110.0, n // 2)
        if t == 18:  # a new unit in slot 3 (its profile and life integrals differ)
            b.set_unit(3, sample_unit(np.random.default_rng(99)), 0.0, True)
            cache_par[3, D.C_KEY, 4] = 0.0
            S_plain[3] = S_par[3] = b.S[3]
        u = rng.random((n, 7))
        outs = []
        for kernel, S, extra in (
            (D.degradation_step, S_plain, ()),
            (D.degradation_step_cached, b.S, (b._cache,)),
            (D.degradation_step_parallel, S_par, (cache_par,)),
        ):
            out = np.empty((n, D.OUT_WIDTH))
            kernel(b._lt, a0, a1, a2, a3, b._rax, idx, speed, load, b.U, S, ones, u, b.cfg,
                   b.terminal, True, out, *extra)  # fmt: skip
            outs.append(out)
        for out in outs[1:]:
            assert np.array_equal(out, outs[0], equal_nan=True)
        assert np.array_equal(b.S, S_plain) and np.array_equal(S_par, S_plain)
    assert np.all(np.isfinite(b._cache[:, D.C_LR, : a2.shape[0]]))
    v.close()


@pytest.mark.parametrize("shell", ["bimetal", "trimetal"])
def test_unit_row_equals_unit_constants(shell):
    """:func:`envs.batch.unit_row` (the vector env's per-reset path) is one row of
    :func:`envs.batch.unit_constants` by definition: bit-identical (tolerance 0) for
    random units, both shells, with and without the service limit as a terminal event
    and with an accelerated wear coefficient."""
    from envs.backend import EnvPhysics
    from envs.batch import unit_constants, unit_row
    from envs.degradation import SHELLS

    rng = np.random.default_rng(11)
    layers = SHELLS[shell]
    for ph in (
        EnvPhysics(shell=shell),
        EnvPhysics(shell=shell, wear_acceleration=3.7,
                   terminal_events=("lining_wear_through", "film_collapse")),
    ):  # fmt: skip
        for _ in range(40):
            c0, mu, sig, mult = rng.uniform(60e-6, 140e-6), rng.uniform(0.008, 0.015), \
                rng.uniform(0.2e-6, 0.5e-6), rng.uniform(0.5, 2.0)  # fmt: skip
            stoch = bool(rng.integers(2))
            args = (ph, layers, R, L, 7e-3, 186.0, c0, mu, sig, mult, stoch)
            want = unit_constants(*args)[0]
            got = unit_row(*args)
            assert got.tobytes() == want.tobytes(), got - want
