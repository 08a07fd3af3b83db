"""Tests of simulator.vibration.monitoring: simulated cycle -> vibration inputs -> features.

The trend checks run the real engine simulator (default preset, coupled dynamics) and
the calibrated default maskers. All randomness is seeded, so every number here is
deterministic; the margins are argued against the seed-to-seed spread, so that a pass
does not rest on the luck of the seeds. Measured values are those of docs/vibration.md
("Calibration").
"""

import json
import math

import numpy as np
import pytest

from simulator.dynamics.cycle import simulate
from simulator.params import EngineParams, OperatingPoint, default_preset, paper_preset
from simulator.vibration.features import FEATURE_NAMES
from simulator.vibration.monitoring import (
    NOMINAL_BAND_HZ,
    VIBRATION_POINTS_PER_CYCLE,
    cylinder_order,
    knock_indicator,
    knock_ratios,
    knock_table,
    observe,
    rigid_joint_result,
    select_band,
    vibration_inputs,
)
from simulator.vibration.report import run_vibration
from simulator.vibration.structure import Structure
from simulator.vibration.synthesis import VibrationSignal


def _sim(rpm, load, c_um, preset=default_preset):
    # the knock paths' resolution (monitoring.VIBRATION_POINTS_PER_CYCLE)
    p = preset(bearing__clearance=c_um * 1e-6, solver__points_per_cycle=VIBRATION_POINTS_PER_CYCLE)
    return simulate(OperatingPoint(rpm, load), p)


@pytest.fixture(scope="module")
def knock_3000():
    return _sim(3000, 80, 400)


@pytest.fixture(scope="module")
def cycle_3000():
    """The same point on the simulator's default 0.5 deg grid (1440 intervals)."""
    return simulate(OperatingPoint(3000, 80), default_preset(bearing__clearance=400e-6))


@pytest.fixture(scope="module")
def nominal():
    return Structure.nominal()


# --------------------------------------------------------------------------- inputs
def test_cylinder_order_monitored_first_then_firing_order():
    # firing order 1-3-4-2, cylinder 2 monitored (seed): 2 fires at 0, then 1, 3, 4 at 180 deg
    # steps in the monitored cylinder's crank angle
    assert cylinder_order(EngineParams()) == ((2, 1, 3, 4), (0.0, 180.0, 360.0, 540.0))
    assert cylinder_order(EngineParams(monitored_cylinder=4)) == (
        (4, 2, 1, 3),
        (0.0, 180.0, 360.0, 540.0),
    )


def test_vibration_inputs_drop_the_endpoint_and_keep_the_cycle(cycle_3000):
    r = cycle_3000
    inp = vibration_inputs(r)
    n = r.crank_deg.size - 1
    assert inp.n == n == 1440
    np.testing.assert_allclose(np.degrees(inp.crank_rad), r.crank_deg[:-1], atol=1e-9)
    for name, ref in (("bearing_fx", r.fx), ("bearing_fy", r.fy), ("crank_speed", r.crank_speed)):
        np.testing.assert_array_equal(getattr(inp, name), ref[:-1])
    np.testing.assert_array_equal(inp.time_s, r.time_s[:-1])
    assert inp.gas_pressure.shape == (4, n)
    assert inp.piston_area == r.params.engine.piston_area
    # Periodicity: the dropped 720 deg point repeats the 0 deg one (the simulator returns a
    # periodic cycle), so tiling the n points makes a continuous record. Measured closure
    # 4e-6 of the force range and 1e-5 of the speed here (<= 2e-3 over the calibration
    # matrix); tolerance 1 %.
    for ref in (r.fx, r.fy):
        assert abs(ref[-1] - ref[0]) < 0.01 * np.ptp(ref)
    assert abs(r.crank_speed[-1] - r.crank_speed[0]) < 0.01 * r.crank_speed.mean()


