"""The ProgPy model of the v1 bearing against the env it models (issue 14).

* ProgPy's own ``simulate_to_threshold`` at a held set-point ends at the env's
  ``info["rul_h"]`` failure time (the issue's check: within 2 %) and in the same failure mode;
* ``event_state`` is the env's health index (the smallest clearance-event state) and
  ``threshold_met`` turns true exactly at the env's failure;
* a ProgPy ``ParticleFilter`` on the unit's features tracks its true clearance;
* ``MonteCarlo`` from the filter's particles gives the particles' hold RUL distribution;
* without ProgPy the import names the optional extra.
"""

import sys

import numpy as np
import pytest

pytest.importorskip("progpy")

from tests.agents.conftest import NOMINAL_UNIT  # noqa: E402

ENV_ID = "bigend/BearingWear-v1"
#: Held set-points (normalised actions) spanning the box: lives from ~560 h to ~4800 h for
#: the nominal unit (coarse table).
ACTIONS = ((0.0, 0.0), (1.0, 1.0), (0.5, -0.5))


@pytest.fixture(scope="module")
def v1_env(agents_cache_dir):
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make(ENV_ID, surrogate_grid="coarse")
    yield env
    env.close()


def _held(env, action, stochastic=False, seed=0, unit=NOMINAL_UNIT):
    env.reset(seed=seed, options={"stochastic": stochastic, **unit})
    a = np.asarray(action, dtype=np.float32)
    speed, load = env.unwrapped._setpoint(a)
    return a, speed, load


@pytest.fixture(scope="module", params=["bigend/BearingWear-v1", "bigend/BearingWear-v2"])
def v1_or_v2_env(agents_cache_dir, request):
    import gymnasium as gym

    import envs  # noqa: F401

    env = gym.make(request.param, surrogate_grid="coarse")
    yield env
    env.close()


@pytest.mark.parametrize("action", ACTIONS)
def test_simulate_to_threshold_fails_at_the_env_rul(v1_or_v2_env, action):
    """The env's ``rul_h`` after the first step is the hours to the hold's first event
    (envs.degradation, step 5); the model's next_state is the same exact integration, so
    ProgPy's simulation to threshold must end there. Tolerance: the issue's 2 % with
    ``event_dt`` (which steps to the event); with the env's own fixed 25 h step ProgPy
    detects the event at the end of the step containing it, so within one step (25 h),
    while the ``hours`` state holds the exact crossing time (envs.degradation's no-overshoot
    rule, to 1e-9 relative: the root finders' tolerances are 1e-13). On v1 and on v2 (the
    run-in and abrasion: the model takes the env's physics)."""
    from agents.prognostics.progpy_model import BearingWearModel, event_dt

    a, speed, load = _held(v1_or_v2_env, action)
    _, _, _, _, info = v1_or_v2_env.step(a)
    t_fail_env = info["operating_hours"] + info["rul_h"]
    m = BearingWearModel.from_env(v1_or_v2_env)
    u = m.InputContainer({"speed_rpm": speed, "load_nm": load})
    x = m.initialize(u)
    t0 = info["operating_hours"]
    res = m.simulate_to_threshold(
        lambda t, x=None: u, x=x, t0=t0, dt=event_dt(m, u, 1e4), events=["failure"]
    )
    assert res.times[-1] == pytest.approx(t_fail_env, rel=0.02)
    fixed = m.simulate_to_threshold(lambda t, x=None: u, x=x, t0=t0, dt=25.0, events=["failure"])
    assert t_fail_env <= fixed.times[-1] < t_fail_env + 25.0 + 1e-9
    assert fixed.states[-1]["hours"] == pytest.approx(t_fail_env, rel=1e-9)
    met = m.threshold_met(res.states[-1])
    assert met[info["failure_mode_next"]] and met["failure"]
    # and the env, run to its failure, ends at the same time in the same mode
    term = False
    while not term:
        _, _, term, _, info = v1_or_v2_env.step(a)
    assert info["operating_hours"] == pytest.approx(t_fail_env, rel=1e-9)
    assert met[info["failure"]]


