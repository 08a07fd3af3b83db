"""Condition monitoring of the simulated engine: one cycle -> accelerometer features.

The integration layer between the engine simulator (:func:`simulator.cycle.simulate`)
and the vibration pipeline (:mod:`simulator.vibration`, :mod:`simulator.envelope`,
:mod:`simulator.features`):

* :func:`vibration_inputs` turns a :class:`~simulator.cycle.CycleResult` into
  :class:`~simulator.vibration.VibrationInputs` (the monitored big-end film force, all
  four cylinder pressures, crank speed);
* :func:`select_band` fixes a unit's demodulation band once, from a HEALTHY baseline
  (normal clearance) with the fast kurtogram, or as a fixed modal band;
* :func:`observe` is the per-step fast path of the Gymnasium environment: synthesise a
  16-cycle record and return the named features (:data:`~simulator.features.FEATURE_NAMES`);
* :func:`knock_indicator` is the mean ``knock_ratio`` over a few seeds with the nominal
  structure and band (for the paper table);
* :func:`run_vibration` is what ``bigend vibration`` runs (JSON and figure).

Everything structural is SYNTHESISED (``docs/vibration.md``): the calibration of the
default :class:`~simulator.vibration.MaskerParams` against this simulator is documented
there, with its table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from simulator._validation import check_range
from simulator.envelope import (
    Kurtogram,
    _check_band,
    angular_resample,
    cycle_average,
    fast_kurtogram,
    fixed_modal_bands,
    squared_envelope,
    squared_envelope_order_spectrum,
)
from simulator.features import CYLINDER_WINDOW_DEG, FEATURE_UNITS, envelope_features
from simulator.vibration import (
    CYCLE_RAD,
    N_CYL,
    PATHS,
    MaskerParams,
    Structure,
    VibrationInputs,
    VibrationSignal,
    synthesize,
)

__all__ = [
    "NORMAL_CLEARANCE_M",
    "BASELINE_OP",
    "NOMINAL_BAND_HZ",
    "KNOCK_SEEDS",
    "BandSelection",
    "cylinder_order",
    "vibration_inputs",
    "rigid_joint_result",
    "select_band",
    "observe",
    "knock_ratios",
    "knock_indicator",
    "knock_table",
    "run_vibration",
    "plot_vibration",
]

NORMAL_CLEARANCE_M = 1.0e-4
"""Normal (new) big-end radial clearance, seed Table I [m]."""

BASELINE_SPEED_RPM, BASELINE_LOAD_NM = 3000.0, 80.0
"""Operating point of the healthy baseline record used to fix a unit's band [rpm, N m]."""

NOMINAL_BAND_HZ = (1600.0, 3200.0)
"""Demodulation band of the nominal unit (:meth:`Structure.nominal`) [Hz].

What :func:`select_band` picks for the nominal unit from its healthy baseline (default
preset, 3000 rpm / 80 N m, normal clearance, default maskers, 4 records, seeds of
``numpy.random.default_rng(0)``); a test checks that it still does. Fixed here so that
:func:`knock_indicator` and ``bigend vibration`` do not depend on a kurtogram pick.
"""

KNOCK_SEEDS = (0, 1, 2, 3, 4, 5, 6, 7)

#: Output points per 720 deg cycle for vibration studies (the knock tables, ``bigend
#: vibration``, the paper study): 0.125 deg. The knock is an impact lasting about a
#: degree; the synthesis interpolates the force between output points, so a coarse
#: grid misstates its impulse. At 3000 rpm / 80 N m / 400 um (the 152 kN impact) the
#: knock indicator is 9.47 at 1440 points, 5.54 at 2880, 5.25 / 5.27 / 5.28 at 5760 /
#: 11520 / 23040 (8 seeds, measured); the other conditions of the study move by under
#: 2 % from 1440 to 5760. The environment keeps the default 1440 points (speed), the same
#: in its full and surrogate fidelities.
VIBRATION_POINTS_PER_CYCLE = 5760
"""Default seeds of :func:`knock_indicator` (8 records of 16 cycles)."""

F_MIN_HZ = 800.0
"""Default lowest lower edge of a kurtogram band that :func:`select_band` may pick [Hz]."""