def test_gas_rows_sit_at_each_cylinders_firing_tdc(cycle_3000):
    r = cycle_3000
    inp = vibration_inputs(r)
    tab = r.pressure.p
    assert inp.cylinder_tdc_rad == pytest.approx((0.0, math.pi, 2 * math.pi, 3 * math.pi))
    # row 0 is the monitored cylinder: the simulator's own gas_pressure output (same table,
    # same interpolation; only the angle's modulo rounding differs)
    np.testing.assert_allclose(inp.gas_pressure[0], r.gas_pressure[:-1], rtol=1e-9)
    # Row i at crank angle tdc_i + phi is the table at phi. The 0.5 deg grid holds every 5th
    # point of the 0.1 deg table and the TDCs are multiples of 180 deg, so equal to rounding.
    step = tab.size // inp.n
    for i, tdc_deg in enumerate((0, 180, 360, 540)):
        shift = int(round(tdc_deg / 0.5))
        expect = np.roll(tab[::step], shift)
        np.testing.assert_allclose(inp.gas_pressure[i], expect, rtol=1e-12)
        # and so its peak is the table's peak (about 20 deg after firing TDC), shifted
        peak_deg = np.degrees(inp.crank_rad[np.argmax(inp.gas_pressure[i])])
        assert (peak_deg - tdc_deg) % 720 == pytest.approx(r.pressure.peak_deg % 720, abs=0.5)


# --------------------------------------------------------------------------- observation
def test_observe_same_seed_is_bit_identical(knock_3000, nominal):
    r = knock_3000
    f1, s1 = observe(r, nominal, np.random.default_rng(5), band=NOMINAL_BAND_HZ, return_signal=True)
    f2 = observe(r, nominal, np.random.default_rng(5), band=NOMINAL_BAND_HZ)
    f3 = observe(r, nominal, np.random.default_rng(6), band=NOMINAL_BAND_HZ)
    assert tuple(f1) == FEATURE_NAMES
    assert f1 == f2
    assert f1 != f3
    assert all(np.isfinite(v) for v in f1.values())
    assert (f1["speed_rpm"], f1["load_nm"]) == (3000.0, 80.0)
    assert isinstance(s1, VibrationSignal) and s1.n_cycles == 16 and s1.fs == 51200.0
    assert knock_indicator(r, seeds=(5,), structure=nominal) == f1["knock_ratio"]


def test_select_band_reproduces_the_nominal_band(nominal):
    # NOMINAL_BAND_HZ is documented as the nominal unit's healthy-baseline kurtogram pick
    # (default preset, 3000 rpm / 80 N m, 100 um, 4 records, rng seed 0): keep it honest.
    sel = select_band(nominal, np.random.default_rng(0))
    assert sel.method == "kurtogram"
    assert sel.band_hz == pytest.approx(NOMINAL_BAND_HZ)
    assert sel.band_hz[0] >= sel.info["f_min_hz"]
    assert sel.info["clearance_um"] == pytest.approx(100.0)
    assert sel.kurtogram.best_band == sel.band_hz
    # the selection object is accepted as a band
    f = observe(_sim(3000, 80, 100), nominal, np.random.default_rng(0), band=sel)
    assert np.isfinite(f["knock_ratio"])


def test_modal_band_is_one_mode_wide(nominal):
    # default: the mode of largest bearing-path residue (nominal: 2.2 kHz), +/- max(5 zeta f,
    # 200 Hz), not merged with its neighbours
    sel = select_band(nominal, None, method="modal")
    f = sel.info["mode_hz"]
    k = int(np.argmin(np.abs(nominal.freq_hz - f)))
    hw = max(5 * nominal.zeta[k] * f, 200.0)
    assert sel.band_hz == pytest.approx((f - hw, f + hw))
    sel0 = select_band(nominal, None, method="modal", mode=0)
    assert sel0.info["mode_hz"] == pytest.approx(nominal.freq_hz.min())
    with pytest.raises(ValueError, match="method"):
        select_band(nominal, None, method="best")


def test_run_vibration_writes_json_and_figure(tmp_path):
    jp, pp = tmp_path / "vib.json", tmp_path / "vib.png"
    out = run_vibration(3000, 80, 400, cycles=8, seed=3, json_path=jp, plot_path=pp)
    data = json.loads(jp.read_text())
    assert set(data["features"]) == set(FEATURE_NAMES)
    assert data["band_hz"] == list(NOMINAL_BAND_HZ)
    assert data["seed"] == 3 and data["n_cycles"] == 8
    assert data["operating_point"] == {"speed_rpm": 3000.0, "load_nm": 80.0, "clearance_um": 400.0}
    assert all(k in data["units"] for k in FEATURE_NAMES)
    assert data["features"]["knock_ratio"] == pytest.approx(out["features"]["knock_ratio"])
    assert pp.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- trends
