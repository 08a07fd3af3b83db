"""Throughput of dataset generation: units per second at 1 and 2 workers, and the
parallel efficiency ``E = (rate at K workers) / (K * rate at 1 worker)``.

Each measurement generates a fresh dataset (held policy, the given seed) into a temporary
folder with a ``LocalCluster`` started beforehand (cluster start-up, a few seconds, is
reported apart and not counted), and times :func:`agents.datasets.generate_dataset` from
the call to its return: warm-up in the driver, every unit, and the final files
(splits, test RUL, meta, card; figures off).
"""

from __future__ import annotations

import os
import tempfile
import time

__all__ = ["benchmark_datasets"]


def _one(units, workers, fidelity, env_id, env_kwargs, seed):
    from distributed import Client, LocalCluster

    from .generate import generate_dataset

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    client = Client(cluster)
    client.wait_for_workers(workers)
    start_s = time.perf_counter() - t0
    try:
        with tempfile.TemporaryDirectory(prefix="bigend-bench-ds-") as d:
            t0 = time.perf_counter()
            s = generate_dataset(
                os.path.join(d, "ds"),
                units=units,
                seed=seed,
                env_id=env_id,
                env_kwargs=env_kwargs,
                fidelity=fidelity,
                client=client,
                progress=False,
                figures=False,
            )
            wall = time.perf_counter() - t0
    finally:
        client.close()
        cluster.close()
    if not s["complete"]:
        raise RuntimeError(f"benchmark dataset incomplete: {s['errors']}")
    return {
        "units": units,
        "workers": workers,
        "wall_s": wall,
        "units_per_s": units / wall,
        "rows": s["rows"],
        "rows_per_s": s["rows"] / wall,
        "cluster_start_s": start_s,
    }


def benchmark_datasets(
    n_surrogate: int = 200,
    n_full: int = 20,
    *,
    workers=(1, 2),
    env_id: str | None = None,
    surrogate_grid: str = "default",
    max_episode_steps: int | None = None,
    full_max_episode_steps: int | None = None,
    seed: int = 0,
    json_path=None,
) -> dict:
    """Units per second for ``n_surrogate`` surrogate and ``n_full`` full-fidelity units.

    Parameters
    ----------
    n_surrogate, n_full : int
        Units of each fidelity (0 skips it).
    workers : sequence of int
        Worker counts; the first is the baseline of the efficiency (normally 1).
    env_id : str, optional
        Default :data:`agents.datasets.DEFAULT_ENV_ID`.
    surrogate_grid : str
        Response-table grid of the env.
    max_episode_steps, full_max_episode_steps : int, optional
        Time limits of the surrogate and full-fidelity runs (default the registration's).
    seed : int
        Dataset seed (the same units at every worker count).
    json_path : str or path-like, optional
        Write the result there (atomically).

    Returns
    -------
    dict
        ``{"surrogate": {"runs": [...], "efficiency": {K: E}}, "full": {...}, ...}``.
    """
    import platform

    import simulator

    from .generate import DEFAULT_ENV_ID

    env_id = env_id or DEFAULT_ENV_ID
    out = {
        "env_id": env_id,
        "surrogate_grid": surrogate_grid,
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "package_version": simulator.__version__,
        "definition": "units_per_s = units / wall time of generate_dataset (cluster start "
        "excluded); efficiency(K) = units_per_s(K) / (K * units_per_s(baseline))",
    }
    for name, n, fid, steps in (
        ("surrogate", n_surrogate, "surrogate", max_episode_steps),
        ("full", n_full, "full", full_max_episode_steps),
    ):
        if not n:
            continue
        kw = {"surrogate_grid": surrogate_grid}
        if steps is not None:
            kw["max_episode_steps"] = int(steps)
        runs = [_one(n, k, fid, env_id, kw, seed) for k in workers]
        base = runs[0]
        eff = {
            str(r["workers"]): r["units_per_s"]
            / (r["workers"] / base["workers"])
            / base["units_per_s"]
            for r in runs
        }
        out[name] = {"env_kwargs": kw, "runs": runs, "efficiency": eff}
    if json_path is not None:
        from simulator.io import write_json

        write_json(json_path, out)
    return out