def test_event_state_is_the_env_health_index_and_thresholds_hold_until_failure(v1_env):
    """Along a deterministic held run, the smallest clearance-event state of the model at
    the env's true state equals the env's ``event_state`` (both ``1 - (c - c0) / (c_e -
    c0)`` towards the nearest clearance event; the env's is never-rising, equal for a
    growing clearance) to rounding; ``threshold_met["failure"]`` is false before the
    failure step and true at it; the model's ``rul_hold`` is the env's ``rul_h``."""
    from agents.prognostics.progpy_model import BearingWearModel

    a, speed, load = _held(v1_env, (1.0, 0.5))
    m = BearingWearModel.from_env(v1_env)
    clear = [e for e in m.events if e not in ("film_collapse", "failure")]
    term = False
    n = 0
    while not term:
        _, _, term, _, info = v1_env.step(a)
        n += 1
        x = m.StateContainer(
            {
                **{k: m.parameters["x0"][k] for k in m.states},
                "clearance": info["clearance_um"] * 1e-6,
                "contamination": info["contamination"],
                "hours": info["operating_hours"],
                "speed_rpm": speed,
                "load_nm": load,
            }
        )
        es = m.event_state(x)
        assert min(es[e] for e in clear) == pytest.approx(info["event_state"], abs=1e-9)
        assert bool(m.threshold_met(x)["failure"]) == bool(term)
        if not term:
            assert float(m.rul_hold(x)[0][0]) == pytest.approx(info["rul_h"], rel=1e-9)
    assert n > 3


def _run_unit(env, action, seed):
    from simulator.vibration.features import FEATURE_NAMES

    obs, info = env.reset(seed=seed)
    a = np.asarray(action, dtype=np.float32)
    rows, step = [], 0
    while True:
        rec = dict(zip(FEATURE_NAMES, obs.astype(np.float64), strict=True))
        rec.update(
            unit=0,
            step=step,
            operating_hours=info["operating_hours"],
            speed_rpm=info["speed_rpm"],
            load_nm=info["load_nm"],
            clearance_um=info["clearance_um"],
        )
        rows.append(rec)
        if info["failure"]:
            return rows, list(FEATURE_NAMES)
        obs, _, term, trunc, info = env.step(a)
        step += 1
        assert not trunc


def test_particle_filter_tracks_the_true_clearance(v1_env):
    """A stochastic surrogate unit held at 3000 rpm / 110 N m (where the features respond
    most to the clearance) is tracked from its features alone (its parameters unknown: the
    prior is the env's unit distribution). Baseline: the open-loop model of the prior's
    centre (c0 = 100 um, wear multiplier 1, the geometric mean of log-U(0.5, 2), no
    contamination), i.e. what the physics predicts without the measurements. Over the second
    half of the life, where the wear is visible in the features, the filter's mean absolute
    clearance error must be below the open-loop one (the measurements must add
    information). The errors are printed (``-s``) and shown in the results' figure."""
    import pandas as pd

    from agents.prognostics.progpy_baseline import ProgPyConfig, _model, track_unit

    rows, cols = _run_unit(v1_env, (0.0, 0.0), seed=5)
    g = pd.DataFrame(rows)
    cfg = ProgPyConfig(num_particles=200, max_rul_h=5000.0)
    rng = np.random.default_rng(1)
    e = v1_env.unwrapped
    model = _model(e.table, e.physics, cfg, rng)
    pf, _ = track_unit(g, model, cfg, rng, cols)
    # open loop from the prior's centre along the same set-points and hours
    x = model.initialize(
        model.InputContainer({"speed_rpm": g["speed_rpm"].iloc[0], "load_nm": g["load_nm"].iloc[0]})
    )
    ol = [x["clearance"] * 1e6]
    t = g["operating_hours"].to_numpy()
    for i in range(1, len(g)):
        u = model.InputContainer(
            {"speed_rpm": g["speed_rpm"].iloc[i], "load_nm": g["load_nm"].iloc[i]}
        )
        x = model.next_state(x, u, t[i] - t[i - 1])
        ol.append(float(x["clearance"]) * 1e6)
    late = (pf["operating_hours"] >= 0.5 * t[-1]).to_numpy()
    err = (pf["clearance_est_um"] - g["clearance_um"]).to_numpy()[late]
    err_ol = (np.asarray(ol) - g["clearance_um"].to_numpy())[late]
    print(
        f"late half: filter mean |e| {np.abs(err).mean():.1f} um (max {np.abs(err).max():.1f}), "
        f"open loop {np.abs(err_ol).mean():.1f} um"
    )
    assert late.sum() >= 5
    assert np.abs(err).mean() < np.abs(err_ol).mean()


