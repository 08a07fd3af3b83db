"""``wear_growth="run-in"`` (``bigend/BearingWear-v2``): the worn profile's running-in on
the mixed-lubrication rate and the three-body abrasion (issue 10 items 1 and 6 together).

The law (``docs/physics.md``, "The v2 degradation process"), at a held set-point:
``dV/dt = m(t) [s r(c) exp(-((c - c0) / d_r)^2) + A a (n / 2250 rpm) (1 um / h_min(c))^beta
(40 HV / H)]``, with ``r`` the table's mixed-lubrication rate, ``s`` the v1 scale to the
lining's K and hardness, ``a`` = ``abrasion_um_per_kh`` and ``m`` the oil factor."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import envs
from envs.backend import EnvPhysics
from envs.bearing_wear import BearingWearEnv
from envs.bench import NOMINAL_UNIT
from envs.vector import BearingWearVectorEnv
from simulator._validation import ValidationError

COARSE = {"surrogate_grid": "coarse"}
RUN_IN = {"wear_growth": "run-in"}
#: m(t) = 1: no oil ageing, no contamination, so that a hold's life is one quadrature.
STEADY_OIL = {"oil_ageing": 0.0, "contamination_rate_per_kh": 0.0}
RESULTS = Path(__file__).resolve().parents[2] / "experiments" / "results" / "v2"


def _life_at_reset(physics, grid="coarse", unit=NOMINAL_UNIT):
    env = BearingWearEnv(surrogate_grid=grid, physics=physics)
    _, info = env.reset(seed=0, options={**unit, "stochastic": False})
    return info["rul_h"], info["failure_mode_next"], env


@pytest.mark.parametrize("depth_um", [2.0, 0.5])
def test_run_in_life_is_the_quadrature_of_the_documented_law(depth_um):
    """The nominal unit held at 2250 rpm / 80 N m under m = 1 lives
    ``integral_{c0}^{c_end} A dc / dV/dt`` of the law in the module docstring, here
    evaluated by adaptive quadrature (scipy ``quad``, split at the table's clearance nodes
    and the run-in's scale) on the table's own interpolants (``ResponseTable.query``: the
    rate at K = 7e-3, 186 HV and h_min), with the abrasion written from the option's
    definition rather than from the kernel's constants. The kernel's Gauss-Legendre life
    integral uses the same interpolants, so the two agree to quadrature error: quad's
    1e-10, hence a tolerance of 1e-9.
    ``c_end``: lining wear-through of the 250 um AlSn20Cu lining, past the conformal scar's
    d = 2 c0, i.e. a mean depth of 250 - 100 um."""
    from scipy.integrate import quad

    ph = {**RUN_IN, **STEADY_OIL, "run_in_depth_um": depth_um}
    life, mode, env = _life_at_reset(ph)
    assert mode == "lining_wear_through"
    table = env.unwrapped.table
    p = EnvPhysics(**ph)
    c0, mu, sig = 100e-6, 0.0115, 0.35e-6
    area = 2.0 * math.pi * 0.024 * 0.020
    hv = 40.0  # AlSn20Cu lining of the bimetal shell
    s = p.wear_coefficient / 7e-3 * 186.0 / hv

    def rate(c):
        q = table.query([2250.0], [80.0], [c], [mu], [sig])
        archard = s * float(q["wear_rate"][0]) * math.exp(-(((c - c0) / (depth_um * 1e-6)) ** 2))
        per_s = area * p.abrasion_um_per_kh * 1e-6 / 1000.0 / 3600.0  # at the reference
        films = (1e-6 / float(q["hmin"][0])) ** p.abrasion_size_exponent
        abr = per_s * films * (40.0 / hv)  # 2250 rpm: the reference speed
        return archard + abr

    c_end = c0 + 150e-6
    nodes = [c for c in (170e-6,) if c0 < c < c_end]
    runin = [c0 + k * depth_um * 1e-6 / 4 for k in range(1, 33)]
    pts = sorted(nodes + [c for c in runin if c < c_end])
    want, err = quad(lambda c: area / rate(c) / 3600.0, c0, c_end, points=pts, epsrel=1e-10,
                     limit=500)  # fmt: skip
    assert err < 1e-8 * want
    assert life == pytest.approx(want, rel=1e-9)


def test_mixed_lubrication_wear_alone_conforms_away():
    """With the abrasion off, the run-in factor exp(-(delta / d_r)^2) stops the
    mixed-lubrication wear (the FD profile runs: the scar conforms and the rate falls by
    decades): the RUL is infinite and 1000 steps (25,000 h) at the harshest hold wear
    less than 4 d_r. (Reaching 4 d_r = 8 um would take at least the integral of
    exp(s^2) over s in [0, 4], 1e6 d_r, over the uniform depth rate, which is below
    1 um/h on this table: more than 1e6 h.)"""
    life, mode, env = _life_at_reset({**RUN_IN, "abrasion_um_per_kh": 0.0})
    assert life == math.inf and mode is None
    a = np.ones(2, dtype=np.float32)
    for _ in range(1000):
        _, _, term, _, info = env.step(a)
        assert not term
    assert info["clearance_um"] - 100.0 < 4 * EnvPhysics().run_in_depth_um


def test_abrasion_sets_the_life_once_run_in():
    """With the run-in confined to 1 nm (d_r = 0.001 um), the life is that of the
    abrasion alone, which is linear in ``abrasion_um_per_kh``: doubling it halves the life.
    The mixed wear acts only in the first 8 d_r = 8 nm, which the abrasion alone crosses
    in under 8e-3 um / (5 um/kh x 0.68) = 2.4 h (0.68 = (h_min / 1 um)^-2.5 at the
    nominal unit's new h_min of about 1.17 um), so the halving holds to 2.4 / 3450 h,
    under 1e-3. Under uniform growth the options are ignored (bit-identical lives)."""
    base = {**RUN_IN, **STEADY_OIL, "run_in_depth_um": 0.001}
    l1, _, _ = _life_at_reset({**base, "abrasion_um_per_kh": 5.0})
    l2, _, _ = _life_at_reset({**base, "abrasion_um_per_kh": 10.0})
    assert l2 == pytest.approx(0.5 * l1, rel=1e-3)
    u1, _, _ = _life_at_reset({"abrasion_um_per_kh": 5.0})
    u2, _, _ = _life_at_reset({"abrasion_um_per_kh": 50.0, "run_in_depth_um": 9.0})
    assert u1 == u2


def test_thinner_films_abrade_faster():
    """More of the oil's particles are larger than a thinner film (N(>x) ~ x^-beta):
    at one speed, a heavier load (thinner film) shortens the abrasion-only life, and a
    larger beta shortens it further when h_min < h_ref = 1 um (the nominal unit's film at
    2250 rpm / 110 N m on this table)."""
    base = {**RUN_IN, **STEADY_OIL, "run_in_depth_um": 0.001}
    lives = {}
    for beta in (2.0, 3.0):
        env = BearingWearEnv(**COARSE, physics={**base, "abrasion_size_exponent": beta})
        for load in (50.0, 110.0):
            env.reset(seed=0, options={**NOMINAL_UNIT, "stochastic": False})
            _, _, _, _, info = env.step(np.array([0.0, 2 * (load - 50) / 60 - 1], np.float32))
            lives[beta, load] = info["rul_h"] + info["operating_hours"]
            if load == 110.0:
                assert info["hmin_um"] < 1.0
    assert lives[2.0, 110.0] < lives[2.0, 50.0]
    assert lives[3.0, 110.0] < lives[2.0, 110.0]


def test_v2_is_v1_with_the_run_in():
    """``bigend/BearingWear-v2``: registered with v1's time limit; its physics is run-in
    unless the caller names ``wear_growth`` (a mapping merges, an EnvPhysics is kept);
    the vector entry point gives the same physics."""
    spec = gym.spec(envs.ENV_ID_V2)
    assert spec.max_episode_steps == gym.spec(envs.ENV_ID).max_episode_steps == 1000
    e = gym.make(envs.ENV_ID_V2, **COARSE).unwrapped
    assert e.physics.wear_growth == "run-in"
    e = gym.make(envs.ENV_ID_V2, physics={"hours_per_step": 10.0}, **COARSE).unwrapped
    assert e.physics.wear_growth == "run-in" and e.physics.hours_per_step == 10.0
    e = gym.make(envs.ENV_ID_V2, physics={"wear_growth": "uniform"}, **COARSE).unwrapped
    assert e.physics.wear_growth == "uniform"
    e = gym.make(envs.ENV_ID_V2, physics=EnvPhysics(), **COARSE).unwrapped
    assert e.physics.wear_growth == "uniform"
    v = gym.make_vec(envs.ENV_ID_V2, num_envs=2, vectorization_mode="vector_entry_point",
                     **COARSE)  # fmt: skip
    assert isinstance(v.unwrapped, BearingWearVectorEnv)
    assert v.unwrapped.physics.wear_growth == "run-in"
    v.close()


@pytest.mark.parametrize("fidelity", ["surrogate", "full"])
def test_v2_checkers_pass_without_warnings(fidelity):
    """Gymnasium's and SB3's env checkers pass on v2, warnings as errors."""
    env = gym.make(envs.ENV_ID_V2, fidelity=fidelity, render_mode="rgb_array", **COARSE)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_v2_is_seeded_and_its_vector_env_matches_the_single_env():
    """The same seed gives the same v2 episode bit for bit; the vector env's sub-env 0
    equals the single env up to its first end (v2's 10,000 random steps are in
    ``tests/envs/test_bearing_wear.py``)."""
    acts = np.random.default_rng(3).uniform(-1, 1, (300, 2)).astype(np.float32)
    runs = []
    for _ in range(2):
        e = BearingWearEnv(**COARSE, physics=RUN_IN)
        o, _ = e.reset(seed=9)
        traj = [o]
        for a in acts:
            o, r, t, _, _ = e.step(a)
            traj.append(o)
            if t:
                break
        runs.append(np.array(traj))
    np.testing.assert_array_equal(runs[0], runs[1])
    # the vector env's fused kernel against the single env: observations, rewards and
    # the RUL bit for bit (the RUL is the life integral's most sensitive output)
    e = BearingWearEnv(**COARSE, physics=RUN_IN)
    e.reset(seed=9)
    v = BearingWearVectorEnv(2, physics=RUN_IN, **COARSE)
    vo, _ = v.reset(seed=9)
    np.testing.assert_array_equal(vo[0], runs[0][0])
    for k, a in enumerate(acts[: len(runs[0]) - 1]):
        vo, vr, vt, _, vi = v.step(np.stack([a, a]))
        o, r, t, _, info = e.step(a)
        np.testing.assert_array_equal(vo[0], runs[0][k + 1])
        assert vr[0] == r and vi["rul_h"][0] == info["rul_h"]
        assert vi["clearance_um"][0] == info["clearance_um"]
    v.close()


def test_run_in_options_are_checked_by_name():
    """Bad growth options name the option, the value and the allowed range."""
    for kw, bad in (("wear_growth", "profile"), ("run_in_depth_um", 0.0),
                    ("run_in_depth_um", math.nan), ("abrasion_um_per_kh", -1.0),
                    ("abrasion_size_exponent", 7.0)):  # fmt: skip
        with pytest.raises(ValidationError, match=kw):
            EnvPhysics(**{kw: bad})


def test_v2_nominal_life_is_the_cited_design_life():
    """Item 1 with item 6: on the shipped default table, v2's nominal unit at the moderate
    duty (2250 rpm / 80 N m, expected oil factor) lives within the cited 5,000-6,250 h of
    a passenger-car big end (docs/physics.md), where v1's Archard law with the profile
    carried lived more than 191,053 h; the committed calibration (run_in.json) is the
    current code's: the default abrasion is its calibrated value to two significant
    figures, and its nominal life is the env's (tolerance 0: the same computation)."""
    env = BearingWearEnv(physics=RUN_IN)
    _, info = env.reset(seed=0, options=NOMINAL_UNIT)
    life = info["rul_h"]
    assert 5000.0 <= life <= 6250.0
    r = json.loads((RESULTS / "run_in.json").read_text())
    assert r["nominal_life_h"] == life
    ph = EnvPhysics()
    assert ph.abrasion_um_per_kh == float(f"{r['abrasion_calibrated_um_per_kh']:.2g}")
    assert ph.run_in_depth_um == round(r["depth_scale_geomean_um"], 1)


def test_the_ae_channel_reads_the_asperity_part_not_the_abrasion():
    """The AE channel sees asperity contact (envs.sensors): under v2 it reads the
    mixed-lubrication part of the rate after the run-in, never the particles' abrasion. A
    new unit has no run-in yet (f = 1), so at reset v2's reading equals v1's for the same
    seed (the same unit and draws; tolerance 0), although v2's total rate is larger by the
    abrasion; once run in (past 8 d_r the factor is 0) the asperity part is 0 and the
    reading is the sensor's background, 10 log10(1 + 0) = 0 dB, plus its noise."""
    from envs.degradation import O_RATE, O_RATE_MIX

    obs = {}
    for ph in ({}, RUN_IN):
        env = BearingWearEnv(**COARSE, obs_mode="features+ae", physics=ph)
        o, _ = env.reset(seed=4, options={"stochastic": False})
        obs[ph.get("wear_growth", "uniform")] = o[-1]
    assert obs["run-in"] == obs["uniform"]
    env = BearingWearEnv(**COARSE, obs_mode="features+ae",
                         physics={**RUN_IN, "run_in_depth_um": 0.001})  # fmt: skip
    env.reset(seed=4, options={"stochastic": False})
    o, _, _, _, _ = env.step(np.zeros(2, dtype=np.float32))
    assert abs(o[-1]) < 5 * env.ae_sensor.noise_db  # background: 5 sigma of its noise
    b = env._batch  # the kernel's rates now, without stepping (dt = 0)
    out = b.advance(None, np.array([2250.0]), np.array([80.0]), dt=0.0, commit=False)[0]
    assert out[O_RATE_MIX] == 0.0 < out[O_RATE]


def test_the_calibration_script_reproduces_its_committed_fits(tmp_path):
    """``experiments/run_in.py``: the run-in depth scales it fits on the committed FD
    profile runs are the ones committed in ``run_in.json`` (the same least squares on the
    same file: tolerance 0), each fit's model hours track the FD run's (rms error of log
    hours below 0.5, a factor of 1.65: the FD runs' running-in is jagged from increment to
    increment), and the figure is written."""
    from experiments import run_in as R

    fd = Path(__file__).resolve().parents[2] / "experiments" / "results" / "v1"
    fits = R.fit_depth_scales(fd / "worn_profile.json")
    committed = json.loads((RESULTS / "run_in.json").read_text())
    for got, want in zip(fits, committed["depth_scale_fits"], strict=True):
        assert got["d_r_um"] == want["d_r_um"]
        assert got["rms_log_hours"] < 0.5
    R.figure(committed, tmp_path / "run_in.png")
    assert (tmp_path / "run_in.png").stat().st_size > 10_000
