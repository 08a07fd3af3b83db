"""Benchmarks behind ``bigend benchmark`` (and ``experiments/benchmark.py``).

Each section measures after JIT warm-up, repeats, and reports the median; the JSON
records the machine. Nothing here is asserted in tests: performance is reported, not
tested.

Sections
--------
simulator
    ms per 720 deg cycle at 3000 rpm / 110 N m / 400 um for ``mobility``, ``coupled``
    (compiled RODAS3) and ``reference`` (SciPy Radau, rtol 1e-8, plain-Python/numpy
    right-hand side: run in a subprocess with ``NUMBA_DISABLE_JIT=1``), and the minimum
    film thickness each finds.
vibration
    ms to turn one simulated cycle into the features of a 16-cycle observation.
env
    environment steps per second (single env, both fidelities; vector env of 64).
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

__all__ = ["run_benchmark", "machine_info"]

SECTIONS = ("simulator", "vibration", "env")


def machine_info() -> dict:
    import numpy as np

    info = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu_model"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def _median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def bench_simulator(quick=False) -> dict:
    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset

    op = OperatingPoint(3000, 110)
    base = default_preset(bearing__clearance=400e-6)
    out = {
        "operating_point": {"speed_rpm": 3000, "load_nm": 110, "clearance_um": 400},
        "force_model": base.options.force_model,
        "cycle_ms": {},
        "hmin_um": {},
    }
    reps = 3 if quick else 9
    results = {}
    for dyn in ("mobility", "coupled"):
        p = base.with_(options__dynamics=dyn)
        ncyc = p.solver.warmup_cycles + 1
        simulate(op, p)  # JIT warm-up
        # a mobility run takes ~5 ms: many more repeats, so that a burst of load on a
        # shared machine cannot move the median
        n_rep = reps * 5 if dyn == "mobility" else reps
        dt = _median_time(lambda p=p, dyn=dyn: results.__setitem__(dyn, simulate(op, p)), n_rep)
        out["cycle_ms"][dyn] = 1e3 * dt / ncyc
        out["hmin_um"][dyn] = results[dyn].hmin_um
        out.setdefault("cycles_per_run", {})[dyn] = ncyc
    rc = results["coupled"]
    th0 = 4 * math.pi * rc.params.solver.warmup_cycles
    state = [th0] + [float(v) for v in rc.state_start]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "ref.json")
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        cmd = [
            sys.executable,
            "-m",
            "simulator.reference",
            "--speed-rpm",
            "3000",
            "--load-nm",
            "110",
            "--clearance-um",
            "400",
            "--preset",
            base.name,
            "--state",
            json.dumps(state),
            "--rtol",
            "1e-8",
            "--json",
            path,
        ]
        subprocess.run(cmd, check=True, env=env)
        with open(path) as fh:
            ref = json.load(fh)
    out["cycle_ms"]["reference"] = 1e3 * ref["wall_s"]
    out["hmin_um"]["reference"] = ref["hmin_um"]
    out["reference"] = {
        "method": "scipy solve_ivp Radau",
        "rtol": 1e-8,
        "numba_disabled": ref["numba_disabled"],
        "steps": ref["steps"],
        "nfev": ref["nfev"],
    }
    out["speedup_coupled_vs_reference"] = out["cycle_ms"]["reference"] / out["cycle_ms"]["coupled"]
    out["hmin_rel_diff_coupled_vs_reference"] = (
        abs(out["hmin_um"]["coupled"] - ref["hmin_um"]) / ref["hmin_um"]
    )
    out["targets"] = {
        "mobility_cycle_ms_max": 2.0,
        "coupled_cycle_ms_max": 50.0,
        "coupled_speedup_min": 100.0,
        "hmin_rel_diff_max": 0.01,
    }
    return out


def run_benchmark(path, quick=False, sections=None) -> dict:
    """Run the chosen sections and write the JSON atomically to ``path``."""
    from simulator.io import write_json

    chosen = list(sections) if sections else list(SECTIONS)
    bad = [s for s in chosen if s not in SECTIONS]
    if bad:
        raise ValueError(f"unknown benchmark section(s) {bad}; choose from {list(SECTIONS)}")
    out = {"machine": machine_info(), "quick": bool(quick)}
    if "simulator" in chosen:
        sim = bench_simulator(quick)
        out.update({"cycle_ms": sim.pop("cycle_ms"), "hmin_um": sim.pop("hmin_um")})
        out["simulator"] = sim
    if "vibration" in chosen:
        try:
            from agents.bench_extra import bench_vibration
        except ImportError:
            bench_vibration = None
        if bench_vibration is not None:
            out["vibration"] = bench_vibration(quick)
    if "env" in chosen:
        try:
            from agents.bench_extra import bench_env
        except ImportError:
            bench_env = None
        if bench_env is not None:
            out["env"] = bench_env(quick)
    write_json(path, out)
    return out
