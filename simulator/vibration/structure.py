"""The SYNTHESISED engine-block structure and the maskers of the vibration model.

A SYNTHESISED structural model: the seed study's source (its ref. [17]) used
measured frequency response functions of a Toyota 3SFE block, which are not
available. The block accelerance at the accelerometer is a sum of damped modes
with shared poles and one residue set per force input path (Randall 2011 [1]_
ch. 3; Ewins 2000 [2]_ eq. 2.72 in accelerance form)::

    H_p(w) = -w^2 sum_r A_pr / (w_r^2 - w^2 + 2 j zeta_r w_r w)    [m/s^2/N]

Paths (:data:`PATHS`): the monitored big-end film force on the crank pin
(``Fx``, ``Fy``), each cylinder's gas force, piston slap and valve seating.
:class:`MaskerParams` holds the maskers (combustion, its cycle-to-cycle variation and
broadband bursts, cylinder imbalance, piston slap, valve seating, speed fluctuation,
measurement noise) that make detection non-trivial. The time-domain twin
(:meth:`Structure.filter_time_domain`, impulse-invariant biquads) is kept for tests.

References
----------
.. [1] R.B. Randall, "Vibration-based Condition Monitoring", Wiley, 2011.
.. [2] D.J. Ewins, "Modal Testing: Theory, Practice and Application", 2nd ed.,
   Research Studies Press, 2000.
.. [3] L.B. Jackson, "A correction to impulse invariance", IEEE Signal
   Process. Lett. 7 (2000) 273-275. doi:10.1109/97.870677
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft
from scipy import signal as ssig

from simulator._validation import check_finite_array, check_range

__all__ = [
    "PATHS",
    "Structure",
    "MaskerParams",
]


PATHS = ("bearing_x", "bearing_y", "gas_0", "gas_1", "gas_2", "gas_3", "slap", "valve")
"""Force input paths, in the row order of :attr:`Structure.residues`."""


N_CYL = 4
"""Number of cylinders (four-cylinder in-line engine, firing order 1-3-4-2)."""


CYCLE_RAD = 4.0 * math.pi
"""Crank angle of one four-stroke cycle (720 deg) [rad]."""


_NOMINAL_SEED = 0x35FE  # fixed seed of the nominal (synthesised) residue pattern


_PATH_SCALE = np.array([0.3, 0.3, 0.25, 0.25, 0.25, 0.25, 1.0, 0.6])
"""Relative residue scale per path group (bearing, gas, slap, valve) [-]; synthesised."""


_RESIDUE_SCALE = 0.02
"""Typical modal residue magnitude [1/kg]: 50 kg effective modal mass; synthesised."""


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Structure:
    """Modal model of the engine block seen from one accelerometer.

    All values are SYNTHESISED (plausible for a 2 l four-cylinder block, see
    ``docs/vibration.md``), not measured.

    Parameters
    ----------
    freq_hz : array_like, shape (n_modes,)
        Undamped natural frequencies ``w_r / 2 pi``, 8-15 modes in
        ``(0, 25000)`` [Hz].
    zeta : array_like, shape (n_modes,)
        Modal damping ratios in ``(0, 0.2]`` [-] (engine blocks: 1-5 %).
    residues : array_like, shape (len(PATHS), n_modes)
        Modal residues ``A_pr`` of each path [1/kg] (accelerance per force;
        the high-frequency limit of ``H_p`` is ``sum_r A_pr``).
    cylinder_gain : array_like, shape (4,)
        Per-unit multiplier of each cylinder's pressure rise (cylinder-to-
        cylinder imbalance, 5-15 % spread) in ``[0.5, 1.5]`` [-].
    """

    freq_hz: np.ndarray
    zeta: np.ndarray
    residues: np.ndarray
    cylinder_gain: np.ndarray = field(default_factory=lambda: np.ones(N_CYL))
    _cache: OrderedDict = field(default_factory=OrderedDict, init=False, repr=False)

    def __post_init__(self):
        f = _readonly(self.freq_hz)
        z = _readonly(self.zeta)
        a = _readonly(self.residues)
        g = _readonly(self.cylinder_gain)
        if f.ndim != 1 or not 1 <= f.size <= 40:
            raise ValueError(f"freq_hz must be 1-D with 1-40 modes, got shape {f.shape}")
        for i, v in enumerate(f):
            check_range(f"freq_hz[{i}]", v, 0.0, 25000.0, lo_open=True, unit="Hz")
        if z.shape != f.shape:
            raise ValueError(f"zeta must have shape {f.shape}, got {z.shape}")
        for i, v in enumerate(z):
            check_range(f"zeta[{i}]", v, 0.0, 0.2, lo_open=True)
        if a.shape != (len(PATHS), f.size):
            raise ValueError(f"residues must have shape {(len(PATHS), f.size)}, got {a.shape}")
        check_finite_array("residues", a)
        if g.shape != (N_CYL,):
            raise ValueError(f"cylinder_gain must have shape ({N_CYL},), got {g.shape}")
        for i, v in enumerate(g):
            check_range(f"cylinder_gain[{i}]", v, 0.5, 1.5)
        for name, v in (("freq_hz", f), ("zeta", z), ("residues", a), ("cylinder_gain", g)):
            object.__setattr__(self, name, v)

    @property
    def n_modes(self) -> int:
        return int(self.freq_hz.size)

    # ---------------------------------------------------------------- constructors
    @classmethod
    def nominal(cls, n_modes: int = 12) -> Structure:
        """The reference unit: ``n_modes`` modes log-uniform over 0.8-12 kHz.

        Frequencies are log-spaced with a fixed +/-4 % irregularity, damping
        rises from 1.5 % to 4 % with frequency, residues have log-normal
        magnitudes (sigma 0.5) about ``0.02 / kg`` times a path scale (bearing
        0.3, gas 0.25, slap 1, valve 0.6) and random sign (positive on
        ``bearing_y``), all drawn from a fixed seed: synthesised, deterministic.

        Parameters
        ----------
        n_modes : int
            Number of modes, 8-15.
        """
        n_modes = int(check_range("n_modes", n_modes, 8, 15))
        r = np.random.default_rng(_NOMINAL_SEED)
        f = np.geomspace(800.0, 12000.0, n_modes) * (1.0 + 0.04 * r.uniform(-1, 1, n_modes))
        f = np.clip(f, 800.0, 12000.0)
        zeta = np.linspace(0.015, 0.04, n_modes)
        mag = _RESIDUE_SCALE * np.exp(0.5 * r.standard_normal((len(PATHS), n_modes)))
        sign = np.where(r.uniform(size=(len(PATHS), n_modes)) < 0.5, -1.0, 1.0)
        sign[1] = 1.0  # the bearing Fy path is taken as the "point-like" path: positive residues
        res = mag * sign * _PATH_SCALE[:, None]
        return cls(
            freq_hz=f, zeta=zeta, residues=res, cylinder_gain=np.array([1.06, 0.91, 1.12, 0.91])
        )

    @classmethod
    def sample(
        cls,
        rng: np.random.Generator,
        variation: float = 0.1,
        base: Structure | None = None,
        imbalance: tuple[float, float] = (0.05, 0.15),
    ) -> Structure:
        """Draw one engine unit: the nominal structure with per-unit variation.

        Natural frequencies scale by ``exp(N(0, variation / 3))``, damping by
        ``exp(N(0, variation * 2))`` (clipped to 1-5 %), residues by
        ``exp(N(0, variation * 3))``; cylinder imbalance is drawn with a spread
        (std) uniform in ``imbalance``.

        Parameters
        ----------
        rng : numpy.random.Generator
            Source of all randomness.
        variation : float
            Unit-to-unit variation scale, in ``[0, 1]`` [-].
        base : Structure, optional
            Unit to vary; :meth:`nominal` if omitted.
        imbalance : tuple of float
            Range of the cylinder-to-cylinder pressure spread (std) [-].
        """
        variation = check_range("variation", variation, 0.0, 1.0)
        lo = check_range("imbalance[0]", imbalance[0], 0.0, 0.3)
        hi = check_range("imbalance[1]", imbalance[1], lo, 0.3)
        b = base if base is not None else cls.nominal()
        n = b.n_modes
        f = np.clip(b.freq_hz * np.exp(rng.normal(0.0, variation / 3, n)), 100.0, 24000.0)
        z = np.clip(b.zeta * np.exp(rng.normal(0.0, 2 * variation, n)), 0.01, 0.05)
        a = b.residues * np.exp(rng.normal(0.0, 3 * variation, b.residues.shape))
        spread = rng.uniform(lo, hi)
        d = rng.standard_normal(N_CYL)
        d -= d.mean()
        d *= spread / max(float(d.std()), 1e-12)
        g = np.clip(1.0 + d, 0.5, 1.5)
        return cls(freq_hz=f, zeta=z, residues=a, cylinder_gain=g)

    # ---------------------------------------------------------------- FRFs
    def accelerance(self, freq_hz, path: int | str | None = None) -> np.ndarray:
        """Analytic accelerance ``H_p(w)`` at the given frequencies.

        Parameters
        ----------
        freq_hz : array_like
            Frequencies [Hz].
        path : int or str, optional
            One path (index or name in :data:`PATHS`); all paths if omitted.

        Returns
        -------
        ndarray of complex
            Shape ``freq.shape`` for one path, else ``(len(PATHS),) + freq.shape``
            [m/s^2/N].
        """
        w = 2 * np.pi * np.asarray(freq_hz, dtype=float)
        wr = 2 * np.pi * self.freq_hz
        # modal factor -w^2 / (w_r^2 - w^2 + 2 j zeta w_r w), shape (n_modes, ...)
        wv = w[None, ...]
        shape = (-1,) + (1,) * w.ndim
        den = (wr**2).reshape(shape) - wv**2 + 2j * (self.zeta * wr).reshape(shape) * wv
        modal = -(wv**2) / den
        a = self.residues if path is None else self.residues[_path_index(path)][None, :]
        h = np.tensordot(a, modal, axes=(1, 0))
        return h if path is None else h[0]

    def frf_bins(self, n: int, fs: float, antialias_hz: float | None = None) -> np.ndarray:
        """Accelerance of every path at the rfft bins of an ``n``-point record (cached).

        Parameters
        ----------
        n : int
            Record length [samples].
        fs : float
            Sampling frequency [Hz].
        antialias_hz : float, optional
            Corner of the measurement chain's anti-alias filter, modelled as the
            magnitude ``1 / sqrt(1 + (f / f_c)^16)`` of an 8th-order Butterworth
            low-pass (zero phase) [Hz]; none if omitted.

        Returns
        -------
        ndarray of complex, shape (len(PATHS), n // 2 + 1)
            [m/s^2/N]; read-only, cached per ``(n, fs, antialias_hz)`` (at most 16 entries).
        """
        key = (int(n), float(fs), None if antialias_hz is None else float(antialias_hz))
        h = self._cache.get(key)
        if h is None:
            f = sfft.rfftfreq(key[0], 1.0 / key[1])
            h = self.accelerance(f)
            if antialias_hz is not None:
                h *= 1.0 / np.sqrt(1.0 + (f / antialias_hz) ** 16)
            h.flags.writeable = False
            self._cache[key] = h
            while len(self._cache) > 16:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(key)
        return h

    def impulse_invariant_modes(self, fs: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-mode impulse-invariant biquads of ``s^2 / (s^2 + 2 zeta w_r s + w_r^2)``.

        The mode is split into its direct term 1 and the strictly proper rest
        ``G(s)``; ``G`` is discretised by impulse invariance, ``T g(nT)``, with
        the half-sample correction at ``t = 0`` for its jump ``g(0+) = -2 zeta
        w_r`` (Jackson 2000 [3]_). Path ``p`` is ``sum_r A_pr`` times mode ``r``.

        Parameters
        ----------
        fs : float
            Sampling frequency [Hz].

        Returns
        -------
        b, a : ndarray, shape (n_modes, 3)
            Numerator and denominator of each mode, in ``z^-1``.
        """
        fs = check_range("fs", fs, 0.0, None, lo_open=True, unit="Hz")
        t = 1.0 / fs
        wr = 2 * np.pi * self.freq_hz
        wd = wr * np.sqrt(1.0 - self.zeta**2)
        p = -self.zeta * wr + 1j * wd
        c = -(2 * self.zeta * wr * p + wr**2) / (2j * wd)  # residue of G at p
        zp = np.exp(p * t)
        a = np.stack([np.ones_like(wr), -2 * zp.real, np.abs(zp) ** 2], axis=1)
        g0 = 2 * c.real  # g(0+) = -2 zeta w_r
        b = (1.0 - t * g0 / 2)[:, None] * a
        b[:, 0] += t * 2 * c.real
        b[:, 1] += -t * 2 * (c * np.conj(zp)).real
        return b, a

    def impulse_invariant_frf(self, freq_hz, fs: float, path: int | str) -> np.ndarray:
        """Frequency response of the impulse-invariant discretisation of one path.

        Returns
        -------
        ndarray of complex
            ``H_d(exp(j w / fs))`` at ``freq_hz`` [m/s^2/N].
        """
        b, a = self.impulse_invariant_modes(fs)
        zi = np.exp(-2j * np.pi * np.asarray(freq_hz, dtype=float) / fs)
        num = b[:, 0:1] + b[:, 1:2] * zi + b[:, 2:3] * zi**2
        den = a[:, 0:1] + a[:, 1:2] * zi + a[:, 2:3] * zi**2
        return self.residues[_path_index(path)] @ (num / den)

    def filter_time_domain(self, forces, fs: float) -> np.ndarray:
        """Time-domain twin of the FFT filter: impulse-invariant biquads, zero initial state.

        Parameters
        ----------
        forces : array_like, shape (len(PATHS), n)
            Force of each path at uniform samples [N].
        fs : float
            Sampling frequency [Hz].

        Returns
        -------
        ndarray, shape (n,)
            Acceleration [m/s^2].
        """
        f = np.asarray(forces, dtype=float)
        if f.ndim != 2 or f.shape[0] != len(PATHS):
            raise ValueError(f"forces must have shape ({len(PATHS)}, n), got {f.shape}")
        b, a = self.impulse_invariant_modes(fs)
        modal_in = self.residues.T @ f  # (n_modes, n): each mode's summed modal force
        return sum(ssig.lfilter(b[r], a[r], modal_in[r]) for r in range(self.n_modes))


def _path_index(path: int | str) -> int:
    if isinstance(path, str):
        if path not in PATHS:
            raise ValueError(f"path={path!r} is not allowed; choose one of {list(PATHS)}")
        return PATHS.index(path)
    i = int(path)
    if not 0 <= i < len(PATHS):
        raise ValueError(f"path={path!r} is out of range; allowed range [0, {len(PATHS) - 1}]")
    return i


@dataclass(frozen=True)
class MaskerParams:
    """Levels of everything that is not the monitored bearing (all synthesised).

    Defaults are calibrated once against the engine simulator (default preset,
    nominal structure, band 1.6-3.2 kHz; ``docs/vibration.md``, "Calibration against
    the engine simulator"), not per condition.

    Parameters
    ----------
    snr_db : float
        Measurement-noise SNR in ``[0, 60]`` [dB]: white Gaussian noise of RMS
        ``rms(x_maskers) * 10**(-snr_db / 20)``, where ``x_maskers`` is the
        noise-free response to every path except the bearing, in the same
        record (so noise does not grow with bearing clearance).
    combustion_variation : float
        Std of the per-cycle, per-cylinder factor on the pressure rise above
        the cycle minimum, in ``[0, 0.2]`` [-] (2-5 % typical).
    burst_fraction : float
        RMS of the broadband combustion burst as a fraction of the cylinder's
        pressure rise ``max p - min p``, in ``[0, 0.2]`` [-].
    burst_decay_deg : float
        Exponential decay of the burst envelope after firing TDC [deg].
    burst_length_deg : float
        Burst gate length after firing TDC [deg].
    slap_force_n : float
        Peak of the half-sine piston-slap force at the reference speed [N].
    slap_angle_deg : float
        Slap angle after each TDC [deg].
    slap_jitter_deg : float
        Std of the slap angle, cycle to cycle, in ``[0, 10]`` [deg] (1-3 typical).
    slap_exchange_ratio : float
        Slap amplitude at the gas-exchange TDC relative to the firing TDC [-].
    slap_duration_s : float
        Half-sine duration of a slap [s].
    valve_force_n : float
        Peak of the half-sine valve-seating force at the reference speed [N].
    valve_angles_deg : tuple of float
        Seating angles after each cylinder's firing TDC: exhaust closing 15 deg
        after gas-exchange TDC, inlet closing 50 deg after BDC [deg].
    valve_jitter_deg : float
        Std of the seating angle [deg].
    valve_duration_s : float
        Half-sine duration of a valve impact [s].
    impact_variation : float
        Std of the per-event impact amplitude factor [-].
    impact_speed_exponent : float
        Impacts scale as ``(speed / reference_speed) ** exponent`` [-].
    reference_speed_rpm : float
        Reference speed of the impact levels [rpm].
    speed_fluctuation : float
        RMS relative speed fluctuation added within the cycle (random-phase
        orders 0.5, 1, 1.5, 2), in ``[0, 0.05]`` [-] (1-3 % typical).
    cycle_speed_variation : float
        Std of the mean speed of each cycle, relative [-].
    bearing_gain : float
        Gain on the bearing paths (calibration knob) [-]; the calibrated 0.06 stands
        for the crank pin -> crankshaft -> main bearings -> block path.
    gas_gain : float
        Gain on the gas-force paths (calibration knob) [-].
    antialias_fraction : float
        Corner of the measurement chain's anti-alias low-pass as a fraction of
        ``fs``, in ``[0.05, 0.5]`` [-] (0.4: 20.5 kHz at 51.2 kHz).
    """

    snr_db: float = 10.0
    combustion_variation: float = 0.03
    burst_fraction: float = 0.005
    burst_decay_deg: float = 10.0
    burst_length_deg: float = 60.0
    slap_force_n: float = 400.0
    slap_angle_deg: float = 5.0
    slap_jitter_deg: float = 2.0
    slap_exchange_ratio: float = 0.3
    slap_duration_s: float = 4.0e-4
    valve_force_n: float = 100.0
    valve_angles_deg: tuple = (375.0, 590.0)
    valve_jitter_deg: float = 0.5
    valve_duration_s: float = 1.0e-4
    impact_variation: float = 0.15
    impact_speed_exponent: float = 1.0
    reference_speed_rpm: float = 3000.0
    speed_fluctuation: float = 0.01
    cycle_speed_variation: float = 0.002
    bearing_gain: float = 0.06
    gas_gain: float = 1.0
    antialias_fraction: float = 0.4

    def __post_init__(self):
        check_range("snr_db", self.snr_db, 0.0, 60.0, unit="dB")
        check_range("combustion_variation", self.combustion_variation, 0.0, 0.2)
        check_range("burst_fraction", self.burst_fraction, 0.0, 0.2)
        check_range("burst_decay_deg", self.burst_decay_deg, 0.0, 180.0, lo_open=True, unit="deg")
        check_range("burst_length_deg", self.burst_length_deg, 0.0, 170.0, lo_open=True, unit="deg")
        check_range("slap_force_n", self.slap_force_n, 0.0, 1e5, unit="N")
        check_range("slap_angle_deg", self.slap_angle_deg, -30.0, 60.0, unit="deg")
        check_range("slap_jitter_deg", self.slap_jitter_deg, 0.0, 10.0, unit="deg")
        check_range("slap_exchange_ratio", self.slap_exchange_ratio, 0.0, 2.0)
        check_range("slap_duration_s", self.slap_duration_s, 1e-6, 5e-3, unit="s")
        check_range("valve_force_n", self.valve_force_n, 0.0, 1e5, unit="N")
        if len(self.valve_angles_deg) > 4:
            raise ValueError(
                f"valve_angles_deg holds {len(self.valve_angles_deg)} angles; at most 4"
            )
        for i, v in enumerate(self.valve_angles_deg):
            check_range(f"valve_angles_deg[{i}]", v, 0.0, 720.0, hi_open=True, unit="deg")
        check_range("valve_jitter_deg", self.valve_jitter_deg, 0.0, 10.0, unit="deg")
        check_range("valve_duration_s", self.valve_duration_s, 1e-6, 5e-3, unit="s")
        check_range("impact_variation", self.impact_variation, 0.0, 0.5)
        check_range("impact_speed_exponent", self.impact_speed_exponent, 0.0, 4.0)
        check_range("reference_speed_rpm", self.reference_speed_rpm, 1.0, None, unit="rpm")
        check_range("speed_fluctuation", self.speed_fluctuation, 0.0, 0.05)
        check_range("cycle_speed_variation", self.cycle_speed_variation, 0.0, 0.05)
        check_range("bearing_gain", self.bearing_gain, 0.0, None)
        check_range("gas_gain", self.gas_gain, 0.0, None)
        check_range("antialias_fraction", self.antialias_fraction, 0.05, 0.5)
