"""Engine-block vibration synthesised from simulated bearing and gas forces.

The bearing force enters only through its own path of the
:class:`~simulator.vibration.structure.Structure`; its "knock" is whatever sharp changes
the force already has (the journal crossing the clearance), no impulses are invented for
it.

Speed: the forcing of ``n_cycles`` cycles is laid out on the sample grid and
filtered in the frequency domain (one real FFT per path, multiply by the
FRF at the DFT bins, sum, one inverse FFT). The record is made exactly
periodic (whole cycles, record length a 5-smooth FFT size), so circular
filtering gives the steady-state response without start-up transient.

References
----------
.. [4] J. Antoni, J. Daniere, F. Guillet, "Effective vibration analysis of IC
   engines using cyclostationarity. Part I", J. Sound Vib. 257 (2002) 815-837.
   doi:10.1006/jsvi.2002.5062
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from numba import njit

from simulator._validation import check_finite_array, check_range
from simulator.vibration.structure import (
    CYCLE_RAD,
    N_CYL,
    PATHS,
    MaskerParams,
    Structure,
    _readonly,
)

__all__ = [
    "VibrationInputs",
    "VibrationSignal",
    "synthesize",
    "example_inputs",
]


@dataclass(frozen=True, eq=False)
class VibrationInputs:
    """One simulated engine cycle on a uniform crank-angle grid.

    Parameters
    ----------
    crank_rad : array_like, shape (n,)
        Crank angle of the monitored cylinder, ``k * 4 pi / n`` for
        ``k = 0 .. n-1``; 0 is its firing TDC [rad].
    time_s : array_like, shape (n,)
        Time at each grid point, increasing (informational; the synthesis
        integrates ``crank_speed``) [s].
    bearing_fx, bearing_fy : array_like, shape (n,)
        Force of the monitored big-end oil film on the crank pin [N].
    gas_pressure : array_like, shape (4, n)
        Cylinder pressures, row ``i`` for the cylinder whose firing TDC is
        ``cylinder_tdc_rad[i]`` [Pa] (absolute).
    piston_area : float
        Piston crown area [m^2].
    crank_speed : array_like, shape (n,)
        Crank angular speed, positive [rad/s].
    cylinder_tdc_rad : tuple of float
        Firing TDC of each ``gas_pressure`` row in the monitored cylinder's
        crank angle, in ``[0, 4 pi)`` [rad]; default: the monitored cylinder
        first, then the others in firing order, 180 deg apart.
    """

    crank_rad: np.ndarray
    time_s: np.ndarray
    bearing_fx: np.ndarray
    bearing_fy: np.ndarray
    gas_pressure: np.ndarray
    piston_area: float
    crank_speed: np.ndarray
    cylinder_tdc_rad: tuple = (0.0, math.pi, 2 * math.pi, 3 * math.pi)

    def __post_init__(self):
        th = _readonly(self.crank_rad)
        n = th.size
        if th.ndim != 1 or n < 64:
            raise ValueError(f"crank_rad must be 1-D with >= 64 points, got shape {th.shape}")
        if not np.allclose(th, np.arange(n) * (CYCLE_RAD / n), rtol=0, atol=1e-9 * CYCLE_RAD):
            raise ValueError("crank_rad must be the uniform grid k * 4*pi / n, k = 0..n-1")
        vals = {}
        for name in ("time_s", "bearing_fx", "bearing_fy", "crank_speed"):
            a = _readonly(getattr(self, name))
            if a.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
            check_finite_array(name, a)
            vals[name] = a
        if not np.all(np.diff(vals["time_s"]) > 0):
            raise ValueError("time_s must be strictly increasing")
        if not np.all(vals["crank_speed"] > 0):
            raise ValueError("crank_speed must be positive everywhere [rad/s]")
        p = _readonly(self.gas_pressure)
        if p.shape != (N_CYL, n):
            raise ValueError(f"gas_pressure must have shape ({N_CYL}, {n}), got {p.shape}")
        check_finite_array("gas_pressure", p)
        vals["gas_pressure"] = p
        check_range("piston_area", self.piston_area, 0.0, 1.0, lo_open=True, unit="m^2")
        tdc = tuple(float(v) for v in self.cylinder_tdc_rad)
        if len(tdc) != N_CYL:
            raise ValueError(f"cylinder_tdc_rad must hold {N_CYL} angles, got {len(tdc)}")
        for i, v in enumerate(tdc):
            check_range(f"cylinder_tdc_rad[{i}]", v, 0.0, CYCLE_RAD, hi_open=True, unit="rad")
        vals["cylinder_tdc_rad"] = tdc
        object.__setattr__(self, "crank_rad", th)
        for k, v in vals.items():
            object.__setattr__(self, k, v)

    @property
    def n(self) -> int:
        """Grid points per cycle."""
        return int(self.crank_rad.size)

    @property
    def speed_rpm(self) -> float:
        """Cycle-mean crank speed [rpm]."""
        return float(np.mean(self.crank_speed) * 60.0 / (2 * math.pi))


@dataclass(frozen=True, eq=False)
class VibrationSignal:
    """A synthesised accelerometer record with its tacho.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Sample times ``k / fs`` [s].
    x : ndarray, shape (m,)
        Block acceleration [m/s^2].
    crank_angle_rad : ndarray, shape (m,)
        Unwrapped crank angle of the monitored cylinder at each sample, 0 at
        its firing TDC (the tacho) [rad].
    fs : float
        Sampling frequency [Hz].
    n_cycles : int
        Whole engine cycles in the record.
    noise_rms : float
        RMS of the added measurement noise [m/s^2].
    components : dict or None
        With ``return_components=True``: noise-free ``"bearing"`` and
        ``"maskers"`` parts of ``x`` [m/s^2].
    spectrum : ndarray or None
        ``rfft(x)``, which the synthesis builds anyway (the analysis reuses it).
    """

    t: np.ndarray
    x: np.ndarray
    crank_angle_rad: np.ndarray
    fs: float
    n_cycles: int
    noise_rms: float
    components: dict | None = None
    spectrum: np.ndarray | None = None


@njit(cache=True)
def _angle_at_samples(t_g, dth, fs, m):
    """Crank angle at the sample times ``k / fs`` (k < m), linear between the angle grid
    ``j dth`` and its increasing times ``t_g`` (held beyond the last): ``np.interp`` in
    one forward pass."""
    out = np.empty(m)
    last = t_g.shape[0] - 1
    j = 0
    for k in range(m):
        t = k / fs
        while j < last - 1 and t_g[j + 1] < t:
            j += 1
        if t >= t_g[last]:
            out[k] = last * dth
        elif t <= t_g[0]:
            out[k] = 0.0
        else:
            out[k] = (j + (t - t_g[j]) / (t_g[j + 1] - t_g[j])) * dth
    return out


@njit(cache=True)
def _smooth_forces(th_s, dth, fx, fy, gas, comb, shift, out):
    """Bearing and gas forces at the record's samples (rows 0-5 of ``out``).

    The one simulated cycle (``n`` points, step ``dth``) is repeated over ``nc`` cycles and
    read at each sample's crank angle ``th_s`` by linear interpolation (the record is
    periodic: the point after the last wraps to the first). Gas row ``c`` is
    ``gas[c] * comb[j, c]`` with ``j`` the cylinder's own cycle, which begins ``shift[c]``
    points into the record (at its gas-exchange TDC, where the pressure is near its
    minimum, so the per-cycle factor steps where the force is small).
    """
    n = fx.shape[0]
    nc = comb.shape[0]
    ng = gas.shape[0]
    total = nc * n
    # gas rows over the record's crank-angle grid (closed), each cycle of a cylinder
    # scaled by its own factor
    g = np.empty((ng, total + 1))
    for c in range(ng):
        sh = shift[c] % total
        sn = sh % n
        for j in range(nc):
            f = comb[j, c]
            base = j * n + sh  # record index of this cylinder-cycle's first point
            for k in range(n):
                idx = base + k
                if idx >= total:
                    idx -= total
                kk = k + sn  # = idx mod n
                if kk >= n:
                    kk -= n
                g[c, idx] = gas[c, kk] * f
        g[c, total] = g[c, 0]
    base = 0  # start of the cycle holding grid point i (i is non-decreasing in s)
    for s in range(th_s.shape[0]):
        u = th_s[s] / dth
        i = int(u)
        if i > total - 1:
            i = total - 1
        w = u - i
        while i >= base + n:
            base += n
        k0 = i - base
        k1 = k0 + 1 if k0 + 1 < n else 0
        out[0, s] = fx[k0] + w * (fx[k1] - fx[k0])
        out[1, s] = fy[k0] + w * (fy[k1] - fy[k0])
        for c in range(ng):
            out[2 + c, s] = g[c, i] + w * (g[c, i + 1] - g[c, i])


@njit(cache=True)
def _masker_bin(spec, hb, gas_gain, k):
    """Masker part (gas paths, slap, valves) of the block response at bin k."""
    g = 0j
    for p in range(2, 6):
        g += hb[p, k] * spec[p, k]
    return g * gas_gain + hb[6, k] * spec[6, k] + hb[7, k] * spec[7, k]


@njit(cache=True)
def _filter_paths(spec, hb, bearing_gain, gas_gain, out):
    """Block response spectrum ``out`` = bearing paths x gain + maskers, from the path
    spectra ``spec`` (8, K) and accelerances ``hb`` (8, K); returns the sum over bins of
    the maskers' |X|^2 (one pass, for the noise level)."""
    pw = 0.0
    for k in range(spec.shape[1]):
        xb = (hb[0, k] * spec[0, k] + hb[1, k] * spec[1, k]) * bearing_gain
        xm = _masker_bin(spec, hb, gas_gain, k)
        out[k] = xb + xm
        pw += xm.real * xm.real + xm.imag * xm.imag
    return pw


