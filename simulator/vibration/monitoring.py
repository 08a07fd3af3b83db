"""Condition monitoring of the simulated engine: one cycle -> accelerometer features.

The integration layer between the engine simulator
(:func:`simulator.dynamics.cycle.simulate`) and the vibration pipeline
(:mod:`simulator.vibration.synthesis`, :mod:`simulator.vibration.envelope`,
:mod:`simulator.vibration.features`):

* :func:`vibration_inputs` turns a :class:`~simulator.dynamics.result.CycleResult` into
  :class:`~simulator.vibration.synthesis.VibrationInputs` (the monitored big-end film
  force, all four cylinder pressures, crank speed);
* :func:`select_band` fixes a unit's demodulation band once, from a HEALTHY baseline
  (normal clearance) with the fast kurtogram, or as a fixed modal band;
* :func:`observe` is the per-step fast path of the Gymnasium environment: synthesise a
  16-cycle record and return the named features
  (:data:`~simulator.vibration.features.FEATURE_NAMES`);
* :func:`knock_indicator` is the mean ``knock_ratio`` over a few seeds with the nominal
  structure and band (for the paper table).

What ``bigend vibration`` runs (JSON and figure) is :mod:`simulator.vibration.report`.
Everything structural is SYNTHESISED (``docs/vibration.md``): the calibration of the
default :class:`~simulator.vibration.structure.MaskerParams` against this simulator is
documented there, with its table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from simulator._validation import check_range
from simulator.vibration.envelope import Kurtogram, _check_band, fast_kurtogram, fixed_modal_bands
from simulator.vibration.features import envelope_features
from simulator.vibration.structure import CYCLE_RAD, N_CYL, PATHS, MaskerParams, Structure
from simulator.vibration.synthesis import VibrationInputs, synthesize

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
    """The simulated cycle as :class:`~simulator.vibration.synthesis.VibrationInputs`.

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

    Runs :func:`~simulator.dynamics.cycle.simulate` with ``dynamics="mobility"``, whose ``fx, fy``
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
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset

    op = op if isinstance(op, OperatingPoint) else OperatingPoint(*op)
    p = params or default_preset()
    p = p.with_(options__dynamics="mobility", solver__mobility_points=p.solver.points_per_cycle)
    return simulate(op, p)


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
    (``rng``); the fast kurtogram (:func:`~simulator.vibration.envelope.fast_kurtogram`, ``nlevel``
    levels) of each is computed and the band kurtosis averaged over records; the band of
    largest mean kurtosis whose lower edge is at least ``f_min_hz`` is chosen. Averaging
    steadies the pick; ``f_min_hz`` (default 800 Hz, the lowest synthesised mode) leaves
    out the bands that reach down to DC, whose kurtosis is that of the periodic,
    deterministic low-frequency combustion response, not of transients.

    ``method="modal"``: a fixed band around one structural mode, from
    :func:`~simulator.vibration.envelope.fixed_modal_bands` applied to that one mode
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
        from simulator.dynamics.cycle import simulate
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
    :func:`~simulator.vibration.synthesis.synthesize` (the structure caches its FRF at the DFT bins
    per record length), then :func:`~simulator.vibration.features.envelope_features` in the unit's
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
        Also return the :class:`~simulator.vibration.synthesis.VibrationSignal`.
    return_profile : bool
        Also return the cycle-averaged squared envelope against crank angle (512
        points per 720 deg, :func:`~simulator.vibration.features.envelope_features`).

    Returns
    -------
    dict of str to float, or a tuple
        Features keyed by :data:`~simulator.vibration.features.FEATURE_NAMES`; with either flag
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
    <simulator.dynamics.cycle.simulate>` per entry, then :func:`knock_ratios` over ``seeds``
    (``kwargs`` go to it).

    Returns
    -------
    list of dict
        Rows with ``speed_rpm``, ``load_nm``, ``clearance_um`` (None: rigid joint),
        ``mean``, ``std`` (over seeds, ddof 0) and ``ratios``.
    """
    from simulator.dynamics.cycle import simulate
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
