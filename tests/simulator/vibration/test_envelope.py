"""Tests of simulator.vibration.envelope on synthetic signals with closed-form answers."""

import math

import numpy as np
import pytest

from simulator.vibration import envelope as E

FS = 51200.0
N = 2**15  # bin spacing FS / N = 1.5625 Hz: every test tone below sits exactly on a bin
T = np.arange(N) / FS


def test_squared_envelope_of_in_band_tone_is_its_squared_amplitude():
    # |z| is the Hilbert envelope: a cos(2 pi f t) in band gives SE = a^2 at every sample.
    # On-bin periodic tone -> exact up to FFT round-off; tolerance 1e-9 relative.
    a = 2.5
    se = E.squared_envelope(a * np.cos(2 * np.pi * 8000.0 * T), FS, (6000.0, 10000.0))
    assert se.shape == (N,)
    np.testing.assert_allclose(se, a**2, rtol=1e-9)


def test_out_of_band_tone_is_rejected():
    se = E.squared_envelope(np.cos(2 * np.pi * 3000.0 * T), FS, (6000.0, 10000.0))
    assert np.max(se) < 1e-20


def test_am_carrier_ses_peaks_at_modulation_frequency_with_closed_form_height():
    # x = (1 + m cos 2 pi fm t) cos 2 pi fc t: SE = (1 + m cos)^2
    #   = 1 + m^2/2 + 2 m cos + (m^2/2) cos 2,
    # so the normalised SES is 2m / (1 + m^2/2) at fm and (m^2/2) / (1 + m^2/2) at 2 fm
    # (Randall & Antoni 2011, sec. 3). All components on bins: tolerance 1e-9.
    m, fm, fc = 0.5, 50.0, 8000.0
    x = (1 + m * np.cos(2 * np.pi * fm * T)) * np.cos(2 * np.pi * fc * T)
    se = E.squared_envelope(x, FS, (7000.0, 9000.0))
    f, ses = E.squared_envelope_spectrum(se, FS)
    assert f[np.argmax(ses)] == pytest.approx(fm)
    k = int(round(fm * N / FS))
    assert ses[k] == pytest.approx(2 * m / (1 + m**2 / 2), rel=1e-9)
    assert ses[2 * k] == pytest.approx((m**2 / 2) / (1 + m**2 / 2), rel=1e-9)


def test_band_rms_of_tone_is_amplitude_over_sqrt2():
    # Parseval on the one-sided spectrum: RMS of a cos = a / sqrt(2); exact on-bin.
    x = 3.0 * np.cos(2 * np.pi * 4000.0 * T) + np.cos(2 * np.pi * 500.0 * T)
    assert E.band_rms(x, FS, (3000.0, 5000.0)) == pytest.approx(3.0 / math.sqrt(2), rel=1e-9)


def test_band_validation_names_the_parameter():
    with pytest.raises(ValueError, match="band"):
        E.squared_envelope(np.ones(64), FS, (5000.0, 4000.0))
    with pytest.raises(ValueError, match="f_hi"):
        E.squared_envelope(np.ones(64), FS, (5000.0, 40000.0))


def _impulsive_resonance(rng, n=N, f0=10000.0, period_s=0.01, zeta=0.02, amp=8.0):
    """Gaussian white noise (std 1) plus decaying f0 resonances repeating every period_s."""
    x = rng.standard_normal(n)
    ring_t = np.arange(int(0.004 * FS)) / FS
    ring = amp * np.exp(-zeta * 2 * np.pi * f0 * ring_t) * np.sin(2 * np.pi * f0 * ring_t)
    for start in range(100, n - ring.size, int(period_s * FS)):
        x[start : start + ring.size] += ring
    return x


def test_kurtogram_tree_matches_antoni_2007_band_counts():
    # 1/3-binary tree (Antoni 2007 fig. 3): levels 0, 1, 1.6, 2, 2.6, 3, 3.6, 4 -> bands 1..16.
    tree = E.kurtogram_levels(4)
    assert [nb for _, nb in tree] == [1, 2, 3, 4, 6, 8, 12, 16]
    assert tree[2][0] == pytest.approx(math.log2(3))


def test_kurtogram_finds_impulsive_band_in_noise():
    # Repetitive 10 kHz ringing (half-power bandwidth 2 zeta f0 = 400 Hz) buried in white noise:
    # the best band must contain 10 kHz and have clearly positive kurtosis, while the
    # noise-only kurtogram stays near 0 (complex Gaussian envelope: K = 0, Antoni 2006).
    rng = np.random.default_rng(1)
    k = E.fast_kurtogram(_impulsive_resonance(rng), FS, nlevel=4)
    lo, hi = k.best_band
    assert lo <= 10000.0 <= hi
    assert k.best_kurtosis > 1.0
    assert k.kurtosis_map.shape == (8, 48)
    assert len(k.band_kurtosis) == len(k.levels) == 8
    noise = E.fast_kurtogram(rng.standard_normal(N), FS, nlevel=4)
    # Finest bands hold N/32 = 1024 complex samples; the std of the kurtosis estimate is
    # about sqrt(20/1024) ~ 0.14 (4th-moment variance of a complex Gaussian); 0.6 is > 4 sigma.
    assert np.max(np.abs(np.concatenate(noise.band_kurtosis))) < 0.6


