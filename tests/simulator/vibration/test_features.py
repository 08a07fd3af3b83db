"""Tests of simulator.vibration.features against hand computations."""

import math

import numpy as np
import pytest
from scipy.special import gamma

from simulator.vibration import features as F

FS = 51200.0
N = 2**15
SPEED_RPM = 3000.0
OMEGA = SPEED_RPM * 2 * np.pi / 60
T = np.arange(N) / FS
THETA = OMEGA * T  # constant-speed tacho
TDC = (0.0, 180.0, 360.0, 540.0)


def _features(x, band=(6000.0, 10000.0), **kw):
    return F.envelope_features(x, FS, THETA, band, TDC, 0, SPEED_RPM, 80.0, **kw)


def test_names_units_and_vector_are_consistent():
    assert len(set(F.FEATURE_NAMES)) == len(F.FEATURE_NAMES)
    assert set(F.FEATURE_UNITS) == set(F.FEATURE_NAMES)
    assert "knock_ratio" in F.FEATURE_NAMES and "ses_o0p5" in F.FEATURE_NAMES
    f = _features(np.cos(2 * np.pi * 8000.0 * T))
    assert tuple(f) == F.FEATURE_NAMES
    v = F.features_to_array(f)
    assert v.dtype == np.float32 and v.shape == (len(F.FEATURE_NAMES),)
    assert v[F.FEATURE_NAMES.index("speed_rpm")] == np.float32(SPEED_RPM)
    with pytest.raises(KeyError, match="knock_ratio"):
        F.features_to_array({k: 0.0 for k in F.FEATURE_NAMES if k != "knock_ratio"})


def test_raw_statistics_of_a_sine_match_closed_forms():
    # Sine with samples on its peaks (N a multiple of 4 periods): kurtosis 3/2, crest sqrt 2,
    # skewness 0, impulse factor pi/2, shape factor pi/(2 sqrt 2), clearance factor
    # 1 / mean(sqrt|sin|)^2 with mean(sqrt|sin|) = Gamma(3/4) / (sqrt(pi) Gamma(5/4)).
    # Sample means of a whole number of periods equal the integrals to round-off except
    # mean|x| and mean sqrt|x|, which have kinks at the zeros: the sample mean is then a
    # trapezoid rule with error ~ h^2 / 12 ~ 3e-6 for |sin| (h = 2 pi / 1024) and ~ h^1.5 ~ 5e-4
    # for sqrt|sin| (unbounded slope at the zeros); tolerances 1e-5 and 2e-3.
    x = 2.0 * np.sin(2 * np.pi * 50.0 * T)  # 50 Hz: 1024 samples per period, 32 periods
    f = _features(x)
    assert f["rms"] == pytest.approx(2 / math.sqrt(2), rel=1e-9)
    assert f["peak"] == pytest.approx(2.0, rel=1e-12)
    assert f["crest_factor"] == pytest.approx(math.sqrt(2), rel=1e-9)
    assert f["kurtosis"] == pytest.approx(1.5, rel=1e-9)
    assert abs(f["skewness"]) < 1e-9
    assert f["impulse_factor"] == pytest.approx(math.pi / 2, rel=1e-5)
    assert f["shape_factor"] == pytest.approx(math.pi / (2 * math.sqrt(2)), rel=1e-5)
    ms = gamma(0.75) / (math.sqrt(math.pi) * gamma(1.25))
    assert f["clearance_factor"] == pytest.approx(1 / ms**2, rel=2e-3)


def test_kurtosis_of_gaussian_noise_is_three():
    # Sample kurtosis std ~ sqrt(24 / N) = 0.027 for N = 32768: tolerance 0.15 is > 5 sigma.
    f = _features(np.random.default_rng(0).standard_normal(N))
    assert f["kurtosis"] == pytest.approx(3.0, abs=0.15)
    assert abs(f["skewness"]) < 0.07  # std sqrt(6 / N) = 0.014


def test_band_rms_features_by_parseval():
    x = 3.0 * np.cos(2 * np.pi * 8000.0 * T) + 1.0 * np.cos(2 * np.pi * 1000.0 * T)
    f = _features(x)
    assert f["band_rms"] == pytest.approx(3 / math.sqrt(2), rel=1e-9)
    assert f["band_rms_6400_12800"] == pytest.approx(3 / math.sqrt(2), rel=1e-9)
    assert f["band_rms_800_1600"] == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    assert f["band_rms_1600_3200"] < 1e-9


