"""Tests of simulator.vibration: modal FRF, discretisation, synthesis and seeding."""

import math

import numpy as np
import pytest
import scipy.fft as sfft

from simulator.vibration.features import envelope_features
from simulator.vibration.structure import PATHS, MaskerParams, Structure
from simulator.vibration.synthesis import VibrationInputs, example_inputs, synthesize

FS = 51200.0


@pytest.fixture(scope="module")
def inputs():
    return example_inputs(3000.0, 80.0, clearance_ratio=1.0)


def _one_mode(f_hz=2000.0, zeta=0.02):
    return Structure(freq_hz=[f_hz], zeta=[zeta], residues=np.ones((len(PATHS), 1)))


def test_single_mode_accelerance_peak_and_half_power_bandwidth():
    # |H| = w^2 / |w_r^2 - w^2 + 2 j zeta w_r w| peaks at w_r / sqrt(1 - 2 zeta^2) (accelerance,
    # Ewins 2000 sec. 2.3) and its half-power bandwidth is 2 zeta w_r to O(zeta^2): for
    # zeta = 0.02 the exact value differs by 0.2 %; tolerance 1 %. Grid step 1e-3 Hz.
    f0, z = 2000.0, 0.02
    s = _one_mode(f0, z)
    f = np.arange(1800.0, 2200.0, 1e-3)
    h = np.abs(s.accelerance(f, "bearing_x"))
    assert f[np.argmax(h)] == pytest.approx(f0 / math.sqrt(1 - 2 * z**2), abs=2e-3)
    above = f[h >= h.max() / math.sqrt(2)]
    assert above[-1] - above[0] == pytest.approx(2 * z * f0, rel=0.01)
    # high-frequency limit of the accelerance is the residue sum (mass line), here 1 / kg
    assert abs(s.accelerance(1e7, 0)) == pytest.approx(1.0, rel=1e-3)


def test_impulse_invariant_frf_matches_analytic_below_quarter_fs():
    # Impulse invariance aliases the modes' 1/f tails; with Jackson's (2000) t = 0 correction the
    # error below fs/4 for the nominal structure (modes <= 12 kHz, zeta 1.5-4 %) is < 1.6 % of the
    # path's peak |H| (measured); tolerance 2.5 % of the peak.
    s = Structure.nominal()
    f = np.linspace(10.0, FS / 4, 3000)
    for p in range(len(PATHS)):
        ha = s.accelerance(f, p)
        hd = s.impulse_invariant_frf(f, FS, p)
        assert np.max(np.abs(hd - ha)) < 0.025 * np.max(np.abs(ha)), PATHS[p]