def test_spectral_kurtosis_stft_locates_resonance_and_is_zero_for_noise():
    rng = np.random.default_rng(2)
    f, sk = E.spectral_kurtosis(_impulsive_resonance(rng), FS, nperseg=256)
    assert abs(f[np.argmax(sk)] - 10000.0) < 1000.0
    _, sk0 = E.spectral_kurtosis(rng.standard_normal(N), FS, nperseg=256)
    # ~500 frames per bin: std of the SK estimate ~ sqrt(4/500) ~ 0.09 (frames overlap 75 %,
    # so effectively fewer): the mean over bins is near 0 and no bin exceeds 0.6.
    assert abs(np.mean(sk0[5:-5])) < 0.1
    assert np.max(np.abs(sk0[5:-5])) < 0.6


def test_angular_resampling_of_chirp_recovers_constant_order():
    # Speed rising linearly 1000 -> 3000 rpm over 1 s: theta = w0 t + a t^2 / 2. A cos(3 theta)
    # is order 3 at every speed; in time its frequency sweeps 50-150 Hz. After resampling to
    # angle the order spectrum has one line at order 3 of amplitude 1: tolerance 1 % for linear
    # interpolation at >= 340 samples per period; the time-domain spectrum is smeared (< 0.3).
    fs, n = 51200.0, 51200
    t = np.arange(n) / fs
    w0, w1 = 1000 * 2 * np.pi / 60, 3000 * 2 * np.pi / 60
    theta = w0 * t + 0.5 * (w1 - w0) * t**2
    x = np.cos(3 * theta)
    ang, xa = E.angular_resample(x, t, theta, samples_per_cycle=512)
    assert ang[0] == 0.0 and xa.size % 512 == 0
    orders, amp = E.order_spectrum(xa, 512)
    k = int(np.argmax(amp))
    assert orders[k] == pytest.approx(3.0)
    assert amp[k] == pytest.approx(1.0, rel=0.01)
    assert np.sort(amp)[-2] < 0.02  # no leakage into other orders
    time_amp = np.abs(np.fft.rfft(x)) * 2 / n
    assert time_amp.max() < 0.3


def test_angular_resampling_low_passes_above_the_angle_nyquist():
    # A 20 kHz tone at 3000 rpm is order 400, above the 512-per-cycle Nyquist (order 128):
    # the anti-alias filter must remove it instead of folding it into low orders.
    fs, n = 51200.0, 2**15
    t = np.arange(n) / fs
    theta = 3000 * 2 * np.pi / 60 * t
    x = np.cos(2 * np.pi * 20000.0 * t) + np.cos(2.0 * theta)
    _, xa = E.angular_resample(x, t, theta, samples_per_cycle=512)
    orders, amp = E.order_spectrum(xa, 512)
    assert amp[np.argmin(np.abs(orders - 2.0))] == pytest.approx(1.0, rel=0.01)
    amp[np.argmin(np.abs(orders - 2.0))] = 0.0
    assert amp.max() < 0.01


def test_order_spectrum_half_order_is_the_engine_cycle():
    spc, nc = 512, 16
    ang = np.arange(spc * nc) * (4 * np.pi / spc)
    orders, amp = E.order_spectrum(0.7 * np.cos(ang / 2), spc)  # once per 720 deg
    k = int(np.argmax(amp))
    assert orders[k] == pytest.approx(0.5) and amp[k] == pytest.approx(0.7, rel=1e-9)
    assert orders[1] == pytest.approx(1 / (nc * 2))  # resolution 1 / (cycles * revs per cycle)


def test_cycle_average_recovers_periodic_part():
    # Mean of 64 cycles of (periodic + unit noise): residual std 1/sqrt(64) = 0.125; 5 sigma.
    rng = np.random.default_rng(3)
    spc = 128
    prof = np.sin(np.arange(spc) * 2 * np.pi / spc) ** 3
    xa = np.tile(prof, 64) + rng.standard_normal(64 * spc)
    avg = E.cycle_average(xa, spc)
    assert np.max(np.abs(avg - prof)) < 5 * 0.125
    with pytest.raises(ValueError, match="whole number of cycles"):
        E.cycle_average(xa[:-1], spc)


def test_fixed_modal_bands_width_and_merging():
    bands = E.fixed_modal_bands([1000.0, 1050.0, 5000.0], zeta=0.02, half_widths=5.0)
    # half width max(5 zeta f, 400 Hz / 2): 1000 and 1050 Hz get +/- 200 Hz (the minimum) and
    # overlap, so they merge; 5000 Hz gets +/- 500 Hz.
    assert bands == ((800.0, 1250.0), (4500.0, 5500.0))
    assert E.octave_bands(800.0, 12800.0)[-1] == (6400.0, 12800.0)
