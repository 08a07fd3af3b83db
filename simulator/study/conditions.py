"""The seed paper's 27 conditions (Table III) and the simulation of one of them.

1500/2000/3000 rpm x 50/80/110 N m x 100/200/400 um; the paper's printed values
(:data:`PAPER_TABLE3` and the figures' maxima) to compare with; :func:`condition_key`
keys a cached condition by its parameters, seeds and the simulator's code.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np

__all__ = [
    "pattern_match",
]


SPEEDS = (1500, 2000, 3000)


LOADS = (50, 80, 110)


CLEARANCES_UM = (100, 200, 400)


#: Seed Table III wear rates [mm^3/s], row order (speed, load, clearance).
PAPER_TABLE3 = (
    0,
    0,
    7.55e-07,
    0,
    0,
    7.91e-07,
    0,
    0,
    1.06e-06,
    0,
    3.00e-07,
    1.26e-06,
    0,
    2.40e-07,
    1.32e-06,
    0,
    2.06e-07,
    1.98e-06,
    0,
    1.40e-06,
    3.31e-06,
    0,
    1.39e-06,
    3.29e-06,
    0,
    1.65e-06,
    3.39e-06,
)


CONDITIONS = tuple(
    (i + 1, s, l, c)
    for i, (s, l, c) in enumerate((s, l, c) for s in SPEEDS for l in LOADS for c in CLEARANCES_UM)
)


#: The paper's reported numbers checked in the report.
PAPER_HMIN_WORST_UM = 0.32459  # 3000 rpm / 110 N m / 400 um (Section IV-C)


PAPER_U_MAX = {3000: 10.5508, 2000: 6.7012}  # 80 N m / 200 um (Figs 7-8)


PAPER_V_MAX = {3000: 0.0743, 2000: 0.0498}


_TRACE_KEYS = (
    "crank_deg",
    "time_s",
    "force",
    "hmin",
    "sliding_velocity",
    "normal_velocity",
    "gas_pressure",
    "eccentricity",
)


def simulate_condition(
    preset: str, no: int, speed: float, load: float, clearance_um: float, knock_seeds: int = 3
) -> tuple[dict, dict]:
    """Simulate one Table III condition; returns (row, traces)."""
    from simulator.bearing.wear import cycle_wear
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint

    t0 = time.perf_counter()
    params = _condition_params(preset, clearance_um)
    res = simulate(OperatingPoint(speed, load), params)
    w = cycle_wear(res)
    s = res.summary()
    knock = float("nan")
    try:
        from simulator.vibration.monitoring import knock_indicator
    except ImportError:  # vibration integration not available
        knock_indicator = None
    if knock_indicator is not None and knock_seeds > 0:
        knock = float(knock_indicator(res, seeds=range(knock_seeds)))
    row = {
        "cache_key": condition_key(preset, no, knock_seeds),
        "preset": preset,
        "no": no,
        "speed_rpm": speed,
        "load_nm": load,
        "clearance_um": clearance_um,
        "hmin_um": s["hmin_um"],
        "hmin_crank_deg": s["hmin_crank_deg"],
        "force_max_N": s["force_max_N"],
        "U_max_m_s": s["U_max_m_s"],
        "V_max_m_s": s["V_max_m_s"],
        "wear_rate_paper_mm3_s": w.mean_rate_paper_mm3_s,
        "wear_rate_mixed_mm3_s": w.mean_rate_mixed_mm3_s,
        "paper_wear_rate_mm3_s": PAPER_TABLE3[no - 1],
        "knock_indicator": knock,
        "mean_speed_rpm": s["mean_speed_rpm"],
        "mean_brake_torque_Nm": s["mean_brake_torque_Nm"],
        "peak_pressure_bar": s["peak_pressure_bar"],
        "force_model": s["force_model"],
        "dynamics": s["dynamics"],
        "wall_s": time.perf_counter() - t0,
    }
    traces = {k: np.asarray(getattr(res, k)) for k in _TRACE_KEYS}
    traces["rate_paper"] = w.rate_paper
    traces["rate_mixed"] = w.rate_mixed
    traces["pressure_theta"] = res.pressure.theta
    traces["pressure_p"] = res.pressure.p
    return row, traces


def _condition_params(preset: str, clearance_um: float):
    """Parameters of one study condition: the preset at the clearance, with the 0.125 deg
    output the knock indicator needs to resolve the impact (monitoring.py)."""
    from simulator.params import get_preset
    from simulator.vibration.monitoring import VIBRATION_POINTS_PER_CYCLE

    return get_preset(
        preset,
        bearing__clearance=clearance_um * 1e-6,
        solver__points_per_cycle=VIBRATION_POINTS_PER_CYCLE,
    )


def condition_key(preset: str, no: int, knock_seeds: int) -> str:
    """What a cached condition was computed from: the condition, the preset's
    parameters, the knock seeds and the simulator's code (:func:`simulator.io.code_digest`).
    A cached result is reused only under the same key."""
    import hashlib

    from simulator.io import code_digest

    _, s, l, c = CONDITIONS[no - 1]
    blob = json.dumps(
        {
            "condition": [preset, no, s, l, c],
            "params": _condition_params(preset, c).to_dict(),
            "knock_seeds": int(knock_seeds),
            "code": code_digest(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def pattern_match(rows, key="wear_rate_paper_mm3_s"):
    """Rows whose zero / non-zero wear agrees with Table III, and the mismatches."""
    match, mism = 0, []
    for r in rows:
        ours = r[key] > 0
        theirs = r["paper_wear_rate_mm3_s"] > 0
        if ours == theirs:
            match += 1
        else:
            mism.append(r)
    return match, mism


def _fmt(x, nd=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if x == 0:
        return "0"
    return f"{x:.{nd}g}"
