"""What the full simulator computes at one node of the surrogate table (the build's worker).

Kept apart from :mod:`envs.surrogate` so that the table's cache key hashes exactly the code
a table's contents depend on: this module, the simulator's physics subpackages and the
base parameters (:func:`envs.surrogate.physics_digest`), not the loading and
interpolation code around them.

The feature bank
----------------
At every node the full vibration pipeline (:func:`simulator.vibration.monitoring.observe`)
is run for ``1 + n_structures`` structures (index 0 the nominal unit in the nominal band,
then :func:`bank_structures`' sampled units, each in the band
:func:`simulator.vibration.monitoring.select_band` picks for it from the healthy baseline,
as the full fidelity does per unit) and ``n_windows`` windows each. Windows use common
random numbers: window ``w`` of structure ``s`` is seeded ``[WINDOW_SEED, s, w]`` at every
node, so the bank varies smoothly from node to node and interpolating it between nodes
does not average independent noise away. Stored in the transformed space
(:data:`LOG_FEATURES`: log of the positive features, skewness as it is):

* ``feat_mu`` (S, F): each structure's mean over its windows;
* ``feat_res`` (S * W, F): every window's residual from its structure's mean.

A surrogate draw is ``mu[s]`` interpolated multilinearly at the query, plus one residual
vector of one corner of the query's cell (:func:`envs._interp.draw_features`), mapped
back. The mean over windows carries a share 1 / W of the window variance and the residuals
(W - 1) / W of it, so the draws have the bank's total variance (units plus windows), and
each residual is a whole full-pipeline vector: its correlations and skew are the
simulator's.
"""

from __future__ import annotations

import numpy as np

from simulator.vibration.features import FEATURE_NAMES

__all__ = [
    "LOG_FEATURES",
    "STRUCTURE_SEED",
    "WINDOW_SEED",
    "bank_structures",
    "bank_bands",
    "node_job",
    "to_transformed",
    "from_transformed",
]

#: Seed root of the bank's sampled structures (structure s >= 1: ``[STRUCTURE_SEED, s]``).
STRUCTURE_SEED = 20_251_101
#: Seed root of the bank's windows (``[WINDOW_SEED, s, w]``, the same at every node).
WINDOW_SEED = 1000

#: True for the features stored as logs (all positive in the pipeline: RMS levels, form
#: factors, Pearson kurtosis >= 1, spectra, peaks and ratios); skewness is signed, and speed
#: and load are the set-points, not drawn.
LOG_FEATURES = np.array(
    [n not in ("skewness", "speed_rpm", "load_nm") for n in FEATURE_NAMES], dtype=bool
)
_SETPOINTS = np.array([n in ("speed_rpm", "load_nm") for n in FEATURE_NAMES], dtype=bool)
#: Floor of a positive feature before its log (far below any value the pipeline gives).
_LOG_FLOOR = 1e-12


def to_transformed(feats):
    """Features (..., F) in the bank's space: log of :data:`LOG_FEATURES`, set-points 0."""
    x = np.array(feats, dtype=np.float64)
    x[..., LOG_FEATURES] = np.log(np.maximum(x[..., LOG_FEATURES], _LOG_FLOOR))
    x[..., _SETPOINTS] = 0.0
    return x


def from_transformed(x):
    """Inverse of :func:`to_transformed` (set-points stay 0)."""
    f = np.array(x, dtype=np.float64)
    f[..., LOG_FEATURES] = np.exp(f[..., LOG_FEATURES])
    return f


def bank_structures(n_structures: int):
    """The bank's structures: nominal first, then ``n_structures`` sampled units."""
    from simulator.vibration.structure import Structure

    out = [Structure.nominal()]
    for s in range(1, n_structures + 1):
        out.append(Structure.sample(np.random.default_rng([STRUCTURE_SEED, s])))
    return out


