"""Named, stable vibration feature vector for big-end knock, and feature quality.

:func:`envelope_features` turns one accelerometer record (with its tacho) into
the dict of :data:`FEATURE_NAMES`, units in :data:`FEATURE_UNITS`;
:func:`features_to_array` gives the float32 vector in that order. The names
and their order are part of the project's interface: append, never reorder.

The knock indicator used by the rest of the project is ``knock_ratio``: the
peak of the cycle-averaged squared envelope in the monitored cylinder's
crank-angle window over the mean of the other cylinders' window peaks.

References
----------
.. [1] R.B. Randall, J. Antoni, "Rolling element bearing diagnostics - a
   tutorial", Mech. Syst. Signal Process. 25 (2011) 485-520.
   doi:10.1016/j.ymssp.2010.07.017
.. [2] J.B. Coble, J.W. Hines, "Identifying optimal prognostic parameters from
   data: a genetic algorithms approach", Annual Conference of the PHM
   Society, 2009.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import scipy.fft as sfft
from numba import njit

from simulator._validation import check_range
from simulator.vibration.envelope import (
    _band_bins,
    _band_rms_from_spectrum,
    _check_band,
    _lowpass_fft,
    _resample_to_angle,
    _se_from_spectrum,
)

__all__ = [
    "FEATURE_NAMES",
    "FEATURE_UNITS",
    "FIXED_BANDS_HZ",
    "SES_ORDERS",
    "CYLINDER_WINDOW_DEG",
    "envelope_features",
    "features_to_array",
    "feature_quality",
]


FIXED_BANDS_HZ = ((800.0, 1600.0), (1600.0, 3200.0), (3200.0, 6400.0), (6400.0, 12800.0))
"""Fixed octave bands over the synthesised modal range, for ``band_rms_*`` [Hz]."""


SES_ORDERS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
"""Crank orders at which the squared envelope spectrum is reported [-]."""


CYLINDER_WINDOW_DEG = (-30.0, 150.0)
"""Each cylinder's crank-angle window relative to its firing TDC [deg]."""


N_CYL = 4


def _order_tag(o: float) -> str:
    return f"{o:g}".replace(".", "p")


FEATURE_NAMES: tuple[str, ...] = (
    "rms",
    "peak",
    "crest_factor",
    "kurtosis",
    "skewness",
    "impulse_factor",
    "shape_factor",
    "clearance_factor",
    "band_rms",
    *(f"band_rms_{int(a)}_{int(b)}" for a, b in FIXED_BANDS_HZ),
    *(f"ses_o{_order_tag(o)}" for o in SES_ORDERS),
    "hor",
    *(f"se_peak_cyl{i}" for i in range(N_CYL)),
    "knock_ratio",
    "se_kurtosis",
    "speed_rpm",
    "load_nm",
)
"""Feature names, in vector order (stable)."""


FEATURE_UNITS: dict[str, str] = {
    "rms": "m/s^2",
    "peak": "m/s^2",
    "crest_factor": "-",
    "kurtosis": "-",
    "skewness": "-",
    "impulse_factor": "-",
    "shape_factor": "-",
    "clearance_factor": "-",
    "band_rms": "m/s^2",
    **{f"band_rms_{int(a)}_{int(b)}": "m/s^2" for a, b in FIXED_BANDS_HZ},
    **{f"ses_o{_order_tag(o)}": "-" for o in SES_ORDERS},
    "hor": "-",
    **{f"se_peak_cyl{i}": "(m/s^2)^2" for i in range(N_CYL)},
    "knock_ratio": "-",
    "se_kurtosis": "-",
    "speed_rpm": "rpm",
    "load_nm": "N m",
}
"""Unit of each feature; ``-`` is dimensionless."""


_EPS = 1e-30


@lru_cache(maxsize=64)
def _window_masks(spc: int, tdc_deg: tuple, window: tuple) -> np.ndarray:
    ang = np.arange(spc) * (720.0 / spc)
    masks = np.zeros((len(tdc_deg), spc), dtype=bool)
    for c, t in enumerate(tdc_deg):
        d = (ang - t - window[0]) % 720.0
        masks[c] = d < (window[1] - window[0])
    masks.flags.writeable = False
    return masks