BASELINE_OP = (BASELINE_SPEED_RPM, BASELINE_LOAD_NM)
"""Default healthy-baseline operating point ``(speed_rpm, load_nm)``."""


# --------------------------------------------------------------------------- inputs
@lru_cache(maxsize=32)
def cylinder_order(engine) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """Cylinders in the row order of :class:`VibrationInputs` and their firing TDCs.

    The monitored cylinder first, then the others in firing order (each 180 deg later).

    Parameters
    ----------
    engine : EngineParams
        Engine parameters (``firing_order``, ``monitored_cylinder``).

    Returns
    -------
    cylinders : tuple of int
        1-based cylinder numbers, e.g. ``(2, 1, 3, 4)`` for firing order 1-3-4-2 with
        cylinder 2 monitored.
    tdc_deg : tuple of float
        Their firing TDCs in the monitored cylinder's crank angle, ``(0, 180, 360, 540)``
        [deg].
    """
    tdc = engine.cylinder_tdc_deg()
    cyls = tuple(sorted(range(1, N_CYL + 1), key=lambda c: tdc[c - 1]))
    return cyls, tuple(float(tdc[c - 1]) for c in cyls)


def _periodic_table(table: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Linear interpolation in a uniform periodic table over [0, 4 pi) (as the kernels do)."""
    n = table.shape[0]
    x = (theta % CYCLE_RAD) * (n / CYCLE_RAD)
    i = np.minimum(x.astype(np.int64), n - 1)
    f = x - i
    j = i + 1
    j[j >= n] = 0
    return table[i] * (1.0 - f) + table[j] * f


def vibration_inputs(result) -> VibrationInputs:
    """The simulated cycle as :class:`~simulator.vibration.VibrationInputs`.

    The duplicated 720 deg endpoint of the ``n + 1`` point result is dropped (the cycle is
    periodic). Bearing force: the film force on the crank pin (``result.fx``, ``fy``).
    Gas pressure of all four cylinders: the calibrated pressure table ``result.pressure``
    (from each cylinder's own firing TDC) read at ``theta - tdc_c``, linearly interpolated
    as the simulator's kernels do; rows in :func:`cylinder_order` (monitored cylinder
    first, so row 0 equals ``result.gas_pressure``), ``cylinder_tdc_rad`` to match.

    Parameters
    ----------
    result : CycleResult
        One simulated cycle (``crank_deg`` uniform over 0..720 inclusive).

    Returns
    -------
    VibrationInputs
    """
    deg = np.asarray(result.crank_deg, dtype=float)
    n = deg.size - 1
    if n < 64:
        raise ValueError(f"the cycle has {deg.size} points; need at least 65 (0..720 deg)")
    step = 720.0 / n
    if not np.allclose(deg, np.arange(n + 1) * step, rtol=0.0, atol=1e-6 * step):
        raise ValueError("result.crank_deg must be the uniform grid 0..720 deg (inclusive)")
    th = np.arange(n) * (CYCLE_RAD / n)
    _, tdc_deg = cylinder_order(result.params.engine)
    tdc = tuple(math.radians(t) for t in tdc_deg)
    table = np.asarray(result.pressure.p, dtype=float)
    gas = np.empty((N_CYL, n))
    for r, t in enumerate(tdc):
        gas[r] = _periodic_table(table, th - t)
    return VibrationInputs(
        crank_rad=th,
        time_s=result.time_s[:n],
        bearing_fx=result.fx[:n],
        bearing_fy=result.fy[:n],
        gas_pressure=gas,
        piston_area=float(result.params.engine.piston_area),
        crank_speed=result.crank_speed[:n],
        cylinder_tdc_rad=tdc,
    )


def rigid_joint_result(op, params=None):
    """The healthy-engine reference: the same engine with a rigid big-end joint.

    Runs :func:`~simulator.cycle.simulate` with ``dynamics="mobility"``, whose ``fx, fy``
    are the rigid-joint load on the crank pin (no journal motion in the clearance, hence
    no knock), on the same crank-angle grid as the coupled model. Its knock indicator is
    the noise floor of a healthy engine.

    Parameters
    ----------
    op : OperatingPoint or tuple
        Operating point, or ``(speed_rpm, load_nm)``.
    params : SimulationParams, optional
        Model parameters (default preset if omitted).
    """
    from simulator.cycle import simulate
    from simulator.params import OperatingPoint, default_preset

    op = op if isinstance(op, OperatingPoint) else OperatingPoint(*op)
    p = params or default_preset()
    p = p.with_(options__dynamics="mobility", solver__mobility_points=p.solver.points_per_cycle)
    return simulate(op, p)


# --------------------------------------------------------------------------- band selection
@dataclass(frozen=True, eq=False)
class BandSelection:
    """A unit's fixed demodulation band and how it was chosen.

    Attributes
    ----------
    band_hz : tuple of float
        ``(f_lo, f_hi)`` [Hz].
    method : str
        ``"kurtogram"`` (healthy-baseline fast kurtogram) or ``"modal"``.
    kurtosis : float
        Mean band kurtosis over the baseline records (kurtogram), NaN for ``"modal"`` [-].
    level : float
        Kurtogram level of the band (NaN for ``"modal"``) [-].
    kurtogram : Kurtogram or None
        The baseline kurtogram, band kurtosis averaged over records (``"kurtogram"`` only).
    info : dict
        Baseline description (operating point, clearance, records, ``f_min_hz``) or mode.
    """

    band_hz: tuple
    method: str
    kurtosis: float = float("nan")
    level: float = float("nan")
    kurtogram: Kurtogram | None = None
    info: dict = field(default_factory=dict)


def _band_tuple(band) -> tuple[float, float]:
    b = band.band_hz if isinstance(band, BandSelection) else band
    try:
        lo, hi = (float(v) for v in b)
    except (TypeError, ValueError):
        raise ValueError(
            f"band must be a BandSelection or a pair (f_lo, f_hi) [Hz], got {band!r}"
        ) from None
    return lo, hi


def _mean_kurtogram(ks: list[Kurtogram], f_min_hz: float) -> Kurtogram:
    """Average band kurtosis over records; best band among those starting at >= f_min_hz."""
    k0 = ks[0]
    kurt = tuple(np.mean([k.band_kurtosis[i] for k in ks], axis=0) for i in range(len(k0.levels)))
    n_fine = k0.kurtosis_map.shape[1]
    kmap = np.stack([np.repeat(kv, n_fine // kv.size) for kv in kurt])
    best = (-np.inf, float("nan"), None)
    for lev, edges, kv in zip(k0.levels, k0.band_edges_hz, kurt, strict=True):
        for b in range(kv.size):
            if edges[b] >= f_min_hz - 1e-9 and kv[b] > best[0]:
                best = (float(kv[b]), float(lev), (float(edges[b]), float(edges[b + 1])))
    if best[2] is None:
        raise ValueError(f"no kurtogram band starts at or above f_min_hz={f_min_hz} Hz")
    return Kurtogram(
        levels=k0.levels,
        n_bands=k0.n_bands,
        band_edges_hz=k0.band_edges_hz,
        band_centres_hz=k0.band_centres_hz,
        band_kurtosis=kurt,
        kurtosis_map=kmap,
        map_freq_hz=k0.map_freq_hz,
        best_band=best[2],
        best_level=best[1],
        best_kurtosis=best[0],
        fs=k0.fs,
    )


def select_band(
    structure: Structure,
    rng: np.random.Generator,
    params=None,
    op=BASELINE_OP,
    *,
    method: str = "kurtogram",
    clearance: float = NORMAL_CLEARANCE_M,
    baseline=None,
    n_records: int = 4,
    n_cycles: int = 16,
    fs: float = 51200.0,
    maskers: MaskerParams | None = None,
    nlevel: int = 4,
    f_min_hz: float = F_MIN_HZ,
    mode: int | None = None,
) -> BandSelection:
    """Fix a unit's demodulation band once, from its healthy baseline.

    ``method="kurtogram"``: the engine is simulated at ``op`` with a normal (healthy)
    clearance; ``n_records`` records of ``n_cycles`` cycles are synthesised for this unit
    (``rng``); the fast kurtogram (:func:`~simulator.envelope.fast_kurtogram`, ``nlevel``
    levels) of each is computed and the band kurtosis averaged over records; the band of
    largest mean kurtosis whose lower edge is at least ``f_min_hz`` is chosen. Averaging
    steadies the pick; ``f_min_hz`` (default 800 Hz, the lowest synthesised mode) leaves
    out the bands that reach down to DC, whose kurtosis is that of the periodic,
    deterministic low-frequency combustion response, not of transients.

    ``method="modal"``: a fixed band around one structural mode, from
    :func:`~simulator.envelope.fixed_modal_bands` applied to that one mode
    (``f_r +/- max(5 zeta_r f_r, 200 Hz)``, not merged with its neighbours): mode
    ``mode`` (index in increasing frequency) or, if omitted, the mode with the largest
    bearing-path residue ``hypot(A_x, A_y)`` (what a hammer test on the crank pin would
    show). No simulation.

    Parameters
    ----------
    structure : Structure
        The unit.
    rng : numpy.random.Generator
        Source of the baseline records' randomness.
    params : SimulationParams, optional
        Model parameters (default preset if omitted); its clearance is replaced by
        ``clearance``.
    op : OperatingPoint or tuple
        Baseline operating point, default ``(3000 rpm, 80 N m)``.
    method : str
        ``"kurtogram"`` or ``"modal"``.
    clearance : float
        Healthy clearance of the baseline [m].
    baseline : CycleResult, optional
        A healthy simulated cycle to use instead of simulating one.
    n_records, n_cycles, fs, maskers
        Baseline records: how many (1-32), cycles each, sampling frequency [Hz], maskers.
    nlevel : int
        Kurtogram depth (finest band ``fs / 2**(nlevel + 1)``).
    f_min_hz : float
        Lowest allowed lower band edge for the kurtogram pick [Hz].
    mode : int, optional
        Mode index for ``method="modal"``.

    Returns
    -------
    BandSelection
    """
    if method == "modal":
        return _modal_band(structure, fs, mode)
    if method != "kurtogram":
        raise ValueError(f"method={method!r} is not allowed; choose 'kurtogram' or 'modal'")
    n_records = int(check_range("n_records", n_records, 1, 32))
    f_min_hz = check_range("f_min_hz", f_min_hz, 0.0, fs / 2, hi_open=True, unit="Hz")
    if baseline is None:
        from simulator.cycle import simulate
        from simulator.params import OperatingPoint, default_preset

        op_ = op if isinstance(op, OperatingPoint) else OperatingPoint(*op)
        p = (params or default_preset()).with_(bearing__clearance=float(clearance))
        baseline = simulate(op_, p)
    inputs = vibration_inputs(baseline)
    ks = [
        fast_kurtogram(
            synthesize(inputs, structure, rng, n_cycles=n_cycles, fs=fs, maskers=maskers).x,
            fs,
            nlevel,
        )
        for _ in range(n_records)
    ]
    k = _mean_kurtogram(ks, f_min_hz)
    info = {
        "speed_rpm": float(baseline.op.speed_rpm),
        "load_nm": float(baseline.op.load_nm),
        "clearance_um": float(baseline.params.bearing.clearance * 1e6),
        "preset": baseline.params.name,
        "n_records": n_records,
        "n_cycles": int(n_cycles),
        "fs_hz": float(fs),
        "nlevel": int(nlevel),
        "f_min_hz": float(f_min_hz),
    }
    return BandSelection(
        band_hz=k.best_band,
        method="kurtogram",
        kurtosis=k.best_kurtosis,
        level=k.best_level,
        kurtogram=k,
        info=info,
    )


def _modal_band(structure: Structure, fs: float, mode: int | None) -> BandSelection:
    order = np.argsort(structure.freq_hz)
    if mode is None:
        ix, iy = PATHS.index("bearing_x"), PATHS.index("bearing_y")
        r = int(np.argmax(np.hypot(structure.residues[ix], structure.residues[iy])))
    else:
        k = int(check_range("mode", mode, 0, structure.n_modes - 1))
        r = int(order[k])
    f_r = float(structure.freq_hz[r])
    if f_r >= fs / 2:
        raise ValueError(f"mode at {f_r:.0f} Hz lies at or above fs/2 = {fs / 2:.0f} Hz")
    ((lo, hi),) = fixed_modal_bands([f_r], [float(structure.zeta[r])], fs=fs)
    return BandSelection(
        band_hz=(lo, hi),
        method="modal",
        info={"mode_hz": f_r, "mode_index": int(np.nonzero(order == r)[0][0])},
    )


# --------------------------------------------------------------------------- observation
def observe(
    result,
    structure: Structure,
    rng: np.random.Generator,
    *,
    band,
    n_cycles: int = 16,
    fs: float = 51200.0,
    maskers: MaskerParams | None = None,
    return_signal: bool = False,
    return_profile: bool = False,
):
    """Features of one ``n_cycles``-cycle accelerometer record of a simulated cycle.

    The environment's per-step fast path: :func:`vibration_inputs`, then
    :func:`~simulator.vibration.synthesize` (the structure caches its FRF at the DFT bins
    per record length), then :func:`~simulator.features.envelope_features` in the unit's
    fixed ``band`` with the cylinder windows at their firing TDCs (monitored cylinder =
    row 0). Speed and load are the operating point's set-points.

    Parameters
    ----------
    result : CycleResult
        The simulated cycle.
    structure : Structure
        The unit.
    rng : numpy.random.Generator
        Source of all randomness of the record.
    band : BandSelection or tuple of float
        Fixed demodulation band ``(f_lo, f_hi)`` [Hz].
    n_cycles : int
        Engine cycles in the record.
    fs : float
        Sampling frequency [Hz].
    maskers : MaskerParams, optional
        Masker levels (calibrated defaults if omitted).
    return_signal : bool
        Also return the :class:`~simulator.vibration.VibrationSignal`.
    return_profile : bool
        Also return the cycle-averaged squared envelope against crank angle (512
        points per 720 deg, :func:`~simulator.features.envelope_features`).

    Returns
    -------
    dict of str to float, or a tuple
        Features keyed by :data:`~simulator.features.FEATURE_NAMES`; with either flag
        ``(features, signal)``, ``(features, profile)`` or ``(features, signal, profile)``.
    """
    b = _check_band(_band_tuple(band), fs)
    inputs = vibration_inputs(result)
    sig = synthesize(inputs, structure, rng, n_cycles=n_cycles, fs=fs, maskers=maskers)
    _, tdc_deg = cylinder_order(result.params.engine)
    feats, prof = envelope_features(
        sig.x,
        sig.fs,
        sig.crank_angle_rad,
        b,
        tdc_deg,
        0,
        float(result.op.speed_rpm),
        float(result.op.load_nm),
        return_profile=True,
        spectrum=sig.spectrum,
    )
    extra = ((sig,) if return_signal else ()) + ((prof,) if return_profile else ())
    return (feats, *extra) if extra else feats


# --------------------------------------------------------------------------- knock indicator
def knock_ratios(
    result,
    seeds=KNOCK_SEEDS,
    *,
    structure: Structure | None = None,
    band=NOMINAL_BAND_HZ,
    n_cycles: int = 16,
    fs: float = 51200.0,
    maskers: MaskerParams | None = None,
) -> np.ndarray:
    """``knock_ratio`` of one record per seed (``numpy.random.default_rng(seed)``).

    Nominal structure and :data:`NOMINAL_BAND_HZ` unless given.

    Returns
    -------
    ndarray, shape (len(seeds),)
        [-]
    """
    s = structure if structure is not None else _nominal_structure()
    seeds = tuple(int(v) for v in seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    return np.array(
        [
            observe(
                result,
                s,
                np.random.default_rng(sd),
                band=band,
                n_cycles=n_cycles,
                fs=fs,
                maskers=maskers,
            )["knock_ratio"]
            for sd in seeds
        ]
    )


def knock_indicator(
    result,
    seeds=KNOCK_SEEDS,
    *,
    structure: Structure | None = None,
    band=NOMINAL_BAND_HZ,
    n_cycles: int = 16,
    fs: float = 51200.0,
    maskers: MaskerParams | None = None,
) -> float:
    """Knock indicator of a simulated cycle: mean ``knock_ratio`` over ``seeds``.

    Nominal structure (:meth:`Structure.nominal`), fixed band :data:`NOMINAL_BAND_HZ`,
    default maskers, one 16-cycle record per seed: the number of the paper table
    (``docs/vibration.md``, "Calibration"). The healthy floor is the same number for
    :func:`rigid_joint_result` at the same operating point.

    Parameters
    ----------
    result : CycleResult
        The simulated cycle.
    seeds : sequence of int
        Record seeds.

    Returns
    -------
    float
        [-]
    """
    return float(
        np.mean(
            knock_ratios(
                result,
                seeds,
                structure=structure,
                band=band,
                n_cycles=n_cycles,
                fs=fs,
                maskers=maskers,
            )
        )
    )


def knock_table(
    preset: str = "default",
    speeds_rpm=(1500.0, 2000.0, 3000.0),
    loads_nm=(50.0, 80.0, 110.0),
    clearances_um=(100.0, 200.0, 400.0),
    seeds=KNOCK_SEEDS,
    **kwargs,
) -> list[dict]:
    """The calibration matrix: knock indicator over operating points and clearances.

    For each speed and load: the healthy floor (:func:`rigid_joint_result`, key
    ``clearance_um = None``) and each clearance; one :func:`simulate
    <simulator.cycle.simulate>` per entry, then :func:`knock_ratios` over ``seeds``
    (``kwargs`` go to it).

    Returns
    -------
    list of dict
        Rows with ``speed_rpm``, ``load_nm``, ``clearance_um`` (None: rigid joint),
        ``mean``, ``std`` (over seeds, ddof 0) and ``ratios``.
    """
    from simulator.cycle import simulate
    from simulator.params import OperatingPoint, get_preset

    rows = []
    for n in speeds_rpm:
        for q in loads_nm:
            op = OperatingPoint(n, q)
            p0 = get_preset(preset, solver__points_per_cycle=VIBRATION_POINTS_PER_CYCLE)
            res = [(None, rigid_joint_result(op, p0))]
            for c in clearances_um:
                p = get_preset(
                    preset,
                    bearing__clearance=c * 1e-6,
                    solver__points_per_cycle=VIBRATION_POINTS_PER_CYCLE,
                )
                res.append((c, simulate(op, p)))
            for c, r in res:
                kr = knock_ratios(r, seeds, **kwargs)
                rows.append(
                    {
                        "speed_rpm": float(n),
                        "load_nm": float(q),
                        "clearance_um": None if c is None else float(c),
                        "mean": float(kr.mean()),
                        "std": float(kr.std()),
                        "ratios": kr.tolist(),
                    }
                )
    return rows


@lru_cache(maxsize=1)
def _nominal_structure() -> Structure:
    return Structure.nominal()


# --------------------------------------------------------------------------- CLI entry
_EXTRA_UNITS = {
    "band_hz": "Hz",
    "speed_rpm": "rpm",
    "load_nm": "N m",
    "clearance_um": "um",
    "fs_hz": "Hz",
    "duration_s": "s",
    "record_best_band_hz": "Hz",
    "record_best_kurtosis": "-",
}


def run_vibration(
    speed_rpm: float,
    load_nm: float,
    clearance_um: float,
    *,
    cycles: int = 16,
    seed: int = 0,
    preset: str = "default",
    json_path=None,
    plot_path=None,
) -> dict:
    """Simulate one operating point and analyse its synthesised block vibration.

    The engine is simulated (``preset``, radial clearance ``clearance_um``), a record of
    ``cycles`` cycles is synthesised for the nominal unit (seed ``seed``) and analysed in
    the fixed band :data:`NOMINAL_BAND_HZ` (as :func:`knock_indicator`).

    Parameters
    ----------
    speed_rpm, load_nm : float
        Operating point [rpm, N m].
    clearance_um : float
        Radial clearance [um] (normal: 100).
    cycles : int
        Engine cycles in the record (1-256).
    seed : int
        Seed of the record.
    preset : str
        ``"default"`` or ``"paper"``.
    json_path, plot_path : path-like, optional
        Write the result as JSON / the figure as PNG (both atomically).

    Returns
    -------
    dict
        ``features`` (keyed by :data:`~simulator.features.FEATURE_NAMES`), ``units``
        (features and the other numeric fields), ``band_hz``, ``band_method``, ``seed``,
        ``operating_point``, ``preset``, ``n_cycles``, ``fs_hz``, ``n_samples``,
        ``duration_s``, ``record_best_band_hz`` and ``record_best_kurtosis`` (this record's
        own kurtogram pick, for information), ``structure``.
    """
    from simulator.cycle import simulate
    from simulator.io import write_json
    from simulator.params import OperatingPoint, get_preset

    check_range("clearance_um", clearance_um, 1.0, 2000.0, unit="um")
    cycles = int(check_range("cycles", cycles, 1, 256))
    op = OperatingPoint(speed_rpm, load_nm)
    params = get_preset(
        preset,
        bearing__clearance=float(clearance_um) * 1e-6,
        solver__points_per_cycle=VIBRATION_POINTS_PER_CYCLE,
    )
    result = simulate(op, params)
    structure = _nominal_structure()
    band = NOMINAL_BAND_HZ
    feats, sig = observe(
        result, structure, np.random.default_rng(int(seed)), band=band, n_cycles=cycles,
        return_signal=True,
    )  # fmt: skip
    kg = fast_kurtogram(sig.x, sig.fs, 4) if sig.x.size >= 16 * 2**4 else None
    out = {
        "features": feats,
        "units": {**FEATURE_UNITS, **_EXTRA_UNITS},
        "band_hz": list(band),
        "band_method": "fixed: NOMINAL_BAND_HZ (nominal unit's healthy-baseline kurtogram pick)",
        "seed": int(seed),
        "operating_point": {
            "speed_rpm": float(speed_rpm),
            "load_nm": float(load_nm),
            "clearance_um": float(clearance_um),
        },
        "preset": params.name,
        "structure": "nominal (synthesised)",
        "n_cycles": cycles,
        "fs_hz": float(sig.fs),
        "n_samples": int(sig.x.size),
        "duration_s": float(sig.x.size / sig.fs),
        "record_best_band_hz": list(kg.best_band) if kg is not None else None,
        "record_best_kurtosis": float(kg.best_kurtosis) if kg is not None else None,
    }
    if json_path is not None:
        write_json(json_path, out)
    if plot_path is not None:
        plot_vibration(result, sig, feats, band, kurtogram=kg, path=plot_path)
    return out


# --------------------------------------------------------------------------- figure
def plot_vibration(result, signal: VibrationSignal, features: dict, band, *, kurtogram=None,
                   path=None, samples_per_cycle: int = 512):  # fmt: skip
    """Four-panel figure of one record (like the seed's Figs 13-14 for the envelope).

    (a) acceleration against time; (b) cycle-averaged squared envelope in ``band``
    against the monitored cylinder's crank angle, each cylinder's window shaded and
    labelled; (c) squared envelope spectrum in crank orders; (d) the record's kurtogram
    (kurtosis per level and frequency) with ``band`` marked.

    Parameters
    ----------
    result : CycleResult
        The simulated cycle (for the engine's cylinder order and the title).
    signal : VibrationSignal
        The record.
    features : dict
        Its features (``knock_ratio`` goes into the title).
    band : BandSelection or tuple of float
        The demodulation band [Hz].
    kurtogram : Kurtogram, optional
        Computed from the record if omitted.
    path : path-like, optional
        PNG to write (atomically); the figure is returned either way.
    """
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    b = _band_tuple(band)
    fs = signal.fs
    spc = int(samples_per_cycle)
    se = squared_envelope(signal.x, fs, b)
    _, se_ang = angular_resample(se, signal.t, signal.crank_angle_rad, spc)
    prof = cycle_average(se_ang, spc)
    orders, ses = squared_envelope_order_spectrum(se_ang, spc)
    kg = kurtogram if kurtogram is not None else fast_kurtogram(signal.x, fs, 4)
    cyls, tdc_deg = cylinder_order(result.params.engine)

    fig, axs = plt.subplots(4, 1, figsize=(9, 12))
    a0, a1, a2, a3 = axs
    a0.plot(signal.t, signal.x, lw=0.4, color="C0")
    for k in range(signal.n_cycles):
        tk = np.interp(k * CYCLE_RAD, signal.crank_angle_rad, signal.t)
        a0.axvline(tk, color="C3", lw=0.6, alpha=0.6, zorder=0)
    a0.set_xlabel("time [s]")
    a0.set_ylabel("block acceleration [m/s$^2$]")
    a0.set_title(
        f"(a) synthesised accelerometer record, {signal.n_cycles} cycles at {fs / 1e3:g} kHz "
        f"(red: firing TDC of cyl {cyls[0]})",
        fontsize=9,
    )
    a0.set_xlim(signal.t[0], signal.t[-1])

    ang = np.arange(spc) * (720.0 / spc)
    a1.plot(ang, prof, lw=1.0, color="k")
    w0, w1 = CYLINDER_WINDOW_DEG
    top = float(prof.max()) if prof.size else 1.0
    for i, (c, t) in enumerate(zip(cyls, tdc_deg, strict=True)):
        col = "C3" if i == 0 else f"C{i - 1}"
        for lo, hi in _wrap_window(t + w0, t + w1):
            a1.axvspan(lo, hi, color=col, alpha=0.12 if i else 0.2, lw=0)
        label = f"cyl {c}" + (" (monitored)" if i == 0 else "")
        a1.text((t + 0.5 * (w0 + w1)) % 720.0, 0.97 * top, label, ha="center", va="top",
                fontsize=8, color=col)  # fmt: skip
        a1.axvline(t, color=col, ls=":", lw=0.8)
    a1.set_xlim(0, 720)
    a1.set_xticks(np.arange(0, 721, 90))
    a1.set_xlabel("crank angle of the monitored cylinder [deg] (0 = its firing TDC)")
    a1.set_ylabel("squared envelope [(m/s$^2$)$^2$]")
    a1.set_title(
        f"(b) cycle-averaged squared envelope, band {b[0] / 1e3:.2f}-{b[1] / 1e3:.2f} kHz; "
        f"knock_ratio = {features['knock_ratio']:.2f}",
        fontsize=9,
    )

    keep = orders <= 6.0
    a2.plot(orders[keep], ses[keep], lw=0.8, color="C0")
    for o in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
        a2.axvline(o, color="0.7", ls=":", lw=0.7, zorder=0)
    a2.set_xlim(0, 6)
    a2.set_xlabel("crank order [events per revolution] (engine cycle = 0.5)")
    a2.set_ylabel("SES / mean SE [-]")
    a2.set_title(
        f"(c) squared envelope spectrum; half-order ratio HOR = {features['hor']:.2f}",
        fontsize=9,
    )

    nl = len(kg.levels)
    im = a3.imshow(kg.kurtosis_map, aspect="auto", origin="upper", cmap="viridis",
                   extent=(0, fs / 2e3, nl - 0.5, -0.5), interpolation="nearest")  # fmt: skip
    a3.set_yticks(range(nl))
    a3.set_yticklabels([f"{lv:.1f} ({nb})" for lv, nb in zip(kg.levels, kg.n_bands, strict=True)])
    a3.set_xlabel("frequency [kHz]")
    a3.set_ylabel("level (bands)")
    fig.colorbar(im, ax=a3, label="kurtosis of the band envelope [-]", pad=0.01)
    rows = [i for i, e in enumerate(kg.band_edges_hz) if np.any(np.isclose(e, b[0]))
            and np.any(np.isclose(e, b[1]))]  # fmt: skip
    y0, y1 = (rows[-1] - 0.5, rows[-1] + 0.5) if rows else (-0.5, nl - 0.5)
    a3.add_patch(plt.Rectangle((b[0] / 1e3, y0), (b[1] - b[0]) / 1e3, y1 - y0, fill=False,
                               ec="r", lw=2.0))  # fmt: skip
    kb = kg.best_band
    a3.set_title(
        f"(d) kurtogram of this record (red: fixed band {b[0] / 1e3:.2f}-{b[1] / 1e3:.2f} kHz; "
        f"this record's maximum: {kb[0] / 1e3:.2f}-{kb[1] / 1e3:.2f} kHz, "
        f"K = {kg.best_kurtosis:.2f})",
        fontsize=9,
    )
    for ax in axs[:3]:
        ax.grid(alpha=0.3)
    r = result
    fig.suptitle(
        f"{r.op.speed_rpm:g} rpm / {r.op.load_nm:g} N m / c = "
        f"{r.params.bearing.clearance * 1e6:g} um ({r.params.name} preset), nominal "
        f"SYNTHESISED structure",
        fontsize=10,
    )
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _wrap_window(lo: float, hi: float) -> list[tuple[float, float]]:
    lo, hi = lo % 720.0, hi % 720.0
    if hi == 0.0:
        hi = 720.0
    return [(lo, hi)] if lo < hi else [(lo, 720.0), (0.0, hi)]
