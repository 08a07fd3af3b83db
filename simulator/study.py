"""The seed paper's 27-condition study (Table III) and its figures.

``run_paper(out_dir)`` simulates 1500/2000/3000 rpm x 50/80/110 N m x 100/200/400 um
for each preset, in parallel over the cores with a progress bar, and writes:

* ``table3.csv`` / ``table3.json``: one row per (preset, condition);
* ``fig01_pressure.png`` ... ``fig12_wear_all.png`` and ``fig_knock_all.png``;
* ``report.md``: ours against the paper side by side.

Every finished condition is cached in ``conditions/`` (JSON summary and NPZ traces,
reused only under the same :func:`condition_key`: parameters, seeds and simulator code;
written atomically), so an interrupted run resumes where it stopped. One parameter set
per preset serves all 27 rows: nothing is tuned per condition.
"""

from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from ._validation import check_choice, check_range
from .io import atomic_write_text, write_json

__all__ = ["CONDITIONS", "PAPER_TABLE3", "run_paper", "simulate_condition"]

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
    from .cycle import simulate
    from .params import OperatingPoint
    from .wear import cycle_wear

    t0 = time.perf_counter()
    params = _condition_params(preset, clearance_um)
    res = simulate(OperatingPoint(speed, load), params)
    w = cycle_wear(res)
    s = res.summary()
    knock = float("nan")
    try:
        from .monitoring import knock_indicator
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


def _cache_paths(out_dir, preset, no):
    d = os.path.join(out_dir, "conditions")
    base = os.path.join(d, f"{preset}_{no:02d}")
    return base + ".json", base + ".npz"


def _save_condition(out_dir, row, traces):
    jpath, npath = _cache_paths(out_dir, row["preset"], row["no"])
    os.makedirs(os.path.dirname(jpath), exist_ok=True)
    tmp = npath + f".tmp{os.getpid()}.npz"
    np.savez_compressed(tmp, **traces)
    os.replace(tmp, npath)
    write_json(jpath, row)  # JSON last: its presence marks the condition complete


def _condition_params(preset: str, clearance_um: float):
    """Parameters of one study condition: the preset at the clearance, with the 0.125 deg
    output the knock indicator needs to resolve the impact (monitoring.py)."""
    from .monitoring import VIBRATION_POINTS_PER_CYCLE
    from .params import get_preset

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

    from .io import code_digest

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


def _load_condition(out_dir, preset, no, key=None):
    jpath, npath = _cache_paths(out_dir, preset, no)
    if not (os.path.exists(jpath) and os.path.exists(npath)):
        return None
    with open(jpath) as fh:
        row = json.load(fh)
    if key is not None and row.get("cache_key") != key:
        return None  # computed from other parameters or code: recompute
    with np.load(npath) as z:
        traces = {k: z[k] for k in z.files}
    return row, traces


def _worker(args):
    return simulate_condition(*args)


def run_paper(
    out_dir,
    presets=("paper", "default"),
    workers: int | None = None,
    progress: bool = True,
    knock_seeds: int = 3,
) -> dict:
    """Run the 27-condition study for each preset and write tables, figures and report.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created).
    presets : sequence of str
        ``"paper"`` and/or ``"default"``.
    workers : int, optional
        Worker processes (default: the number of cores).
    progress : bool
        Show a progress bar on stderr.
    knock_seeds : int
        Vibration seeds averaged for the knock indicator (0 to skip).
    """
    t0 = time.perf_counter()
    presets = tuple(presets)
    for p in presets:
        check_choice("preset", p, {"paper", "default"})
    workers = int(check_range("workers", workers or os.cpu_count() or 1, 1, 64))
    os.makedirs(out_dir, exist_ok=True)
    results: dict[tuple, tuple] = {}
    todo = []
    for p in presets:
        for no, s, l, c in CONDITIONS:
            cached = _load_condition(out_dir, p, no, condition_key(p, no, knock_seeds))
            if cached is not None:
                results[(p, no)] = cached
            else:
                todo.append((p, no, s, l, c, knock_seeds))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=len(presets) * len(CONDITIONS),
            initial=len(results),
            unit="sim",
            desc="paper study",
            dynamic_ncols=True,
        )
    if todo:
        if workers == 1:
            for args in todo:
                row, tr = _worker(args)
                _save_condition(out_dir, row, tr)
                results[(row["preset"], row["no"])] = (row, tr)
                if bar:
                    bar.update(1)
        else:
            with ProcessPoolExecutor(max_workers=workers) as ex:
                futs = [ex.submit(_worker, a) for a in todo]
                for f in as_completed(futs):
                    row, tr = f.result()
                    _save_condition(out_dir, row, tr)
                    results[(row["preset"], row["no"])] = (row, tr)
                    if bar:
                        bar.update(1)
    if bar:
        bar.close()
    rows = [results[(p, no)][0] for p in presets for no, *_ in CONDITIONS]
    _write_tables(out_dir, rows)
    from .study_report import write_figures, write_report

    figs = write_figures(out_dir, presets, results)
    summary = write_report(out_dir, presets, rows, figs, wall_s=time.perf_counter() - t0)
    return summary


def _write_tables(out_dir, rows):
    import pandas as pd

    rows = [{k: v for k, v in r.items() if k != "cache_key"} for r in rows]
    df = pd.DataFrame(rows)
    from .io import write_dataframe_csv

    write_dataframe_csv(os.path.join(out_dir, "table3.csv"), df)
    write_json(os.path.join(out_dir, "table3.json"), rows)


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


__all__ += ["pattern_match"]
_ = atomic_write_text  # re-exported for the report module
