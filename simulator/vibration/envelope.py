"""Envelope analysis, band selection and order tracking of vibration signals.

Signal-processing half of the vibration pipeline (see ``docs/vibration.md``):
band selection by spectral kurtosis / kurtogram, complex demodulation to the
squared envelope (SE), the squared envelope spectrum (SES), resampling to
uniform crank angle and synchronous (cycle) averaging.

Everything is plain numpy + scipy and works on 1-D float arrays; nothing here
knows about engines except the ``cycle_rad`` / ``cycle_orders`` defaults
(a four-stroke cycle is 720 deg, i.e. 2 crank revolutions).

References
----------
.. [1] J. Antoni, "The spectral kurtosis: a useful tool for characterising
   non-stationary signals", Mech. Syst. Signal Process. 20 (2006) 282-307.
   doi:10.1016/j.ymssp.2004.09.001
.. [2] J. Antoni, "Fast computation of the kurtogram for the detection of
   transient faults", Mech. Syst. Signal Process. 21 (2007) 108-124.
   doi:10.1016/j.ymssp.2005.12.002
.. [3] R.B. Randall, J. Antoni, "Rolling element bearing diagnostics - a
   tutorial", Mech. Syst. Signal Process. 25 (2011) 485-520.
   doi:10.1016/j.ymssp.2010.07.017
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from simulator._validation import check_range

__all__ = [
    "Kurtogram",
    "squared_envelope",
    "squared_envelope_spectrum",
    "band_rms",
    "spectral_kurtosis",
    "fast_kurtogram",
    "kurtogram_levels",
    "angular_resample",
    "order_spectrum",
    "squared_envelope_order_spectrum",
    "cycle_average",
    "fixed_modal_bands",
    "octave_bands",
]


FOUR_STROKE_CYCLE_RAD = 4.0 * math.pi
"""Crank angle of one four-stroke engine cycle (720 deg) [rad]."""


def _as_1d(name: str, x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"{name} must be a 1-D array with at least 2 samples, got shape {a.shape}")
    return a


def _check_band(band, fs: float) -> tuple[float, float]:
    try:
        f_lo, f_hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (f_lo, f_hi) [Hz], got {band!r}") from None
    nyq = fs / 2.0
    check_range("band[0] (f_lo)", f_lo, 0.0, nyq, unit="Hz")
    check_range("band[1] (f_hi)", f_hi, 0.0, nyq, unit="Hz")
    if not f_hi > f_lo:
        raise ValueError(
            f"band={band!r}: f_hi must exceed f_lo; allowed 0 <= f_lo < f_hi <= {nyq} Hz"
        )
    return f_lo, f_hi


def _band_bins(n: int, fs: float, band: tuple[float, float]) -> tuple[int, int]:
    """Inclusive-exclusive rfft bin range ``[k_lo, k_hi)`` of a one-sided band."""
    f_lo, f_hi = band
    df = fs / n
    k_lo = int(math.ceil(f_lo / df - 1e-9))
    k_hi = min(int(math.floor(f_hi / df + 1e-9)) + 1, n // 2 + 1)
    if k_hi <= k_lo:
        raise ValueError(
            f"band={band} Hz holds no DFT bin at resolution {df:.4g} Hz (n={n}, fs={fs} Hz)"
        )
    return k_lo, k_hi


def _se_from_spectrum(spec: np.ndarray, n: int, k_lo: int, k_hi: int) -> np.ndarray:
    """Squared envelope (length n) from the rfft ``spec`` of a length-n signal."""
    # the band shifted to baseband; ifft zero-pads it to n
    z_spec = 2.0 * np.asarray(spec[k_lo:k_hi], dtype=complex)
    # Bins strictly inside (0, n/2) carry half the power of a real sinusoid: the
    # factor 2 makes |z| the Hilbert envelope. DC and Nyquist bins are real and
    # must not be doubled.
    if k_lo == 0:
        z_spec[0] *= 0.5
    if n % 2 == 0 and k_hi == n // 2 + 1:
        z_spec[k_hi - k_lo - 1] *= 0.5
    z = sfft.ifft(z_spec, n)
    return z.real * z.real + z.imag * z.imag


def squared_envelope(x, fs: float, band) -> np.ndarray:
    """Squared envelope of ``x`` in a frequency band, by complex demodulation.

    The one-sided spectrum of ``x`` is kept in ``[f_lo, f_hi]``, shifted down
    by ``f_lo`` to baseband and inverse transformed to the complex envelope
    ``z(t)``, scaled so that ``|z|`` is the Hilbert envelope of the band-passed
    signal (a tone ``a cos(2 pi f t)`` in band gives ``|z| = a``). The squared
    envelope is ``SE = |z|^2`` (Randall & Antoni 2011 [3]_, sec. 3.2). The
    frequency shift does not change ``|z|``; it only keeps ``z`` at baseband.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal, e.g. acceleration [m/s^2].
    fs : float
        Sampling frequency [Hz].
    band : tuple of float
        ``(f_lo, f_hi)``, demodulation band [Hz], ``0 <= f_lo < f_hi <= fs/2``.

    Returns
    -------
    se : ndarray, shape (n,)
        Squared envelope, same length and sample times as ``x`` [unit of x squared].

    Notes
    -----
    The FFT filter is circular: a signal that is not periodic over its length
    shows edge effects over roughly ``1 / (f_hi - f_lo)`` seconds at both ends.
    """
    x = _as_1d("x", x)
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    band = _check_band(band, fs)
    n = x.size
    k_lo, k_hi = _band_bins(n, fs, band)
    return _se_from_spectrum(sfft.rfft(x), n, k_lo, k_hi)


def _normalised_se_spectrum(se: np.ndarray) -> np.ndarray:
    """One-sided amplitude spectrum of ``se - mean(se)`` divided by ``mean(se)``."""
    m = float(np.mean(se))
    if not m > 0.0:
        raise ValueError("squared envelope has non-positive mean; cannot normalise the SES")
    spec = np.abs(sfft.rfft(se - m)) * (2.0 / (se.size * m))
    spec[0] = 0.0
    return spec


def squared_envelope_spectrum(se, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Squared envelope spectrum normalised by the mean squared envelope.

    ``SES(alpha) = 2 |DFT(SE - mean SE)|(alpha) / (n mean SE)``: the one-sided
    amplitude of each cyclic component relative to the mean, so that
    ``SE = m (1 + a cos(2 pi alpha t))`` gives ``SES(alpha) = a``
    (Randall & Antoni 2011 [3]_, eq. 13, with this normalisation).

    Parameters
    ----------
    se : array_like, shape (n,)
        Squared envelope, e.g. from :func:`squared_envelope` [any unit].
    fs : float
        Sampling frequency of ``se`` [Hz].

    Returns
    -------
    freq_hz : ndarray, shape (n // 2 + 1,)
        Cyclic frequency [Hz].
    ses : ndarray, shape (n // 2 + 1,)
        Normalised SES [-]; ``ses[0]`` is 0 by construction.
    """
    se = _as_1d("se", se)
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    return sfft.rfftfreq(se.size, 1.0 / fs), _normalised_se_spectrum(se)