def test_fft_filter_matches_time_domain_biquad_twin():
    # Periodic forcing band-limited below fs/4: the FFT path (analytic FRF at the bins, circular
    # = periodic steady state) and the impulse-invariant biquads run over two periods (the
    # second is in steady state: slowest decay 1/(zeta w) = 13 ms << 0.32 s period) agree
    # within the FRF discretisation error. White forcing up to fs/4 weights the band where that
    # error is largest (up to 1.6 % of peak |H|, previous test): measured 3.1 % of the response
    # RMS; tolerance 5 %.
    s = Structure.nominal()
    rng = np.random.default_rng(0)
    m = 2**14
    spec = rng.standard_normal((len(PATHS), m // 2 + 1)) * (np.arange(m // 2 + 1) < m // 4)
    forces = sfft.irfft(spec * 100.0, m, axis=1)
    x_fft = sfft.irfft((s.frf_bins(m, FS) * sfft.rfft(forces, axis=1)).sum(axis=0), m)
    x_td = s.filter_time_domain(np.concatenate([forces, forces], axis=1), FS)[m:]
    assert np.std(x_td - x_fft) < 0.05 * np.std(x_fft)


def test_nominal_is_fixed_and_samples_differ_per_unit():
    a, b = Structure.nominal(), Structure.nominal()
    np.testing.assert_array_equal(a.residues, b.residues)
    assert 8 <= a.n_modes <= 15
    assert a.freq_hz.min() >= 800.0 and a.freq_hz.max() <= 12000.0
    assert np.all((a.zeta >= 0.01) & (a.zeta <= 0.05))
    u1 = Structure.sample(np.random.default_rng(1))
    u1b = Structure.sample(np.random.default_rng(1))
    u2 = Structure.sample(np.random.default_rng(2))
    np.testing.assert_array_equal(u1.freq_hz, u1b.freq_hz)
    assert not np.allclose(u1.freq_hz, u2.freq_hz)
    spread = np.std(u1.cylinder_gain)
    assert 0.05 - 1e-9 <= spread <= 0.15 + 1e-9  # imbalance spread drawn in 5-15 %


def test_validation_names_parameter():
    with pytest.raises(ValueError, match="zeta"):
        Structure(freq_hz=[1000.0], zeta=[0.5], residues=np.ones((len(PATHS), 1)))
    with pytest.raises(ValueError, match="snr_db"):
        MaskerParams(snr_db=-3.0)
    with pytest.raises(ValueError, match="crank_speed"):
        inp = example_inputs()
        VibrationInputs(
            inp.crank_rad,
            inp.time_s,
            inp.bearing_fx,
            inp.bearing_fy,
            inp.gas_pressure,
            inp.piston_area,
            -inp.crank_speed,
        )


def test_synthesis_is_seed_deterministic_and_seeds_differ(inputs):
    s = Structure.nominal()
    a = synthesize(inputs, s, np.random.default_rng(7))
    b = synthesize(inputs, s, np.random.default_rng(7))
    c = synthesize(inputs, s, np.random.default_rng(8))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.crank_angle_rad, b.crank_angle_rad)
    assert not np.allclose(a.x, c.x)
    assert np.all(np.isfinite(a.x))


def test_record_holds_whole_cycles_with_monotonic_tacho(inputs):
    # 16 cycles at 3000 rpm = 0.64 s = 32768 samples; the length is the next 5-smooth size
    # (speed scaled by < 0.5 %), the tacho rises monotonically to just below 16 * 4 pi.
    sig = synthesize(inputs, Structure.nominal(), np.random.default_rng(0), n_cycles=16)
    assert sig.x.size == sfft.next_fast_len(sig.x.size, real=True)
    assert abs(sig.x.size / 32768 - 1) < 0.01
    assert np.all(np.diff(sig.crank_angle_rad) > 0)
    step = 2 * np.pi * 3000 / 60 / FS
    assert 16 * 4 * np.pi - sig.crank_angle_rad[-1] < 1.1 * step * 1.05
    np.testing.assert_allclose(sig.t, np.arange(sig.x.size) / FS)


def test_noise_level_follows_snr_definition(inputs):
    # noise RMS = RMS(maskers) * 10^(-SNR/20); the residual x - bearing - maskers is that noise.
    # Std estimate of 32768 Gaussian samples has relative std 1/sqrt(2 n) = 0.4 %: tolerance 2 %.
    mk = MaskerParams(snr_db=12.0)
    sig = synthesize(
        inputs, Structure.nominal(), np.random.default_rng(3), maskers=mk, return_components=True
    )
    c = sig.components
    assert sig.noise_rms == pytest.approx(np.std(c["maskers"]) * 10 ** (-12 / 20), rel=1e-6)
    assert np.std(sig.x - c["bearing"] - c["maskers"]) == pytest.approx(sig.noise_rms, rel=0.02)
    off = synthesize(
        inputs,
        Structure.nominal(),
        np.random.default_rng(3),
        maskers=MaskerParams(bearing_gain=0.0),
        return_components=True,
    )
    assert np.max(np.abs(off.components["bearing"])) == 0.0


def test_noise_drawn_in_frequency_domain_is_white_gaussian(inputs):
    """The measurement noise is drawn bin by bin (DC and Nyquist real with variance m s^2,
    other bins complex with m s^2 / 2 per part): its time samples must be white Gaussian
    N(0, s^2). Over the 32768-sample residual: std within 2 % (estimator std 0.4 %), mean
    within 4 s / sqrt(m), kurtosis 3 within 0.1 (std of the estimator sqrt(24 / m) =
    0.027), lag-1 autocorrelation within 4 / sqrt(m) of 0; and the signal's ``spectrum``
    is rfft(x) to rounding."""
    sig = synthesize(inputs, Structure.nominal(), np.random.default_rng(11), return_components=True)
    r = sig.x - sig.components["bearing"] - sig.components["maskers"]
    m, s = r.size, sig.noise_rms
    assert np.std(r) == pytest.approx(s, rel=0.02)
    assert abs(r.mean()) < 4 * s / math.sqrt(m)
    d = r - r.mean()
    assert np.mean(d**4) / np.mean(d**2) ** 2 == pytest.approx(3.0, abs=0.1)
    assert abs(np.mean(d[1:] * d[:-1]) / np.mean(d**2)) < 4 / math.sqrt(m)
    spec = sfft.rfft(sig.x)
    assert np.max(np.abs(sig.spectrum - spec)) < 1e-12 * np.max(np.abs(spec))


def test_sharper_bearing_force_raises_knock_ratio():
    # End to end at 3000 rpm in a fixed band: the stand-in force pulse at 4x clearance
    # (4x narrower and higher) must give a clearly larger knock_ratio than at normal clearance,
    # where the ratio stays near 1 (the maskers dominate). Same seed for both. The stand-in
    # pulse is not calibrated: bearing_gain is pinned to 1 (the calibrated default, 0.06, is
    # for the engine simulator's forces; docs/vibration.md) and the pre-calibration masker
    # levels are kept, so that this checks the pipeline, not the calibration.
    s = Structure.nominal()
    mk = MaskerParams(
        bearing_gain=1.0,
        snr_db=15.0,
        burst_fraction=0.01,
        slap_duration_s=2e-4,
        valve_force_n=200.0,
    )
    out = {}
    for cr in (1.0, 4.0):
        inp = example_inputs(3000.0, 80.0, clearance_ratio=cr)
        sig = synthesize(inp, s, np.random.default_rng(11), maskers=mk)
        f = envelope_features(
            sig.x,
            sig.fs,
            sig.crank_angle_rad,
            (6400.0, 12800.0),
            np.degrees(inp.cylinder_tdc_rad),
            0,
            3000.0,
            80.0,
        )
        assert all(np.isfinite(v) for v in f.values())
        out[cr] = f["knock_ratio"]
    assert 0.7 < out[1.0] < 1.5
    assert out[4.0] > 3 * out[1.0]
