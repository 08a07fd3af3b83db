"""Steps per second of two checkouts of the environments, interleaved (for a shared host).

Each measurement runs in a fresh interpreter (so that a threading setting applies from
the start) with ``PYTHONPATH`` one checkout; the checkouts alternate, measurement by
measurement, ``--repeats`` times, and each reports wall and process (CPU) time per step,
the minimum over its inner repeats. The cases are those of :func:`envs.bench.bench_env`
(held mid set-point, the ``default`` table unless ``--grid``): the single surrogate env,
the 64-env vector env serial (``parallel=False``), with ``parallel=True`` and with its
default, and the full fidelity. The host's
load (``/proc/loadavg``) is printed with each round. The env id is v1's unless the
children's ``BIGEND_BENCH_ENV_ID`` names another (``--env`` / ``--new-env``).

Usage::

    python experiments/bench_env_interleaved.py --old /work/main --new . --repeats 3
    # v2 against v1 in one checkout
    python experiments/bench_env_interleaved.py --old . --new . \
        --new-env BIGEND_BENCH_ENV_ID=bigend/BearingWear-v2
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

_CHILD = r"""
import json, os, sys, time
import numpy as np, gymnasium as gym, envs
case, grid, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
env_id = os.environ.get("BIGEND_BENCH_ENV_ID", envs.ENV_ID)
acts = None
if case == "single" or case == "full":
    env = gym.make(env_id, surrogate_grid=grid,
                   fidelity="full" if case == "full" else "surrogate")
    a = np.zeros(2, dtype=np.float32)
    def run(k):
        for _ in range(k):
            _, _, t, tr, _ = env.step(a)
            if t or tr:
                env.reset()
    env.reset(seed=0)
    per = 1
else:
    kw = {} if case == "vector64_default" else {"parallel": case == "vector64_parallel"}
    vec = gym.make_vec(env_id, num_envs=64, vectorization_mode="vector_entry_point",
                       surrogate_grid=grid, **kw)
    a = np.zeros((64, 2), dtype=np.float32)
    def run(k):
        for _ in range(k):
            vec.step(a)
    vec.reset(seed=0)
    per = 64
run(max(2, n // 10))
best_w = best_c = float("inf")
for _ in range(5):
    t0, c0 = time.perf_counter(), time.process_time()
    run(n)
    best_w = min(best_w, (time.perf_counter() - t0) / n)
    best_c = min(best_c, (time.process_time() - c0) / n)
print(json.dumps({"steps_per_s_wall": per / best_w, "steps_per_s_cpu": per / best_c,
                  "us_per_call_wall": best_w * 1e6, "us_per_call_cpu": best_c * 1e6}))
"""

#: Steps per inner repeat of each case.
STEPS = {
    "single": 5000,
    "vector64_serial": 400,
    "vector64_parallel": 400,
    "vector64_default": 400,
    "full": 10,
}


def _loadavg():
    try:
        with open("/proc/loadavg") as f:
            return f.read().split()[:3]
    except OSError:  # pragma: no cover - not Linux
        return None


def measure(path, case, grid, env_extra=None):
    """One case of one checkout, in a fresh interpreter; returns its JSON dict."""
    env = {**os.environ, "PYTHONPATH": os.path.abspath(path), "MPLBACKEND": "Agg"}
    env.update(env_extra or {})
    # run from a neutral folder: ``python -c`` puts the working directory first on the path
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, case, grid, str(STEPS[case])],
        env=env, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir(),
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="checkout of the baseline")
    ap.add_argument("--new", required=True, help="checkout measured against it")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--grid", default="default", choices=("default", "coarse"))
    ap.add_argument("--cases", default=",".join(STEPS), help="comma-separated cases")
    ap.add_argument("--env", action="append", default=[], help="NAME=VALUE for the children")
    ap.add_argument(
        "--new-env", action="append", default=[], help="NAME=VALUE for the new checkout only"
    )
    ap.add_argument("--out", help="write the results as JSON here")
    args = ap.parse_args(argv)
    extra = dict(kv.split("=", 1) for kv in args.env)
    extra_new = {**extra, **dict(kv.split("=", 1) for kv in args.new_env)}
    cases = [c for c in args.cases.split(",") if c]
    res = {"old": args.old, "new": args.new, "env": extra, "env_new": extra_new, "rounds": []}
    for r in range(args.repeats):
        for case in cases:
            for label, path in (("old", args.old), ("new", args.new)):
                load = _loadavg()
                m = measure(path, case, args.grid, extra_new if label == "new" else extra)
                m.update(round=r, case=case, checkout=label, loadavg=load)
                res["rounds"].append(m)
                print(
                    f"round {r} {case:18s} {label}: {m['steps_per_s_wall']:10.0f} steps/s wall "
                    f"{m['steps_per_s_cpu']:10.0f} cpu  (load {' '.join(load or [])})",
                    flush=True,
                )
    summary = {}
    for case in cases:
        for label in ("old", "new"):
            ms = [m for m in res["rounds"] if m["case"] == case and m["checkout"] == label]
            summary[f"{case}/{label}"] = {
                "best_steps_per_s_wall": max(m["steps_per_s_wall"] for m in ms),
                "best_steps_per_s_cpu": max(m["steps_per_s_cpu"] for m in ms),
            }
    res["summary"] = summary
    print(json.dumps(summary, indent=1))
    if args.out:
        from simulator.io import write_json

        write_json(args.out, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