def band_rms(x, fs: float, band) -> float:
    """RMS of ``x`` restricted to a one-sided frequency band (Parseval).

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal [unit of x].
    fs : float
        Sampling frequency [Hz].
    band : tuple of float
        ``(f_lo, f_hi)`` [Hz].

    Returns
    -------
    float
        RMS of the band-passed signal [unit of x].
    """
    x = _as_1d("x", x)
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    band = _check_band(band, fs)
    return _band_rms_from_spectrum(sfft.rfft(x), x.size, fs, band)


def _band_rms_from_spectrum(spec: np.ndarray, n: int, fs: float, band) -> float:
    k_lo, k_hi = _band_bins(n, fs, band)
    p = np.abs(spec[k_lo:k_hi]) ** 2
    w = np.full(p.size, 2.0)
    if k_lo == 0:
        w[0] = 1.0
    if n % 2 == 0 and k_hi == n // 2 + 1:
        w[-1] = 1.0
    return float(np.sqrt((w * p).sum()) / n)


def spectral_kurtosis(x, fs: float, nperseg: int = 256) -> tuple[np.ndarray, np.ndarray]:
    """Spectral kurtosis by the short-time Fourier transform (Antoni 2006 [1]_).

    ``SK(f) = <|X(t, f)|^4> / <|X(t, f)|^2>^2 - 2`` over the STFT frames
    (Hann window, 75 % overlap). Stationary Gaussian noise gives ``SK = 0``;
    a band carrying repetitive transients gives ``SK > 0``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal [any unit].
    fs : float
        Sampling frequency [Hz].
    nperseg : int
        STFT window length [samples], ``>= 8`` and ``<= n``.

    Returns
    -------
    freq_hz : ndarray, shape (nperseg // 2 + 1,)
        Frequency [Hz].
    sk : ndarray, shape (nperseg // 2 + 1,)
        Spectral kurtosis [-].
    """
    x = _as_1d("x", x)
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    nperseg = int(check_range("nperseg", nperseg, 8, x.size))
    hop = max(nperseg // 4, 1)
    frames = np.lib.stride_tricks.sliding_window_view(x, nperseg)[::hop]
    win = np.hanning(nperseg + 2)[1:-1]
    spec = sfft.rfft((frames - frames.mean(axis=1, keepdims=True)) * win, axis=1)
    p = spec.real**2 + spec.imag**2
    m2 = p.mean(axis=0)
    m4 = (p * p).mean(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sk = np.where(m2 > 0, m4 / np.where(m2 > 0, m2, 1.0) ** 2 - 2.0, 0.0)
    return sfft.rfftfreq(nperseg, 1.0 / fs), sk


@dataclass(frozen=True, eq=False)
class Kurtogram:
    """Result of :func:`fast_kurtogram`.

    Attributes
    ----------
    levels : ndarray, shape (n_levels,)
        Decomposition level ``log2(n_bands)`` of each row: 0, 1, 1.6, 2, 2.6, ... [-].
    n_bands : ndarray of int, shape (n_levels,)
        Number of equal bands covering ``[0, fs/2]`` at each level.
    band_edges_hz : tuple of ndarray
        Per level, the ``n_bands + 1`` band edges [Hz].
    band_centres_hz : tuple of ndarray
        Per level, the ``n_bands`` band centres [Hz].
    band_kurtosis : tuple of ndarray
        Per level, the kurtosis of each band's complex envelope [-].
    kurtosis_map : ndarray, shape (n_levels, n_fine)
        ``band_kurtosis`` stretched onto a common grid of ``n_fine`` equal
        frequency cells (for plotting, as in Antoni 2007 [2]_ fig. 4) [-].
    map_freq_hz : ndarray, shape (n_fine,)
        Centre frequency of each cell of ``kurtosis_map`` [Hz].
    best_band : tuple of float
        ``(f_lo, f_hi)`` of the band of maximum kurtosis [Hz].
    best_level : float
        Level of that band [-].
    best_kurtosis : float
        Its kurtosis [-].
    fs : float
        Sampling frequency of the analysed signal [Hz].
    """

    levels: np.ndarray
    n_bands: np.ndarray
    band_edges_hz: tuple
    band_centres_hz: tuple
    band_kurtosis: tuple
    kurtosis_map: np.ndarray
    map_freq_hz: np.ndarray
    best_band: tuple
    best_level: float
    best_kurtosis: float
    fs: float


def kurtogram_levels(nlevel: int) -> list[tuple[float, int]]:
    """Levels and band counts of the 1/3-binary tree (Antoni 2007 [2]_, fig. 3).

    Level ``k`` splits ``[0, fs/2]`` into ``2**k`` bands; the intermediate level
    ``k + log2(3) - 1`` ("k.6") into ``3 * 2**(k-1)`` bands.

    Parameters
    ----------
    nlevel : int
        Deepest binary level, ``>= 1``.

    Returns
    -------
    list of (level, n_bands)
        E.g. ``nlevel=2`` gives ``[(0, 1), (1, 2), (1.585, 3), (2, 4)]``.
    """
    out: list[tuple[float, int]] = [(0.0, 1)]
    for k in range(1, nlevel + 1):
        out.append((float(k), 2**k))
        if k < nlevel:
            nb = 3 * 2 ** (k - 1)
            out.append((math.log2(nb), nb))
    return out


def fast_kurtogram(x, fs: float, nlevel: int = 4) -> Kurtogram:
    """Kurtogram on the 1/3-binary band tree, to pick a demodulation band.

    For each level of the tree of :func:`kurtogram_levels` the band
    ``[0, fs/2]`` is cut into equal bands; the complex envelope ``c`` of each
    band is obtained from the signal's DFT (bins of the band, inverse DFT of
    just those bins, i.e. critically decimated as in the paper's filter tree)
    and its kurtosis ``K = <|c|^4> / <|c|^2>^2 - 2`` is the spectral-kurtosis
    estimate of that band (Antoni 2006 [1]_ eq. 15 for complex signals;
    Antoni 2007 [2]_ eq. 5). Circular complex Gaussian noise gives ``K = 0``.

    Deviation from Antoni 2007: the paper builds the bands with a tree of
    quasi-analytic FIR filters (``h0``, ``h1`` and the 3-band split) and
    decimation; here the bands are ideal DFT-domain filters on the same tree,
    which has the same cost order (one FFT per level of total length ``n``)
    and no filter-transition leakage between neighbouring bands.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal [any unit]; its mean is removed.
    fs : float
        Sampling frequency [Hz].
    nlevel : int
        Deepest binary level, ``1 <= nlevel <= 10``; band width at that level
        is ``fs / 2**(nlevel + 1)`` (1.6 kHz for nlevel=4 at 51.2 kHz).

    Returns
    -------
    Kurtogram
        Map, per-level bands and the band of maximum kurtosis. Ties go to the
        coarser level and lower frequency.
    """
    x = _as_1d("x", x)
    fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
    nlevel = int(check_range("nlevel", nlevel, 1, 10))
    n = x.size
    if n < 16 * 2**nlevel:
        raise ValueError(
            f"x has {n} samples; nlevel={nlevel} needs at least {16 * 2**nlevel} "
            "(16 samples per finest band)"
        )
    spec = sfft.rfft(x - x.mean())
    nyq_bin = n // 2  # index of fs/2 (or the last bin below it when n is odd)
    tree = kurtogram_levels(nlevel)
    n_fine = 3 * 2**nlevel
    levels, nbs, edges_all, centres_all, kurt_all = [], [], [], [], []
    kmap = np.empty((len(tree), n_fine))
    best = (-np.inf, 0.0, (0.0, fs / 2))
    for row, (lev, nb) in enumerate(tree):
        edges_bins = np.round(np.linspace(0, nyq_bin + 1, nb + 1)).astype(int)
        kurt = np.empty(nb)
        for b in range(nb):
            c = sfft.ifft(spec[edges_bins[b] : edges_bins[b + 1]])
            p = c.real * c.real + c.imag * c.imag
            m2 = p.mean()
            kurt[b] = (p * p).mean() / m2**2 - 2.0 if m2 > 0 else 0.0
        edges_hz = np.linspace(0.0, fs / 2, nb + 1)
        levels.append(lev)
        nbs.append(nb)
        edges_all.append(edges_hz)
        centres_all.append(0.5 * (edges_hz[:-1] + edges_hz[1:]))
        kurt_all.append(kurt)
        kmap[row] = np.repeat(kurt, n_fine // nb)
        b_best = int(np.argmax(kurt))
        if kurt[b_best] > best[0]:
            best = (
                float(kurt[b_best]),
                lev,
                (float(edges_hz[b_best]), float(edges_hz[b_best + 1])),
            )
    return Kurtogram(
        levels=np.asarray(levels),
        n_bands=np.asarray(nbs),
        band_edges_hz=tuple(edges_all),
        band_centres_hz=tuple(centres_all),
        band_kurtosis=tuple(kurt_all),
        kurtosis_map=kmap,
        map_freq_hz=(np.arange(n_fine) + 0.5) * (fs / 2 / n_fine),
        best_band=best[2],
        best_level=float(best[1]),
        best_kurtosis=best[0],
        fs=fs,
    )


def octave_bands(f_lo: float = 800.0, f_hi: float = 12800.0) -> tuple[tuple[float, float], ...]:
    """Consecutive octave bands ``(f, 2 f)`` from ``f_lo`` up to ``f_hi`` [Hz]."""
    f_lo = check_range("f_lo", f_lo, 0.0, None, lo_open=True, unit="Hz")
    f_hi = check_range("f_hi", f_hi, 2 * f_lo, None, unit="Hz")
    out = []
    f = f_lo
    while 2 * f <= f_hi * (1 + 1e-12):
        out.append((f, 2 * f))
        f *= 2
    return tuple(out)


def fixed_modal_bands(
    structure_or_freqs,
    zeta=None,
    *,
    half_widths: float = 5.0,
    fs: float | None = None,
    min_width_hz: float = 400.0,
) -> tuple[tuple[float, float], ...]:
    """Fixed demodulation bands centred on the structural modes.

    Each band is ``f_r +/- max(half_widths * zeta_r * f_r, min_width_hz / 2)``,
    i.e. several half-power half-bandwidths (``zeta f_r``) either side of the
    mode, so that most of the resonant energy is inside. Overlapping bands are
    merged.

    Parameters
    ----------
    structure_or_freqs : Structure or array_like
        An object with attributes ``freq_hz`` and ``zeta`` (e.g.
        :class:`simulator.vibration.structure.Structure`), or the natural frequencies [Hz].
    zeta : array_like, optional
        Modal damping ratios [-]; required when frequencies are given.
    half_widths : float
        Half width of each band in multiples of ``zeta_r f_r`` [-].
    fs : float, optional
        Sampling frequency [Hz]; bands are clipped to ``fs/2``.
    min_width_hz : float
        Minimum band width [Hz].

    Returns
    -------
    tuple of (f_lo, f_hi)
        Bands in increasing frequency [Hz].
    """
    if hasattr(structure_or_freqs, "freq_hz"):
        f = np.asarray(structure_or_freqs.freq_hz, dtype=float)
        z = np.asarray(structure_or_freqs.zeta, dtype=float)
    else:
        if zeta is None:
            raise ValueError("zeta is required when natural frequencies are given")
        f = np.atleast_1d(np.asarray(structure_or_freqs, dtype=float))
        z = np.broadcast_to(np.asarray(zeta, dtype=float), f.shape)
    half_widths = check_range("half_widths", half_widths, 0.0, None, lo_open=True)
    hw = np.maximum(half_widths * z * f, min_width_hz / 2)
    order = np.argsort(f)
    lo = np.maximum(f[order] - hw[order], 0.0)
    hi = f[order] + hw[order]
    if fs is not None:
        hi = np.minimum(hi, fs / 2)
    merged: list[list[float]] = []
    for a, b in zip(lo, hi, strict=True):
        if b <= a:
            continue
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], float(b))
        else:
            merged.append([float(a), float(b)])
    return tuple((a, b) for a, b in merged)


def _lowpass_fft(x: np.ndarray, fs: float, cutoff: float) -> np.ndarray:
    """Zero-phase FFT low-pass with a raised-cosine roll-off from 0.85 to 1.0 cutoff."""
    n = x.size
    spec = sfft.rfft(x)
    f = sfft.rfftfreq(n, 1.0 / fs)
    f0 = 0.85 * cutoff
    gain = np.ones_like(f)
    roll = (f > f0) & (f < cutoff)
    gain[roll] = 0.5 * (1.0 + np.cos(np.pi * (f[roll] - f0) / (cutoff - f0)))
    gain[f >= cutoff] = 0.0
    return sfft.irfft(spec * gain, n)


def angular_resample(
    x,
    t,
    crank_angle_rad,
    samples_per_cycle: int = 512,
    cycle_rad: float = FOUR_STROKE_CYCLE_RAD,
    *,
    anti_alias: float = 0.8,
) -> tuple[np.ndarray, np.ndarray]:
    """Resample a uniformly time-sampled signal to uniform crank angle.

    The output grid is ``samples_per_cycle`` points per cycle, starting at the
    first cycle boundary (multiple of ``cycle_rad``) at or after the first
    tacho angle and covering every complete cycle in the record. Before
    interpolating, ``x`` is low-pass filtered (zero-phase FFT filter) below
    ``anti_alias`` times the lowest instantaneous Nyquist frequency of the
    angle grid, ``omega_min / (2 dtheta)`` with ``dtheta = cycle_rad /
    samples_per_cycle``; then it is linearly interpolated at the times where
    the (linearly interpolated) tacho reaches each grid angle (computed order
    tracking, Randall & Antoni 2011 [3]_ sec. 2.2).

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal sampled at uniform times [any unit].
    t : array_like, shape (n,)
        Uniform sample times [s].
    crank_angle_rad : array_like, shape (n,)
        Unwrapped crank angle at each sample, strictly increasing [rad].
    samples_per_cycle : int
        Angle samples per cycle, ``>= 8``.
    cycle_rad : float
        Angle of one cycle [rad]; 4 pi for a four-stroke engine cycle.
    anti_alias : float
        Low-pass cut-off as a fraction of the lowest angle-grid Nyquist
        frequency, in ``(0, 1]`` [-].

    Returns
    -------
    angle_rad : ndarray, shape (n_cycles * samples_per_cycle,)
        Uniform crank-angle grid [rad].
    x_angle : ndarray, same shape
        Signal at those angles [unit of x].

    Notes
    -----
    The FFT low-pass is circular, so a record that is not periodic shows edge
    effects of a few output samples at both ends.
    """
    x = _as_1d("x", x)
    t = _as_1d("t", t)
    th = _as_1d("crank_angle_rad", crank_angle_rad)
    if not (x.size == t.size == th.size):
        raise ValueError(
            f"x, t and crank_angle_rad must have the same length, got {x.size}, {t.size}, {th.size}"
        )
    spc = int(check_range("samples_per_cycle", samples_per_cycle, 8, None))
    cycle_rad = check_range("cycle_rad", cycle_rad, 0.0, None, lo_open=True, unit="rad")
    anti_alias = check_range("anti_alias", anti_alias, 0.0, 1.0, lo_open=True)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise ValueError("t must be increasing")
    dth_s = np.diff(th)
    if not np.all(dth_s > 0):
        raise ValueError("crank_angle_rad must be strictly increasing (a monotonic tacho)")
    fs = 1.0 / dt
    dtheta = cycle_rad / spc
    omega_min = float(dth_s.min()) / dt
    # omega / dtheta is the angle-grid sample rate [samples/s]; half of it is its Nyquist [Hz]
    cutoff = anti_alias * omega_min / (2.0 * dtheta)
    xf = _lowpass_fft(x, fs, cutoff) if cutoff < fs / 2 else x
    return _resample_to_angle(xf, th, spc, cycle_rad)


def _resample_to_angle(xf, th, spc, cycle_rad):
    dtheta = cycle_rad / spc
    first = math.ceil(th[0] / cycle_rad - 1e-9) * cycle_rad
    n_cyc = int(math.floor((th[-1] - first) / cycle_rad + 1.0 / spc + 1e-9))
    if n_cyc < 1:
        raise ValueError("the record holds no complete cycle of crank angle")
    angle = first + np.arange(n_cyc * spc) * dtheta
    return angle, np.interp(angle, th, xf)


def order_spectrum(
    x_angle, samples_per_cycle: int, cycle_orders: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of an angle-domain signal, in crank orders.

    Parameters
    ----------
    x_angle : array_like, shape (n,)
        Signal on a uniform crank-angle grid covering whole cycles [any unit].
    samples_per_cycle : int
        Samples per cycle.
    cycle_orders : float
        Crank revolutions per cycle; 2 for a four-stroke engine, so that the
        engine-cycle rate is order 0.5 [-].

    Returns
    -------
    orders : ndarray, shape (n // 2 + 1,)
        Order (events per crank revolution) of each bin [-]; resolution
        ``1 / (n_cycles * cycle_orders)``.
    amplitude : ndarray, shape (n // 2 + 1,)
        Amplitude ``2 |DFT| / n`` (``|DFT| / n`` at order 0) [unit of x].
    """
    xa = _as_1d("x_angle", x_angle)
    spc = int(check_range("samples_per_cycle", samples_per_cycle, 2, None))
    cycle_orders = check_range("cycle_orders", cycle_orders, 0.0, None, lo_open=True)
    n = xa.size
    amp = np.abs(sfft.rfft(xa)) * (2.0 / n)
    amp[0] *= 0.5
    if n % 2 == 0:
        amp[-1] *= 0.5
    orders = np.arange(amp.size) * (spc / (n * cycle_orders))
    return orders, amp


def squared_envelope_order_spectrum(
    se_angle, samples_per_cycle: int, cycle_orders: float = 2.0
) -> tuple[np.ndarray, np.ndarray]:
    """SES in crank orders, normalised as in :func:`squared_envelope_spectrum`.

    Parameters
    ----------
    se_angle : array_like, shape (n,)
        Squared envelope on a uniform crank-angle grid of whole cycles [any unit].
    samples_per_cycle : int
        Samples per cycle.
    cycle_orders : float
        Crank revolutions per cycle [-].

    Returns
    -------
    orders : ndarray
        Order of each bin [-].
    ses : ndarray
        ``2 |DFT(SE - mean SE)| / (n mean SE)`` [-].
    """
    se = _as_1d("se_angle", se_angle)
    spc = int(check_range("samples_per_cycle", samples_per_cycle, 2, None))
    cycle_orders = check_range("cycle_orders", cycle_orders, 0.0, None, lo_open=True)
    ses = _normalised_se_spectrum(se)
    return np.arange(ses.size) * (spc / (se.size * cycle_orders)), ses


def cycle_average(x_angle, samples_per_cycle: int) -> np.ndarray:
    """Synchronous average over complete cycles of an angle-domain signal.

    Parameters
    ----------
    x_angle : array_like, shape (n_cycles * samples_per_cycle,)
        Signal on a uniform crank-angle grid starting at a cycle boundary.
    samples_per_cycle : int
        Samples per cycle.

    Returns
    -------
    ndarray, shape (samples_per_cycle,)
        Mean over cycles [unit of x].
    """
    xa = _as_1d("x_angle", x_angle)
    spc = int(check_range("samples_per_cycle", samples_per_cycle, 1, None))
    if xa.size % spc:
        raise ValueError(
            f"x_angle has {xa.size} samples, not a whole number of cycles of {spc} samples"
        )
    return xa.reshape(-1, spc).mean(axis=0)
