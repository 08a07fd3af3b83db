"""Benchmark sections beyond the simulator, imported by :mod:`agents.benchmark`.

``bench_vibration`` (section ``vibration``); ``bench_env`` (section ``env``) is to follow
in this module. Like the rest of the harness: timed after warm-up, repeated, median
reported; nothing here is asserted in tests.
"""

from __future__ import annotations

import statistics
import time

__all__ = ["bench_vibration"]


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
    band fixed beforehand (:data:`simulator.monitoring.NOMINAL_BAND_HZ`), calibrated
    default maskers, 51.2 kHz. ``total`` times :func:`simulator.monitoring.observe`
    itself; ``synthesis`` (inputs conversion + :func:`~simulator.vibration.synthesize`)
    and ``analysis`` (:func:`~simulator.features.envelope_features`) are timed in a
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


def _steps_per_second(env, action, n_steps):
    """Steps per second under a fixed ``action``, or, with ``action=None``, a seeded
    uniform random action each step (a new set-point every step)."""
    import numpy as np

    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = (
        [action] * n_steps
        if action is not None
        else list(rng.uniform(-1, 1, (n_steps, 2)).astype(np.float32))
    )
    t0 = time.perf_counter()
    for a in acts:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return n_steps / (time.perf_counter() - t0)


def bench_env(quick: bool = False) -> dict:
    """Steps per second of the environment: single env with ``full`` and ``surrogate``
    fidelity, and the batched vector env with 64 sub-envs (steps summed over sub-envs).

    The surrogate uses the ``default`` grid (built and cached on first use: minutes) unless
    ``quick``, which uses the ``coarse`` grid; the action is the mid set-point (2250 rpm,
    80 N m), and the full fidelity is also timed under random actions (a new set-point,
    hence a settling transient, every step).
    """
    import gymnasium as gym
    import numpy as np

    import envs  # noqa: F401 - registers the ids

    grid = "coarse" if quick else "default"
    out = {
        "surrogate_grid": grid,
        "targets": {
            "full_steps_per_s_min": 100,
            "surrogate_steps_per_s_min": 20000,
            "vector64_steps_per_s_min": 200000,
        },
    }
    a = np.zeros(2, dtype=np.float32)
    env = gym.make("bigend/BearingWear-v0", fidelity="surrogate", surrogate_grid=grid)
    _steps_per_second(env, a, 200)
    out["surrogate_steps_per_s"] = _steps_per_second(env, a, 5000 if quick else 30000)
    env = gym.make("bigend/BearingWear-v0", fidelity="full", surrogate_grid=grid)
    _steps_per_second(env, a, 2)
    out["full_steps_per_s"] = _steps_per_second(env, a, 10 if quick else 40)
    out["full_steps_per_s_random_actions"] = _steps_per_second(env, None, 10 if quick else 40)
    vec = gym.make_vec(
        "bigend/BearingWear-v0",
        num_envs=64,
        vectorization_mode="vector_entry_point",
        surrogate_grid=grid,
    )
    acts = np.zeros((64, 2), dtype=np.float32)
    vec.reset(seed=0)
    for _ in range(20):
        vec.step(acts)
    n = 300 if quick else 2000
    t0 = time.perf_counter()
    for _ in range(n):
        vec.step(acts)
    out["vector64_steps_per_s"] = 64 * n / (time.perf_counter() - t0)
    return out