@njit(cache=True)
def _stats(x):
    """Mean, central moments 2-4, max |x|, mean |x| and mean sqrt|x| in two passes."""
    n = x.shape[0]
    s = 0.0
    for i in range(n):
        s += x[i]
    mu = s / n
    m2 = 0.0
    m3 = 0.0
    m4 = 0.0
    pk = 0.0
    sa = 0.0
    sq = 0.0
    for i in range(n):
        d = x[i] - mu
        d2 = d * d
        m2 += d2
        m3 += d2 * d
        m4 += d2 * d2
        a = abs(x[i])
        if a > pk:
            pk = a
        sa += a
        sq += math.sqrt(a)
    return mu, m2 / n, m3 / n, m4 / n, pk, sa / n, sq / n


def _moments(x: np.ndarray) -> tuple[float, float, float, float]:
    """Mean, variance, third and fourth central moments."""
    mu, m2, m3, m4, _, _, _ = _stats(np.ascontiguousarray(x, dtype=np.float64))
    return mu, m2, m3, m4


def envelope_features(
    x,
    fs: float,
    crank_angle_rad,
    band,
    cylinder_tdc_deg=(0.0, 180.0, 360.0, 540.0),
    monitored_cylinder: int = 0,
    speed_rpm: float = float("nan"),
    load_nm: float = float("nan"),
    samples_per_cycle: int = 512,
    *,
    window_deg: tuple = CYLINDER_WINDOW_DEG,
    return_profile: bool = False,
    spectrum=None,
):
    """Vibration features of one record, keyed by :data:`FEATURE_NAMES`.

    Raw-signal statistics (about the mean): ``rms`` = sqrt(mean x^2), ``peak``
    = max|x|, ``crest_factor`` = peak / rms, ``kurtosis`` = m4 / m2^2 (not
    excess; a sine gives 1.5, Gaussian noise 3), ``skewness`` = m3 / m2^1.5,
    ``impulse_factor`` = peak / mean|x|, ``shape_factor`` = rms / mean|x|,
    ``clearance_factor`` = peak / mean(sqrt|x|)^2. Band RMS by Parseval in the
    selected ``band`` and in :data:`FIXED_BANDS_HZ`. The squared envelope (SE)
    of ``band`` (:func:`simulator.vibration.envelope.squared_envelope`) is resampled to
    ``samples_per_cycle`` points per 720 deg after anti-alias filtering; over
    all complete cycles, ``ses_o*`` is its normalised order spectrum
    (``2 |DFT(SE - mean)| / (n mean SE)``) at :data:`SES_ORDERS`, ``hor`` the
    half-order ratio ``(SES(0.5) + SES(1) + SES(1.5)) / SES(2)``. The cycle
    average of the angle-domain SE gives ``se_peak_cyl{i}``: its maximum over
    cylinder ``i``'s window ``cylinder_tdc_deg[i] + window_deg``, and
    ``knock_ratio`` = the monitored cylinder's peak over the mean of the
    others'. ``se_kurtosis`` is the kurtosis (m4 / m2^2) of the time-domain SE.

    Parameters
    ----------
    x : array_like, shape (n,)
        Acceleration at uniform times ``k / fs`` [m/s^2].
    fs : float
        Sampling frequency [Hz].
    crank_angle_rad : array_like, shape (n,)
        Unwrapped crank angle of the monitored cylinder at each sample (0 at
        its firing TDC), strictly increasing [rad].
    band : tuple of float
        Demodulation band ``(f_lo, f_hi)``, fixed per unit [Hz].
    cylinder_tdc_deg : sequence of 4 float
        Firing TDC of each cylinder in the monitored cylinder's crank angle
        [deg], in ``[0, 720)``.
    monitored_cylinder : int
        Index into ``cylinder_tdc_deg`` of the monitored big-end's cylinder.
    speed_rpm : float
        Engine speed, passed through [rpm].
    load_nm : float
        Engine load, passed through [N m].
    samples_per_cycle : int
        Angle-domain samples per 720 deg.
    window_deg : tuple of float
        Window relative to each firing TDC [deg]; width at most 720.
    return_profile : bool
        Also return the cycle-averaged angle-domain SE the window peaks are read from.
    spectrum : array_like, shape (n // 2 + 1,), optional
        ``rfft(x)`` when the caller has it (:attr:`VibrationSignal.spectrum`); computed
        otherwise.

    Returns
    -------
    dict of str to float
        One entry per :data:`FEATURE_NAMES`, in that order.
    profile : ndarray (samples_per_cycle,)
        With ``return_profile``: the cycle-averaged SE at ``k 720 / samples_per_cycle``
        deg of the monitored cylinder's crank angle [(m/s^2)^2].
    """
    x = np.asarray(x, dtype=float)
    th = np.asarray(crank_angle_rad, dtype=float)
    if x.ndim != 1 or x.size < 64 or th.shape != x.shape:
        raise ValueError(
            f"x and crank_angle_rad must be 1-D of equal length >= 64, got {x.shape}, {th.shape}"
        )
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    band = _check_band(band, fs)
    tdc = tuple(float(v) % 720.0 for v in cylinder_tdc_deg)
    if len(tdc) != N_CYL:
        raise ValueError(f"cylinder_tdc_deg must hold {N_CYL} angles, got {len(tdc)}")
    mon = int(check_range("monitored_cylinder", monitored_cylinder, 0, N_CYL - 1))
    spc = int(check_range("samples_per_cycle", samples_per_cycle, 16, None))
    win = (float(window_deg[0]), float(window_deg[1]))
    if not 0 < win[1] - win[0] <= 720:
        raise ValueError(f"window_deg={window_deg!r}: need 0 < width <= 720 deg")
    n = x.size

    # ---- raw statistics ----
    mu, m2, m3, m4, peak, mean_abs, mean_sqrt = _stats(np.ascontiguousarray(x))
    rms = math.sqrt(m2 + mu * mu)
    out: dict[str, float] = {
        "rms": rms,
        "peak": peak,
        "crest_factor": peak / max(rms, _EPS),
        "kurtosis": m4 / max(m2 * m2, _EPS),
        "skewness": m3 / max(m2, _EPS) ** 1.5,
        "impulse_factor": peak / max(mean_abs, _EPS),
        "shape_factor": rms / max(mean_abs, _EPS),
        "clearance_factor": peak / max(mean_sqrt * mean_sqrt, _EPS),
    }

    # ---- band RMS ----
    if spectrum is None:
        spec = sfft.rfft(x)
    else:
        spec = np.asarray(spectrum)
        if spec.shape != (n // 2 + 1,):
            raise ValueError(f"spectrum must have shape ({n // 2 + 1},), got {spec.shape}")
    out["band_rms"] = _band_rms_from_spectrum(spec, n, fs, band)
    for a, b in FIXED_BANDS_HZ:
        out[f"band_rms_{int(a)}_{int(b)}"] = (
            _band_rms_from_spectrum(spec, n, fs, (a, min(b, fs / 2))) if a < fs / 2 else 0.0
        )

    # ---- squared envelope, time domain ----
    k_lo, k_hi = _band_bins(n, fs, band)
    se = _se_from_spectrum(spec, n, k_lo, k_hi)
    _, s2, _, s4 = _moments(se)
    se_kurt = s4 / max(s2 * s2, _EPS)

    # ---- angle domain: anti-alias (only if SE bandwidth exceeds the limit), resample ----
    dth_s = np.diff(th)
    if not np.all(dth_s > 0):
        raise ValueError("crank_angle_rad must be strictly increasing (a monotonic tacho)")
    dtheta = 4.0 * math.pi / spc
    cutoff = 0.8 * float(dth_s.min()) * fs / (2.0 * dtheta)  # [Hz]
    se_bandwidth = (k_hi - k_lo) * fs / n  # SE content lies within +/- this [Hz]
    se_f = _lowpass_fft(se, fs, cutoff) if se_bandwidth > cutoff else se
    _, se_ang = _resample_to_angle(se_f, th, spc, 4.0 * math.pi)
    n_cyc = se_ang.size // spc
    mean_se = float(se_ang.mean())
    ses_spec = np.abs(sfft.rfft(se_ang - mean_se)) * (2.0 / (se_ang.size * max(mean_se, _EPS)))
    ses = {}
    for o in SES_ORDERS:
        k = int(round(o * 2.0 * n_cyc))
        ses[o] = float(ses_spec[k]) if k < ses_spec.size else 0.0
        out[f"ses_o{_order_tag(o)}"] = ses[o]
    out["hor"] = (ses[0.5] + ses[1.0] + ses[1.5]) / max(ses[2.0], _EPS)

    # ---- cycle-averaged SE per cylinder window ----
    prof = se_ang.reshape(n_cyc, spc).mean(axis=0)
    masks = _window_masks(spc, tdc, win)
    peaks = [float(prof[mk].max()) if mk.any() else 0.0 for mk in masks]
    for i, pk in enumerate(peaks):
        out[f"se_peak_cyl{i}"] = pk
    others = [pk for i, pk in enumerate(peaks) if i != mon]
    out["knock_ratio"] = peaks[mon] / max(sum(others) / len(others), _EPS)
    out["se_kurtosis"] = se_kurt
    out["speed_rpm"] = float(speed_rpm)
    out["load_nm"] = float(load_nm)
    feats = {k: out[k] for k in FEATURE_NAMES}
    return (feats, prof) if return_profile else feats


def features_to_array(features: dict) -> np.ndarray:
    """The feature dict as a float32 vector in :data:`FEATURE_NAMES` order.

    Raises ``KeyError`` naming any missing feature.
    """
    missing = [k for k in FEATURE_NAMES if k not in features]
    if missing:
        raise KeyError(f"features missing: {missing}")
    return np.array([features[k] for k in FEATURE_NAMES], dtype=np.float32)


def _quality_1d(trajs: list[np.ndarray]) -> dict[str, float]:
    mono, trend = [], []
    for y in trajs:
        d = np.diff(y)
        mono.append(abs(int((d > 0).sum()) - int((d < 0).sum())) / (y.size - 1))
        tt = np.arange(y.size, dtype=float)
        sy = float(y.std())
        trend.append(0.0 if sy == 0 else float(np.corrcoef(tt, y)[0, 1]))
    finals = np.array([y[-1] for y in trajs])
    ranges = np.array([abs(y[-1] - y[0]) for y in trajs])
    mr = float(ranges.mean())
    prog = math.exp(-float(finals.std()) / mr) if mr > 0 else 0.0
    return {
        "monotonicity": float(np.mean(mono)),
        "trendability": float(np.mean(np.abs(trend))),
        "prognosability": prog,
    }


def feature_quality(values_over_time) -> dict:
    """Coble & Hines (2009) [2]_ suitability metrics of a prognostic parameter.

    For each trajectory ``y`` (one unit run to failure, ``n`` samples):
    monotonicity ``|#(dy > 0) - #(dy < 0)| / (n - 1)``; trendability, the
    absolute Pearson correlation of ``y`` with sample index. Both are averaged
    over trajectories. Prognosability over all trajectories:
    ``exp(-std(y_final) / mean|y_final - y_initial|)``. All lie in ``[0, 1]``;
    1 is best.

    Parameters
    ----------
    values_over_time : array_like or sequence of array_like
        One trajectory of shape (n,), a 2-D array (n_trajectories, n), or a
        list of trajectories of possibly different lengths (each >= 2).
        Trajectories of shape (n, n_features) give per-feature arrays.

    Returns
    -------
    dict
        ``monotonicity``, ``trendability``, ``prognosability``: floats, or
        arrays of shape (n_features,) for multi-feature trajectories.
    """
    if isinstance(values_over_time, np.ndarray) and values_over_time.ndim <= 2:
        trajs = [values_over_time] if values_over_time.ndim == 1 else list(values_over_time)
    elif isinstance(values_over_time, np.ndarray):
        trajs = list(values_over_time)
    else:
        seq = list(values_over_time)
        trajs = [seq] if seq and np.ndim(seq[0]) == 0 else seq
    trajs = [np.asarray(y, dtype=float) for y in trajs]
    if not trajs or any(y.shape[0] < 2 for y in trajs):
        raise ValueError("each trajectory needs at least 2 samples")
    nd = {y.ndim for y in trajs}
    if nd == {1}:
        return _quality_1d(trajs)
    if nd == {2} and len({y.shape[1] for y in trajs}) == 1:
        per = [_quality_1d([y[:, f] for y in trajs]) for f in range(trajs[0].shape[1])]
        return {k: np.array([p[k] for p in per]) for k in per[0]}
    raise ValueError("trajectories must all be 1-D, or all 2-D with the same number of features")