def _half_sine_train(times, amps, duration, fs, m):
    """Sum of half-sine pulses starting at ``times`` [s], on an ``m``-sample circular grid."""
    n_p = int(math.ceil(duration * fs)) + 1
    start = np.ceil(times * fs).astype(np.int64)
    idx = start[:, None] + np.arange(n_p)[None, :]
    tau = idx / fs - times[:, None]
    val = np.where(tau < duration, np.sin(np.pi * np.clip(tau, 0.0, duration) / duration), 0.0)
    return np.bincount((idx % m).ravel(), weights=(val * amps[:, None]).ravel(), minlength=m)


def synthesize(
    inputs: VibrationInputs,
    structure: Structure,
    rng: np.random.Generator,
    n_cycles: int = 16,
    fs: float = 51200.0,
    maskers: MaskerParams | None = None,
    return_components: bool = False,
) -> VibrationSignal:
    """Synthesise ``n_cycles`` engine cycles of block acceleration.

    The one simulated cycle is repeated ``n_cycles`` times with: a random
    speed fluctuation and per-cycle speed change on top of the simulated
    crank speed; per-cycle, per-cylinder combustion variation of the pressure
    rise; the unit's cylinder imbalance (:attr:`Structure.cylinder_gain`);
    broadband combustion bursts gated after each firing TDC; piston slap a few
    degrees after every TDC with angular jitter; valve seating impacts; then
    the forces are filtered by the structure and white measurement noise is
    added (:class:`MaskerParams` defines each level).

    The record length ``m`` is the 5-smooth FFT size next to ``T fs``, with
    ``T`` the duration of ``n_cycles`` cycles at the input ``crank_speed``
    (without the random changes), and time is scaled by ``m / (T' fs)``
    (``T'`` with the random changes; the scale is within 1 % at usual sizes)
    so that the record holds exactly ``n_cycles`` cycles; the circular FFT
    filter then gives the periodic steady-state response.

    Parameters
    ----------
    inputs : VibrationInputs
        One simulated cycle.
    structure : Structure
        The engine unit's structure.
    rng : numpy.random.Generator
        Source of ALL randomness; the same generator state gives a
        bit-identical result.
    n_cycles : int
        Engine cycles in the record, 1-256.
    fs : float
        Sampling frequency [Hz].
    maskers : MaskerParams, optional
        Masker levels; defaults if omitted.
    return_components : bool
        Also return the noise-free bearing and masker parts.

    Returns
    -------
    VibrationSignal
    """
    m_p = maskers if maskers is not None else MaskerParams()
    nc = int(check_range("n_cycles", n_cycles, 1, 256))
    fs = check_range("fs", fs, 1000.0, 1e6, unit="Hz")
    n = inputs.n
    dth = CYCLE_RAD / n
    deg = math.pi / 180.0
    speed_rpm = inputs.speed_rpm

    # ---- random draws, in a fixed order ----
    cyc_speed = 1.0 + m_p.cycle_speed_variation * rng.standard_normal(nc)
    phases = rng.uniform(0.0, 2 * math.pi, 4)
    comb = 1.0 + m_p.combustion_variation * rng.standard_normal((nc, N_CYL))
    slap_jit = m_p.slap_jitter_deg * rng.standard_normal((nc, N_CYL, 2))
    valve_jit = m_p.valve_jitter_deg * rng.standard_normal((nc, N_CYL, len(m_p.valve_angles_deg)))
    imp_var = np.maximum(
        1.0
        + m_p.impact_variation * rng.standard_normal((nc, N_CYL, 2 + len(m_p.valve_angles_deg))),
        0.0,
    )

    # ---- crank angle -> time over the record ----
    th_c = np.arange(n + 1) * dth  # one cycle, closed
    h = np.arange(1, 5)[:, None]
    fluct = np.cos(h * th_c[None, :] / 2 + phases[:, None]).sum(axis=0)
    om_c0 = np.append(inputs.crank_speed, inputs.crank_speed[0])
    om_c = om_c0 * (1.0 + m_p.speed_fluctuation * math.sqrt(2 / 4) * fluct)
    dt_c = 2 * dth / (om_c[1:] + om_c[:-1])  # (n,) time per grid step at nominal speed
    t_g = np.empty(nc * n + 1)
    t_g[0] = 0.0
    np.cumsum((dt_c[None, :] / cyc_speed[:, None]).ravel(), out=t_g[1:])
    th_g = np.arange(nc * n + 1) * dth
    # record length from the un-perturbed speed, so that it (and the cached FRF) depends only
    # on the inputs; the random speed changes then only redistribute time within the record
    t_nominal = nc * float(np.sum(2 * dth / (om_c0[1:] + om_c0[:-1])))
    m = sfft.next_fast_len(int(round(t_nominal * fs)), real=True)
    t_g *= m / (t_g[-1] * fs)
    t_s = np.arange(m) / fs
    th_s = _angle_at_samples(t_g, dth, fs, m)
    om_mean = CYCLE_RAD * nc / (m / fs)  # record-mean crank speed [rad/s]

    # ---- smooth forces on the record's crank-angle grid, then on the samples ----
    p = inputs.gas_pressure
    area = float(inputs.piston_area)
    dp = (p - p.min(axis=1)[:, None]) * structure.cylinder_gain[:, None]
    tdc = np.asarray(inputs.cylinder_tdc_rad)
    n_tdc = np.round(tdc / dth).astype(np.int64)
    forces = np.empty((len(PATHS), m), dtype=np.float32)
    _smooth_forces(
        th_s,
        dth,
        np.ascontiguousarray(inputs.bearing_fx, dtype=np.float64),
        np.ascontiguousarray(inputs.bearing_fy, dtype=np.float64),
        np.ascontiguousarray(area * dp, dtype=np.float64),
        np.ascontiguousarray(comb, dtype=np.float64),
        (n_tdc - n // 2).astype(np.int64),
        forces,
    )

    # ---- broadband combustion bursts gated after each firing TDC (gas paths) ----
    if m_p.burst_fraction > 0:
        n_b = int(math.ceil(m_p.burst_length_deg * deg / om_mean * fs)) + 1
        th_b = (np.arange(nc)[:, None] * CYCLE_RAD + tdc[None, :]).ravel()  # (nc*4,)
        t_b = np.interp(th_b, th_g, t_g)
        idx = np.ceil(t_b * fs).astype(np.int64)[:, None] + np.arange(n_b)[None, :]
        d = om_mean * (idx / fs - t_b[:, None])  # angle since TDC [rad]
        env = (
            (d < m_p.burst_length_deg * deg)
            * (1.0 - np.exp(-d / (0.5 * deg)))
            * np.exp(-d / (m_p.burst_decay_deg * deg))
        )
        amp = (area * m_p.burst_fraction * dp.max(axis=1))[None, :] * comb  # (nc, 4)
        vals = env * amp.reshape(-1, 1) * rng.standard_normal(env.shape)
        idx %= m
        for c in range(N_CYL):
            forces[2 + c, idx[c::N_CYL].ravel()] += vals[c::N_CYL].ravel()

    # ---- impacts: piston slap (firing and gas-exchange TDC) and valve seating ----
    spd = (speed_rpm / m_p.reference_speed_rpm) ** m_p.impact_speed_exponent
    cyc0 = (np.arange(nc) * CYCLE_RAD)[:, None, None]
    total = nc * CYCLE_RAD
    slap_ang = cyc0 + tdc[None, :, None] + (m_p.slap_angle_deg + slap_jit) * deg
    slap_ang = slap_ang + np.array([0.0, 2 * math.pi])[None, None, :]
    slap_amp = m_p.slap_force_n * spd * imp_var[:, :, :2] * np.array([1.0, m_p.slap_exchange_ratio])
    slap_t = np.interp(slap_ang.ravel() % total, th_g, t_g)
    forces[6] = _half_sine_train(slap_t, slap_amp.ravel(), m_p.slap_duration_s, fs, m)
    if m_p.valve_angles_deg:
        v_ang = cyc0 + tdc[None, :, None] + (np.asarray(m_p.valve_angles_deg) + valve_jit) * deg
        v_amp = m_p.valve_force_n * spd * imp_var[:, :, 2:]
        v_t = np.interp(v_ang.ravel() % total, th_g, t_g)
        forces[7] = _half_sine_train(v_t, v_amp.ravel(), m_p.valve_duration_s, fs, m)
    else:
        forces[7] = 0.0

    # ---- structure: FFT-domain filtering ----
    spec = sfft.rfft(forces, axis=1)
    hb = structure.frf_bins(m, fs, antialias_hz=m_p.antialias_fraction * fs)
    xs = np.empty(spec.shape[1], dtype=np.complex128)
    pw_sum = _filter_paths(spec, hb, m_p.bearing_gain, m_p.gas_gain, xs)
    comps = None
    if return_components:
        xb = (hb[0] * spec[0] + hb[1] * spec[1]) * m_p.bearing_gain
        comps = {"bearing": sfft.irfft(xb, m), "maskers": sfft.irfft(xs - xb, m)}
    # masker power by Parseval over the one-sided spectrum (DC and Nyquist once)
    pw0 = abs(_masker_bin(spec, hb, m_p.gas_gain, 0)) ** 2
    pwn = abs(_masker_bin(spec, hb, m_p.gas_gain, spec.shape[1] - 1)) ** 2 if m % 2 == 0 else 0.0
    power = 2.0 * pw_sum - pw0 - pwn
    rms_maskers = math.sqrt(max(power, 0.0)) / m
    noise_rms = rms_maskers * 10.0 ** (-m_p.snr_db / 20.0)
    # white Gaussian measurement noise, drawn in the frequency domain: the rfft of m iid
    # N(0, s^2) samples has independent bins, DC (and Nyquist for even m) real with
    # variance m s^2, the others complex with m s^2 / 2 per part; the same m draws, so the
    # record x = irfft(.) has exactly that noise, and its spectrum is known without an FFT
    z = rng.standard_normal(m)
    kk = xs.shape[0]
    noise = np.empty(kk, dtype=np.complex128)
    noise[0] = z[0] * math.sqrt(m)
    if m % 2 == 0:
        noise[kk - 1] = z[1] * math.sqrt(m)
        inner = slice(1, kk - 1)
        pairs = z[2:].reshape(-1, 2)
    else:
        inner = slice(1, kk)
        pairs = z[1:].reshape(-1, 2)
    noise[inner].real = pairs[:, 0]
    noise[inner].imag = pairs[:, 1]
    noise[inner] *= math.sqrt(m / 2.0)
    xs += noise_rms * noise
    # the spectrum of a real record: DC and Nyquist bins real (irfft ignores their
    # imaginary parts, so drop them and spectrum stays rfft(x))
    xs[0] = xs[0].real
    if m % 2 == 0:
        xs[kk - 1] = xs[kk - 1].real
    x = sfft.irfft(xs, m)
    return VibrationSignal(
        t=t_s,
        x=x,
        crank_angle_rad=th_s,
        fs=fs,
        n_cycles=nc,
        noise_rms=noise_rms,
        components=comps,
        spectrum=xs,
    )


def example_inputs(
    speed_rpm: float = 3000.0,
    load_nm: float = 80.0,
    clearance_ratio: float = 1.0,
    n_grid: int = 1440,
    knock_angles_deg: tuple = (12.0,),
    knock_force_n: float = 3000.0,
    knock_width_deg: float = 3.0,
) -> VibrationInputs:
    """Stand-in engine-cycle inputs for tests and benchmarks (not the engine simulator).

    Toyota 3SFE-like geometry (bore 86 mm, stroke 86 mm, rod ratio 0.3,
    compression ratio 9.8). Gas pressure: polytropic compression (n = 1.32)
    from an inlet pressure that grows with load, times ``1 + Q x_b`` with a
    Wiebe burn fraction ``x_b`` (a = 5, m = 2, start -10 deg, duration 50 deg)
    and ``Q`` growing with load, with exhaust blow-down from 130 deg.
    Bearing force: reciprocating inertia and the monitored cylinder's gas
    force along the cylinder axis, rotating inertia across it, plus, at each
    ``knock_angles_deg``, a Lorentzian force pulse ``F / (1 + (d / w)^2)`` of
    height ``F = knock_force_n clearance_ratio (speed / 3000 rpm)^2`` and
    half width ``w = knock_width_deg / clearance_ratio``: a stand-in for the
    squeeze-film force of the journal crossing the clearance. Its spectrum
    falls as ``exp(-2 pi f w / omega)``: it reaches higher frequencies with
    clearance and, in time, with speed.

    Parameters
    ----------
    speed_rpm : float
        Mean crank speed [rpm], 500-7000.
    load_nm : float
        Brake torque [N m], 0-200.
    clearance_ratio : float
        Clearance relative to normal, 0.5-8 [-].
    n_grid : int
        Grid points per 720 deg.
    knock_angles_deg : tuple of float
        Crank angles of the force pulses [deg].
    knock_force_n : float
        Pulse height at normal clearance and 3000 rpm [N].
    knock_width_deg : float
        Pulse half width at half height at normal clearance [deg].
    """
    speed_rpm = check_range("speed_rpm", speed_rpm, 500.0, 7000.0, unit="rpm")
    load_nm = check_range("load_nm", load_nm, 0.0, 200.0, unit="N m")
    cr = check_range("clearance_ratio", clearance_ratio, 0.5, 8.0)
    n = int(check_range("n_grid", n_grid, 64, 100000))
    th = np.arange(n) * (CYCLE_RAD / n)
    om0 = speed_rpm * 2 * math.pi / 60
    crank_speed = om0 * (1.0 + 0.01 * np.cos(2 * th))  # firing-order (order 2) fluctuation
    time_s = np.concatenate([[0.0], np.cumsum((CYCLE_RAD / n) / crank_speed[:-1])])

    bore, stroke, lam, rc = 0.086, 0.086, 0.3, 9.8
    area = math.pi * bore**2 / 4
    r = stroke / 2

    def pressure(phi):  # phi: crank angle from firing TDC, wrapped to [-pi*2, 2*pi)
        p_in = 0.4e5 + 0.6e5 * load_nm / 150.0
        q = 0.5 + 2.0 * load_nm / 150.0
        vr = 1 + (rc - 1) / 2 * (
            1 - np.cos(phi) + (1 - np.sqrt(1 - (lam * np.sin(phi)) ** 2)) / lam
        )
        p_mot = p_in * (rc / vr) ** 1.32
        x_b = 1 - np.exp(-5 * np.clip((phi - math.radians(-10)) / math.radians(50), 0, None) ** 3)
        blow = np.clip((phi - math.radians(130)) / math.radians(50), 0, 1)
        b = np.cos(blow * math.pi / 2) ** 2
        p = p_mot * (1 + q * x_b * b)
        return np.where(np.abs(phi) <= math.pi, p, p_in)

    tdc = (0.0, math.pi, 2 * math.pi, 3 * math.pi)
    gas = np.stack([pressure((th - c + 2 * math.pi) % CYCLE_RAD - 2 * math.pi) for c in tdc])
    m_rec, m_rot = 0.6, 0.4  # reciprocating and rotating masses [kg]
    acc = r * om0**2 * (np.cos(th) + lam * np.cos(2 * th))
    f_axial = -(gas[0] - 1e5) * area + m_rec * acc + m_rot * r * om0**2 * np.cos(th)
    f_lat = m_rot * r * om0**2 * np.sin(th) + 0.3 * f_axial * lam * np.sin(th)
    width = math.radians(knock_width_deg) / cr
    amp = knock_force_n * cr * (speed_rpm / 3000.0) ** 2
    for ka in knock_angles_deg:
        d = (th - math.radians(ka) + 2 * math.pi) % CYCLE_RAD - 2 * math.pi
        f_axial = f_axial + amp / (1.0 + (d / width) ** 2)
    return VibrationInputs(
        crank_rad=th,
        time_s=time_s,
        bearing_fx=f_lat,
        bearing_fy=f_axial,
        gas_pressure=gas,
        piston_area=area,
        crank_speed=crank_speed,
        cylinder_tdc_rad=tdc,
    )
