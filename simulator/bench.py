"""Benchmarks of the simulator (sections ``simulator`` and ``vibration`` of ``bigend
benchmark``; :mod:`agents.bench` composes the sections and writes the JSON).

Each section measures after JIT warm-up, repeats, and reports the median; nothing here
is asserted in tests: performance is reported, not tested.

simulator
    ms per 720 deg cycle at 3000 rpm / 110 N m / 400 um for ``mobility``, ``coupled``
    (compiled RODAS3), ``reference`` (SciPy Radau, rtol 1e-8, plain-Python/numpy
    right-hand side: run in a subprocess with ``NUMBA_DISABLE_JIT=1``) and
    ``reference_compiled`` (the same Radau at the same tolerance with the compiled
    right-hand side and the analytic Jacobian, in-process), and the minimum film
    thickness each finds.
vibration
    ms to turn one simulated cycle into the features of a 16-cycle observation.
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

__all__ = ["machine_info", "bench_simulator", "bench_vibration"]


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


def _record(out, key, ref, method, **extra):
    """Time [ms], minimum film [um] and solver statistics of a reference run, under ``key``."""
    out["cycle_ms"][key] = 1e3 * ref["wall_s"]
    out["hmin_um"][key] = ref["hmin_um"]
    out[key] = {"method": method, "rtol": 1e-8, **extra, "steps": ref["steps"], "nfev": ref["nfev"]}


def bench_simulator(quick=False) -> dict:
    """The ``simulator`` section (see the module docstring)."""
    import numpy as np

    from simulator.dynamics.cycle import simulate
    from simulator.dynamics.reference import reference_cycle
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
            "simulator.dynamics.reference",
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
    _record(out, "reference", ref, "scipy solve_ivp Radau", numba_disabled=ref["numba_disabled"])
    # the same Radau, tolerance and start, with the compiled right-hand side and the
    # analytic Jacobian (in-process; one timed run: it takes about a second)
    pc = base.with_(options__dynamics="coupled")
    refc = reference_cycle(op, pc, state[0], np.array(state[1:]), rtol=1e-8, analytic_jacobian=True)
    method = "scipy solve_ivp Radau, compiled right-hand side, analytic Jacobian"
    _record(out, "reference_compiled", refc, method)
    out["reference_compiled"]["njev"] = refc["njev"]
    out["speedup_coupled_vs_reference"] = out["cycle_ms"]["reference"] / out["cycle_ms"]["coupled"]
    out["speedup_coupled_vs_reference_compiled"] = (
        out["cycle_ms"]["reference_compiled"] / out["cycle_ms"]["coupled"]
    )
    out["hmin_rel_diff_coupled_vs_reference"] = (
        abs(out["hmin_um"]["coupled"] - ref["hmin_um"]) / ref["hmin_um"]
    )
    out["hmin_rel_diff_coupled_vs_reference_compiled"] = (
        abs(out["hmin_um"]["coupled"] - refc["hmin_um"]) / refc["hmin_um"]
    )
    out["targets"] = {
        "mobility_cycle_ms_max": 2.0,
        "coupled_cycle_ms_max": 50.0,
        "coupled_speedup_min": 100.0,
        "hmin_rel_diff_max": 0.01,
    }
    return out


def _observe_split(result, structure, band, rng, n_cycles, fs):
    """One observation as ``observe`` runs it, timed in two parts: synthesis, analysis."""
    from simulator.vibration.features import envelope_features
    from simulator.vibration.monitoring import cylinder_order, vibration_inputs
    from simulator.vibration.synthesis import synthesize

    t0 = time.perf_counter()
    sig = synthesize(vibration_inputs(result), structure, rng, n_cycles=n_cycles, fs=fs)
    t1 = time.perf_counter()
    envelope_features(
        sig.x, sig.fs, sig.crank_angle_rad, band, cylinder_order(result.params.engine)[1], 0,
        result.op.speed_rpm, result.op.load_nm,
    )  # fmt: skip
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, sig.x.size


def bench_vibration(quick: bool = False) -> dict:
    """ms to turn one simulated cycle into the features of a 16-cycle observation.

    Default preset, 3000 rpm / 110 N m / 400 um (and the same at 2000 rpm), nominal unit,
    band fixed beforehand (:data:`simulator.vibration.monitoring.NOMINAL_BAND_HZ`), calibrated
    default maskers, 51.2 kHz. ``total`` times :func:`simulator.vibration.monitoring.observe`
    itself; ``synthesis`` (inputs conversion + :func:`~simulator.vibration.synthesis.synthesize`)
    and ``analysis`` (:func:`~simulator.vibration.features.envelope_features`) are timed in a
    separate loop of the same steps. Each after 10 warm-up observations (FRF cache,
    window masks); median over ``repeats``.
    """
    import numpy as np

    from simulator.dynamics.cycle import simulate
    from simulator.params import OperatingPoint, default_preset
    from simulator.vibration.monitoring import NOMINAL_BAND_HZ, observe
    from simulator.vibration.structure import Structure

    n_cycles, fs = 16, 51200.0
    repeats = 30 if quick else 200
    structure = Structure.nominal()
    band = NOMINAL_BAND_HZ
    params = default_preset(bearing__clearance=400e-6)
    out = {
        "operating_point": {"speed_rpm": 3000, "load_nm": 110, "clearance_um": 400},
        "preset": params.name,
        "n_cycles": n_cycles,
        "fs_hz": fs,
        "band_hz": list(band),
        "repeats": repeats,
        "targets": {"observe_ms_max_3000rpm": 8.0},
    }
    for rpm in (3000, 2000):
        result = simulate(OperatingPoint(rpm, 110), params)
        rng = np.random.default_rng(0)
        for _ in range(10):
            observe(result, structure, rng, band=band, n_cycles=n_cycles, fs=fs)
        tot = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            observe(result, structure, rng, band=band, n_cycles=n_cycles, fs=fs)
            tot.append(time.perf_counter() - t0)
        syn, ana = [], []
        for _ in range(repeats):
            a, b, n = _observe_split(result, structure, band, rng, n_cycles, fs)
            syn.append(a)
            ana.append(b)
        out[f"{rpm}rpm"] = {
            "n_samples": int(n),
            "observe_ms": 1e3 * statistics.median(tot),
            "observe_ms_p90": 1e3 * float(np.percentile(tot, 90)),
            "synthesis_ms": 1e3 * statistics.median(syn),
            "analysis_ms": 1e3 * statistics.median(ana),
        }
    out["observe_ms"] = out["3000rpm"]["observe_ms"]
    return out