def test_monte_carlo_gives_the_particles_rul_distribution(v1_env):
    """ProgPy's ``MonteCarlo`` from the filter's particles, with the held set-point as its
    future loading and no process noise, simulates each particle to its first event: the
    sample times of event minus now are each particle's ``rul_hold`` (same definition;
    ``event_dt`` lands on the event to 1e-9 relative)."""
    from progpy.state_estimators import ParticleFilter

    from agents.prognostics.progpy_baseline import ProgPyConfig, monte_carlo_rul
    from agents.prognostics.progpy_model import BearingWearModel, systematic_resample
    from simulator.vibration.features import FEATURE_NAMES

    a, speed, load = _held(v1_env, (1.0, 1.0), stochastic=True, seed=3)
    e = v1_env.unwrapped
    m = BearingWearModel(e.table, e.physics, contamination_noise=True, clearance_jitter=0.01)
    u = m.InputContainer({"speed_rpm": speed, "load_nm": load})
    rng = np.random.default_rng(0)
    filt = ParticleFilter(
        m, m.prior_samples(40, rng, u=u), t0=-1e-6, resample_fcn=systematic_resample(rng),
        measurement_noise=dict(m.parameters["measurement_noise"]),
    )  # fmt: skip
    t = 0.0
    for _ in range(4):
        obs, _, _, _, info = v1_env.step(a)
        t = info["operating_hours"]
        z = {o: float(obs[FEATURE_NAMES.index(o)]) for o in m.outputs}
        filt.estimate(t, u, z)
    cfg = ProgPyConfig(max_rul_h=1e5)
    mc = monte_carlo_rul(m, filt, u, t, cfg)
    hold, _ = m.rul_hold(filt.particles, u)
    np.testing.assert_allclose(np.sort(mc["rul_samples_h"]), np.sort(hold), rtol=1e-6)
    assert m.parameters["contamination_noise"] is True  # restored after the prediction


def test_filter_is_reproducible_under_a_seed(v1_env):
    """Randomness only through the seeded Generators (prior, process noise, resampling):
    two runs of one seed give bit-identical estimates."""
    import pandas as pd

    from agents.prognostics.progpy_baseline import ProgPyConfig, progpy_predict

    rows, cols = _run_unit(v1_env, (1.0, 1.0), seed=8)
    g = pd.DataFrame(rows)
    e = v1_env.unwrapped
    cfg = ProgPyConfig(num_particles=50, seed=4)
    a, _ = progpy_predict(g, cols, e.table, e.physics, [0], cfg, progress=False)
    b, _ = progpy_predict(g, cols, e.table, e.physics, [0], cfg, progress=False)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_bad_outputs_and_missing_progpy_raise_clear_errors(v1_env, monkeypatch):
    """An output that is not a feature is refused naming it; without ProgPy the import of
    the adapter names the optional extra."""
    from agents.prognostics.progpy_model import BearingWearModel

    e = v1_env.unwrapped
    with pytest.raises(ValueError, match="'nope' is not a feature"):
        BearingWearModel(e.table, e.physics, outputs=["nope"])
    monkeypatch.setitem(sys.modules, "progpy", None)
    monkeypatch.delitem(sys.modules, "agents.prognostics.progpy_model")
    with pytest.raises(ImportError, match=r"bigend-gym\[progpy\]"):
        import agents.prognostics.progpy_model  # noqa: F401