def test_knock_indicator_normal_is_floor_and_4x_is_clear_at_3000_rpm():
    # Representative fast trend check (the full matrix is the slow test below), 8 seeds.
    # Healthy floor: the rigid-joint engine (no journal motion, no knock), same operating point
    # and seeds; sigma = its seed-to-seed std of a single record (measured 0.16).
    # Normal clearance must be indistinguishable: |mean difference| < 1 sigma, i.e. well
    # inside what one record can resolve (measured +0.7 sigma: the normal bearing's own, mild
    # film-force event at 3000 rpm). 4x must be clear: > floor + 10 sigma and > 3 (measured
    # 9.2, +51 sigma).
    op = OperatingPoint(3000, 80)
    floor = knock_ratios(rigid_joint_result(op))
    normal = knock_indicator(_sim(3000, 80, 100))
    worn = knock_indicator(_sim(3000, 80, 400))
    sigma = floor.std()
    assert abs(normal - floor.mean()) < sigma
    assert worn > floor.mean() + 10 * sigma
    assert worn > 3.0


@pytest.mark.slow
def test_knock_indicator_trend_matrix():
    # The calibration targets of docs/vibration.md over the whole matrix (default preset, 8
    # seeds, nominal unit and band). sigma(op) = single-record std of the rigid-joint floor.
    rows = knock_table("default")
    t = {(r["speed_rpm"], r["load_nm"], r["clearance_um"]): r for r in rows}

    def m(n, q, c):
        return t[(n, q, c)]["mean"]

    def d(n, q, c):  # excess over the floor, in floor sigmas
        return (m(n, q, c) - m(n, q, None)) / t[(n, q, None)]["std"]

    # normal clearance is at the floor everywhere (|d| < 1.1; measured -1.0..+0.7)
    for n in (1500, 2000, 3000):
        for q in (50, 80, 110):
            assert abs(d(n, q, 100.0)) < 1.1, (n, q)
    # no knock at low speed (seed): nothing leaves the floor at 1500 rpm (measured <= 0.1)
    for q in (50, 80, 110):
        for c in (200.0, 400.0):
            assert abs(d(1500, q, c)) < 1.0, (q, c)
    # at 80 N m: 4x > 2x > normal at 2000 and 3000 rpm. At 3000 rpm with margins of several
    # sigma: 2x weak (1 < d < 5; measured 2.8), 4x clear (d > 20; measured 26). At 2000 rpm the
    # order holds in the mean and, paired seed by seed, in >= 6 of 8 records (measured 7/8);
    # the steps (0.018, 0.060) are below one sigma: a weak trend, stated as such in the docs.
    q = 80
    assert 1.0 < d(3000, q, 200.0) < 5.0
    assert d(3000, q, 400.0) > 20.0
    for n in (2000, 3000):
        assert m(n, q, 400.0) > m(n, q, 200.0) > m(n, q, 100.0), n
        r1, r2, r4 = (np.array(t[(n, q, c)]["ratios"]) for c in (100.0, 200.0, 400.0))
        assert (r2 > r1).sum() >= 6 and (r4 > r2).sum() >= 6, n
    # at 4x the indicator rises with speed, 1500 < 2000 < 3000 rpm (80 N m): in the raw mean
    # (measured 0.93 < 1.04 < 5.2) and in the excess over each speed's floor
    assert m(1500, q, 400.0) < m(2000, q, 400.0) < m(3000, q, 400.0)
    assert d(1500, q, 400.0) < d(2000, q, 400.0) < d(3000, q, 400.0)
    # load 50 -> 110 N m at 3000 rpm / 4x changes it less than speed 2000 -> 3000 rpm at 80
    # N m (log ratios; measured 0.89 < 1.62)
    load_effect = abs(math.log(m(3000, 110, 400.0) / m(3000, 50, 400.0)))
    speed_effect = abs(math.log(m(3000, q, 400.0) / m(2000, q, 400.0)))
    assert load_effect < speed_effect


@pytest.mark.slow
def test_knock_indicator_paper_preset_is_weaker_but_ordered():
    # The paper preset's long-bearing film cushions the crossing more: 4x is detectable only at
    # 3000 rpm (measured +3.5 sigma at 80 N m), normal clearance stays at the floor (+0.0).
    op = OperatingPoint(3000, 80)
    floor = knock_ratios(rigid_joint_result(op, paper_preset()))
    normal = knock_indicator(_sim(3000, 80, 100, paper_preset))
    worn = knock_indicator(_sim(3000, 80, 400, paper_preset))
    assert abs(normal - floor.mean()) < floor.std()
    assert worn > floor.mean() + 2 * floor.std()