def test_ses_orders_of_a_carrier_modulated_once_per_cycle():
    # Carrier 8 kHz modulated by (1 + m cos(theta / 2)): once per 720 deg = order 0.5.
    # SE = 1 + m^2/2 + 2 m cos(theta/2) + (m^2/2) cos(theta): normalised SES at order 0.5 is
    # 2m / (1 + m^2/2), at order 1 (m^2/2) / (1 + m^2/2), 0 elsewhere. 16 whole cycles fill
    # 32768 samples at 3000 rpm exactly, so tones are on bins; linear interpolation of the
    # smooth SE at 80 samples per angle step leaves < 1e-4 relative error.
    m = 0.4
    x = (1 + m * np.cos(THETA / 2)) * np.cos(2 * np.pi * 8000.0 * T)
    f = _features(x)
    d = 1 + m**2 / 2
    assert f["ses_o0p5"] == pytest.approx(2 * m / d, rel=1e-4)
    assert f["ses_o1"] == pytest.approx(m**2 / 2 / d, rel=1e-4)
    for o in ("1p5", "2", "2p5", "3"):
        assert f[f"ses_o{o}"] < 1e-4
    # HOR is its defining ratio of the reported SES values (SES(2) ~ 0 here: large and finite)
    hor = (f["ses_o0p5"] + f["ses_o1"] + f["ses_o1p5"]) / f["ses_o2"]
    assert f["hor"] == pytest.approx(hor, rel=1e-6)
    assert np.isfinite(f["hor"])


def test_knock_ratio_is_window_peak_ratio():
    # Carrier of amplitude 2 gated in cylinder 0's window (-30..150 deg) and amplitude 1 in the
    # other three windows: cycle-averaged SE peaks 4 and 1, so knock_ratio = 4. Smooth
    # (raised-cosine) gates keep the SE inside its band; tolerance 2 % for the gate edges.
    phi = np.degrees(THETA) % 720.0
    amp = np.ones_like(phi)
    d = (phi + 30.0) % 720.0  # angle into cylinder 0's window
    inside = d < 180.0
    amp[inside] = 1.0 + np.sin(np.pi * d[inside] / 180.0) ** 2
    x = amp * np.cos(2 * np.pi * 8000.0 * T)
    f = _features(x)
    assert f["se_peak_cyl0"] == pytest.approx(4.0, rel=0.02)
    for i in (1, 2, 3):
        assert f[f"se_peak_cyl{i}"] == pytest.approx(1.0, rel=0.02)
    assert f["knock_ratio"] == pytest.approx(4.0, rel=0.02)
    g = F.envelope_features(x, FS, THETA, (6000.0, 10000.0), TDC, 2, SPEED_RPM, 80.0)
    assert g["knock_ratio"] == pytest.approx(1.0 / 2.0, rel=0.02)  # 1 / mean(4, 1, 1)


def test_features_are_finite_for_silence_and_validate_inputs():
    f = _features(np.zeros(N))
    assert all(np.isfinite(v) for v in f.values())
    with pytest.raises(ValueError, match="monotonic"):
        F.envelope_features(np.ones(N), FS, -THETA, (6000.0, 10000.0), TDC, 0, 1.0, 1.0)
    with pytest.raises(ValueError, match="monitored_cylinder"):
        F.envelope_features(np.ones(N), FS, THETA, (6000.0, 10000.0), TDC, 4, 1.0, 1.0)


def test_feature_quality_hand_computed():
    # y = 0 1 0 1 2: diffs + - + + -> |3 - 1| / 4 = 0.5 (Coble & Hines 2009 monotonicity).
    q = F.feature_quality(np.array([0.0, 1.0, 0.0, 1.0, 2.0]))
    assert q["monotonicity"] == pytest.approx(0.5)
    assert q["trendability"] == pytest.approx(np.corrcoef(np.arange(5), [0, 1, 0, 1, 2])[0, 1])
    # two trajectories 0->1 and 0->3: std(final) = 1, mean range = 2 -> exp(-1/2)
    q2 = F.feature_quality([np.array([0.0, 0.5, 1.0]), np.array([0.0, 2.0, 3.0])])
    assert q2["prognosability"] == pytest.approx(math.exp(-0.5))
    assert q2["monotonicity"] == 1.0 and q2["trendability"] == pytest.approx(
        np.mean([1.0, np.corrcoef([0, 1, 2], [0, 2, 3])[0, 1]])
    )
    # multi-feature trajectories give per-feature arrays; ragged lengths are allowed
    traj = [np.stack([np.arange(6.0), -np.arange(6.0)], axis=1), np.zeros((4, 2)) + [[1, 2]]]
    qm = F.feature_quality(traj)
    assert qm["monotonicity"].shape == (2,)