def bank_bands(structures):
    """Demodulation band [Hz] of each bank structure: nominal band for index 0, else what
    :func:`~simulator.vibration.monitoring.select_band` picks from the healthy baseline
    (seeded ``[STRUCTURE_SEED, s, 1]``, its default records), as the full fidelity does
    for its units."""
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset
    from simulator.vibration.monitoring import (
        BASELINE_OP,
        NOMINAL_BAND_HZ,
        NORMAL_CLEARANCE_M,
        select_band,
    )

    base = simulate(
        OperatingPoint(*BASELINE_OP), default_preset(bearing__clearance=NORMAL_CLEARANCE_M)
    )
    bands = [tuple(float(v) for v in NOMINAL_BAND_HZ)]
    for s, st in enumerate(structures[1:], start=1):
        sel = select_band(st, np.random.default_rng([STRUCTURE_SEED, s, 1]), baseline=base)
        bands.append(tuple(float(v) for v in sel.band_hz))
    return bands


_STRUCT_CACHE: dict = {}


def _structures(n_structures):
    if n_structures not in _STRUCT_CACHE:
        _STRUCT_CACHE[n_structures] = bank_structures(n_structures)
    return _STRUCT_CACHE[n_structures]


def node_job(args):
    """Full-simulator response at one node (runs in a worker process).

    Parameters
    ----------
    args : tuple
        ``((speed_rpm, load_nm, clearance [m], viscosity [Pa s]), roughness axis [m],
        n_structures, n_windows, bands, n_cycles, fs [Hz])``.

    Returns
    -------
    dict
        ``log_rate`` (R,) log wear rate [log m^3/s] on the roughness axis, ``hmin`` [m],
        ``hmin_shell_deg``, ``eccentricity``, ``feat_mu`` (S, F), ``feat_res`` (S W, F)
        (transformed space), ``feat_mean``, ``feat_std`` (F,) over the bank in feature
        units, ``se_profile`` (P,) of the nominal structure's windows.
    """
    (speed, load, clearance, viscosity), grid_rough, n_struct, n_win, bands, n_cycles, fs = args
    from simulator.bearing.wear import mixed_wear_rate
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset
    from simulator.vibration.monitoring import observe

    from .backend import se_profile

    base = default_preset()
    rough_nom = grid_rough[len(grid_rough) // 2]
    params = base.with_(
        bearing__clearance=clearance,
        bearing__viscosity=viscosity,
        surface__roughness=rough_nom,
        solver__rtol=1e-5,
    )
    res = simulate(OperatingPoint(speed, load), params)
    from dataclasses import replace

    rates = [
        mixed_wear_rate(replace(res, params=params.with_(surface__roughness=sig)))
        for sig in grid_rough
    ]
    structures = _structures(n_struct)
    nf = len(FEATURE_NAMES)
    raw = np.empty((n_struct + 1, n_win, nf))
    profs = []
    for s, st in enumerate(structures):
        for w in range(n_win):
            rng = np.random.default_rng([WINDOW_SEED, s, w])
            f, prof = observe(
                res, st, rng, band=bands[s], n_cycles=n_cycles, fs=fs, return_profile=True
            )
            raw[s, w] = [f[k] for k in FEATURE_NAMES]
            if s == 0:
                profs.append(se_profile(prof))
    x = to_transformed(raw)
    mu = x.mean(axis=1)
    resid = (x - mu[:, None, :]).reshape(-1, nf)
    flat = raw.reshape(-1, nf)
    i = int(np.argmin(res.hmin))
    return {
        "log_rate": np.log(np.maximum(np.array(rates), 1e-40)),
        "hmin": min(float(res.hmin.min()), res.h_min_fine),
        "hmin_shell_deg": float(res.hmin_shell_deg[i]),
        "eccentricity": float(res.eccentricity[i]),
        "feat_mu": mu.astype(np.float32),
        "feat_res": resid.astype(np.float16),
        "feat_mean": flat.mean(axis=0),
        "feat_std": flat.std(axis=0),
        "se_profile": np.mean(profs, axis=0).astype(np.float32),
    }
