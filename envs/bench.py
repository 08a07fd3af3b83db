"""Benchmark of the environments (section ``env`` of ``bigend benchmark``;
:mod:`agents.bench` composes the sections and writes the JSON).

Timed after warm-up; the vector env's rates are the median of 5 runs (a run is under a
second), the single env's one long run; nothing here is asserted in tests.
"""

from __future__ import annotations

import time

__all__ = ["bench_env"]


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


def first_make_seconds(grid: str = "default") -> float:
    """Seconds from a fresh interpreter's ``gym.make("bigend/BearingWear-v1")`` to its
    first observation with ``BIGEND_CACHE_DIR`` an empty folder (the shipped table, or a
    build where none matches), measured in a subprocess."""
    import os
    import subprocess
    import sys
    import tempfile

    code = (
        "import time; t = time.perf_counter(); import gymnasium as gym, envs; "
        f"e = gym.make(envs.ENV_ID, surrogate_grid={grid!r}); e.reset(seed=0); "
        "print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "BIGEND_CACHE_DIR": d}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    return float(out.stdout.strip().splitlines()[-1])


#: The nominal unit of ``nominal_life_h`` (the middle of the per-unit draws).
NOMINAL_UNIT = {
    "clearance_um": 100.0,
    "viscosity_pas": 0.0115,
    "roughness_um": 0.35,
    "wear_multiplier": 1.0,
    "structure_seed": 0,
}


def bench_env(quick: bool = False) -> dict:
    """Steps per second of the environment: single env with ``full`` and ``surrogate``
    fidelity, and the batched vector env with 64 sub-envs (steps summed over sub-envs), for
    v1 (plain keys) and v0 (``v0_`` keys); and v1's ``nominal_life_h``.

    The surrogate uses the ``default`` grid (built and cached on first use: minutes) unless
    ``quick``, which uses the ``coarse`` grid; the action is the mid set-point (2250 rpm,
    80 N m), and the full fidelity is also timed under random actions (a new set-point,
    hence a settling transient, every step). v1's vector env: ``vector64_steps_per_s``
    with its default ``parallel="auto"`` (``vector64_parallel``: what it chose),
    ``vector64_serial_steps_per_s`` with ``parallel=False`` and
    ``vector64_parallel_steps_per_s`` with ``parallel=True`` (numba's threads:
    ``numba_threads``, ``numba_threading_layer``, ``threads_wait_passive``).
    """
    import gymnasium as gym
    import numpy as np

    import envs  # noqa: F401 - registers the ids

    grid = "coarse" if quick else "default"
    out = {
        "surrogate_grid": grid,
        # issue 10's speed guarantees (kept from v0), at the held mid set-point
        "targets": {
            "full_steps_per_s_min": 100,
            "surrogate_steps_per_s_min": 30000,
            "vector64_steps_per_s_min": 300000,
        },
    }
    out["first_make_s"] = first_make_seconds(grid)
    from envs import ENV_ID, ENV_ID_V0, ENV_ID_V2

    # the nominal unit's life at the moderate duty: the RUL of holding the mid set-point
    # (2250 rpm / 80 N m) from new, under the expected wear coefficient (v1's and v2's
    # reset info)
    for env_id, prefix in ((ENV_ID, ""), (ENV_ID_V2, "v2_")):
        env = gym.make(env_id, surrogate_grid=grid)
        _, info = env.reset(seed=0, options=NOMINAL_UNIT)
        out[f"{prefix}nominal_life_h"] = float(info["rul_h"])
        out[f"{prefix}nominal_life_failure"] = info["failure_mode_next"]
    out["nominal_unit"] = dict(NOMINAL_UNIT)
    for env_id, prefix in ((ENV_ID, ""), (ENV_ID_V2, "v2_"), (ENV_ID_V0, "v0_")):
        a = np.zeros(2, dtype=np.float32)
        env = gym.make(env_id, fidelity="surrogate", surrogate_grid=grid)
        _steps_per_second(env, a, 200)
        out[f"{prefix}surrogate_steps_per_s"] = _steps_per_second(env, a, 5000 if quick else 30000)
        env = gym.make(env_id, fidelity="full", surrogate_grid=grid)
        _steps_per_second(env, a, 2)
        out[f"{prefix}full_steps_per_s"] = _steps_per_second(env, a, 10 if quick else 40)
        out[f"{prefix}full_steps_per_s_random_actions"] = _steps_per_second(
            env, None, 10 if quick else 40
        )
        n = 300 if quick else 2000
        if prefix:
            out[f"{prefix}vector64_steps_per_s"] = _vector_steps_per_second(env_id, grid, n)
        else:
            out["vector64_serial_steps_per_s"] = _vector_steps_per_second(
                env_id, grid, n, parallel=False
            )
    # last (threads must not share the cores with the other timings): v1's vector env
    # with its default parallel="auto" and with parallel=True (numba's threads, waiting
    # passively where envs.vector.start_threads could arrange it)
    n = 300 if quick else 2000
    out["vector64_steps_per_s"], chosen = _vector_steps_per_second(ENV_ID, grid, n, chosen=True)
    out["vector64_parallel"] = chosen
    out["vector64_parallel_steps_per_s"] = _vector_steps_per_second(
        ENV_ID, grid, n, parallel=True
    )
    import numba

    from envs import vector

    out["threads_wait_passive"] = vector.start_threads()
    # the short spin before an idle thread sleeps, where start_threads set it
    out["gomp_spin_count"] = vector.SPIN_COUNT if vector._SET_PASSIVE else None
    out["numba_threads"] = numba.get_num_threads()
    out["numba_threading_layer"] = numba.threading_layer()
    return out


def _vector_steps_per_second(env_id, grid, n, chosen=False, repeats=5, **kwargs):
    """Steps per second summed over a 64-env vector env held at the mid set-point, the
    median of ``repeats`` runs of ``n`` batch steps (with ``chosen``: and whether it
    stepped on numba's threads)."""
    import gymnasium as gym
    import numpy as np

    vec = gym.make_vec(
        env_id, num_envs=64, vectorization_mode="vector_entry_point", surrogate_grid=grid,
        **kwargs,
    )  # fmt: skip
    acts = np.zeros((64, 2), dtype=np.float32)
    vec.reset(seed=0)
    for _ in range(20):
        vec.step(acts)
    rates = []
    for _ in range(repeats):  # a run is under a second: the median of a few
        t0 = time.perf_counter()
        for _ in range(n):
            vec.step(acts)
        rates.append(64 * n / (time.perf_counter() - t0))
    rate = float(np.median(rates))
    used = bool(getattr(vec, "parallel", False))
    vec.close()
    return (rate, used) if chosen else rate
