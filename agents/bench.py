"""``bigend benchmark`` (and ``experiments/benchmark.py``): the sections of each package's
``bench`` module, composed into one JSON.

Sections: ``simulator`` and ``vibration`` (:mod:`simulator.bench`), ``env``
(:mod:`envs.bench`). The JSON records the machine; every figure is a median after JIT
warm-up. Nothing here is asserted in tests: performance is reported, not tested.
"""

from __future__ import annotations

import json
import os

__all__ = ["run_benchmark", "add_benchmark_parser", "cmd_benchmark", "SECTIONS"]

SECTIONS = ("simulator", "vibration", "env")


def run_benchmark(path, quick=False, sections=None) -> dict:
    """Run the chosen sections and write the JSON atomically to ``path``.

    ``quick`` means fewer repetitions, and the ``coarse`` surrogate grid in ``env``
    (the ``default`` grid is built, minutes, and cached the first time).
    """
    from simulator.bench import bench_simulator, bench_vibration, machine_info
    from simulator.io import write_json

    chosen = list(sections) if sections else list(SECTIONS)
    bad = [s for s in chosen if s not in SECTIONS]
    if bad:
        raise ValueError(f"unknown benchmark section(s) {bad}; choose from {list(SECTIONS)}")
    # the output folder exists (or is made) before minutes of timing
    os.makedirs(os.path.dirname(os.path.abspath(os.fspath(path))), exist_ok=True)
    out = {"machine": machine_info(), "quick": bool(quick)}
    if "simulator" in chosen:
        sim = bench_simulator(quick)
        out.update({"cycle_ms": sim.pop("cycle_ms"), "hmin_um": sim.pop("hmin_um")})
        out["simulator"] = sim
    if "vibration" in chosen:
        out["vibration"] = bench_vibration(quick)
    if "env" in chosen:
        from envs.bench import bench_env

        out["env"] = bench_env(quick)
    write_json(path, out)
    return out


def cmd_benchmark(a) -> int:
    from simulator._cli_common import prepare_outputs

    prepare_outputs({"--json": a.json})
    out = run_benchmark(a.json, quick=a.quick, sections=a.sections)
    print(json.dumps(out, indent=2))
    return 0


def add_benchmark_parser(subparsers):
    """``bigend benchmark``: timings of the simulator, vibration and envs (JSON)."""
    p = subparsers.add_parser(
        "benchmark", help="timings of the simulator, vibration and envs (JSON)"
    )
    p.add_argument("--json", required=True)
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.add_argument("--sections", nargs="*", default=None, help="subset of: simulator vibration env")
    p.set_defaults(func=cmd_benchmark)
    return p
