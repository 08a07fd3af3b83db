"""Issue 14's results: RUL prognostics on v1 run-to-failure data, surrogate and full fidelity.

The one documented command (about 40 minutes on a 2-core machine with the defaults)::

    python experiments/prognostics_results.py --out experiments/results/prognostics

1. ``bigend dataset``: a v1 surrogate dataset of ``--surrogate-units`` (default 300) units and
   a full-fidelity dataset of ``--full-units`` (default 40) units, policy ``held`` (a set-point
   drawn per unit), episodes cut at ``--max-steps`` (default 400 steps = 10,000 h), into
   ``--work/data-surrogate`` and ``--work/data-full`` (default ``--work``: the temporary
   folder's ``bigend-prognostics``) (a finished dataset is reused: the
   generator resumes and refuses a changed request);
2. ``bigend fit-rul``: ``mlp``, ``sequence`` and ``health-index`` on the surrogate training
   units (early stopping on its validation units), RUL cap ``--max-rul-h`` (default 2000 h);
3. ``bigend evaluate-rul --progpy``: the three runs and the ProgPy baseline on the surrogate
   test units and on the full-fidelity test units (the models never see full-fidelity data);
4. writes ``--out``: ``metrics.json`` (a list of rows with ``method``, ``test_data``,
   ``rmse_h``, ``rmse_ci95``, ``phm08``, ``alpha_lambda``, ``prognostic_horizon_h`` and more),
   ``metrics.csv``, ``metrics.md``, each evaluation's figures under ``surrogate/`` and
   ``full/``, and ``README.md`` (command, machine, wall time, the issue's checks).

The surrogate table: ``--grid`` (default ``auto``: the default grid when its table is cached,
else ``coarse``; the README says which).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

METHODS = ("mlp", "sequence", "health-index")


def _grid(choice: str) -> str:
    if choice != "auto":
        return choice
    from envs.backend import EnvPhysics
    from envs.surrogate import GRIDS, ResponseTable, cache_dir

    key = ResponseTable.cache_key(GRIDS["default"], EnvPhysics())
    return (
        "default" if os.path.exists(os.path.join(cache_dir(), f"surrogate-{key}.npz")) else "coarse"
    )


def _run(argv, what):
    from agents.cli import main

    t0 = time.perf_counter()
    rc = main(argv)
    dt = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"{what} failed (exit {rc}): bigend {' '.join(argv)}")
    print(f"[{what}] {dt:.0f} s", flush=True)
    return dt


def _checks(rows):
    by = {(r["method"], r["test_data"]): r for r in rows}
    out = []
    seq, hi = by.get(("sequence", "surrogate")), by.get(("health_index", "surrogate"))
    if seq and hi:
        out.append(
            f"* sequence vs health index (surrogate test units): RMSE {seq['rmse_h']:.0f} vs "
            f"{hi['rmse_h']:.0f} h, PHM08 {seq['phm08']:.3g} vs {hi['phm08']:.3g}: "
            + (
                "the sequence model wins on both."
                if seq["rmse_h"] < hi["rmse_h"] and seq["phm08"] < hi["phm08"]
                else "**the sequence model does not win on both**."
            )
            + (
                " The RMSE intervals overlap "
                f"({list(map(round, seq['rmse_ci95']))} and {list(map(round, hi['rmse_ci95']))} h):"
                " on these units the difference is not significant."
                if seq["rmse_ci95"][0] <= hi["rmse_ci95"][1]
                and hi["rmse_ci95"][0] <= seq["rmse_ci95"][1]
                else ""
            )
        )
    learned = [m for m in ("mlp", "sequence") if (m, "surrogate") in by and (m, "full") in by]
    if learned:
        best = min(learned, key=lambda m: by[(m, "surrogate")]["rmse_h"])
        s, f = by[(best, "surrogate")]["rmse_h"], by[(best, "full")]["rmse_h"]
        ok = f <= 1.3 * s
        out.append(
            f"* transfer (best learned model on surrogate: {best}): full-fidelity RMSE {f:.0f} h "
            f"= {f / s:.2f} x the surrogate's {s:.0f} h: "
            + ("within 1.3x." if ok else "**not within 1.3x**.")
        )
    for td in ("surrogate", "full"):
        cand = [r for r in rows if r["test_data"] == td]
        if cand:
            b = min(cand, key=lambda r: r["rmse_h"])
            w = max(cand, key=lambda r: r["rmse_h"])
            out.append(
                f"* {td}: lowest RMSE {b['method']} ({b['rmse_h']:.0f} h), highest "
                f"{w['method']} ({w['rmse_h']:.0f} h)."
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="experiments/results/prognostics")
    ap.add_argument(
        "--work", default=None, help="datasets and runs (default: TMPDIR/bigend-prognostics)"
    )
    ap.add_argument("--surrogate-units", type=int, default=300)
    ap.add_argument("--full-units", type=int, default=40)
    ap.add_argument("--max-steps", type=int, default=400)
    ap.add_argument("--max-rul-h", type=float, default=2000.0)
    ap.add_argument("--max-epochs", type=int, default=60)
    ap.add_argument("--grid", choices=("auto", "default", "coarse"), default="auto")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    if a.surrogate_units < 300 or a.full_units < 30:
        print("note: the issue asks for >= 300 surrogate and >= 30 full units", flush=True)
    t_start = time.perf_counter()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    import tempfile

    work = Path(a.work) if a.work else Path(tempfile.gettempdir()) / "bigend-prognostics"
    work.mkdir(parents=True, exist_ok=True)
    grid = _grid(a.grid)
    times = {}
    data = {"surrogate": work / "data-surrogate", "full": work / "data-full"}
    n_units = {"surrogate": a.surrogate_units, "full": a.full_units}
    for fid, d in data.items():
        times[f"dataset_{fid}_s"] = _run(
            ["dataset", "--units", str(n_units[fid]), "--out", str(d), "--policy", "held",
             "--fidelity", fid, "--seed", str(a.seed + (fid == "full")), "--surrogate-grid",
             grid, "--max-steps", str(a.max_steps), "--workers", str(a.workers),
             "--no-progress"],
            f"dataset {fid}",
        )  # fmt: skip
    runs = []
    for m in METHODS:
        r = work / f"run-{m}"
        times[f"fit_{m}_s"] = _run(
            ["fit-rul", "--data", str(data["surrogate"]), "--model", m, "--out", str(r),
             "--max-rul-h", str(a.max_rul_h), "--max-epochs", str(a.max_epochs),
             "--seed", str(a.seed)],
            f"fit {m}",
        )  # fmt: skip
        runs.append(str(r))
    rows = []
    for fid, d in data.items():
        ev = out / fid
        times[f"evaluate_{fid}_s"] = _run(
            ["evaluate-rul", "--data", str(d), "--runs", *runs, "--progpy", "--out", str(ev),
             "--seed", str(a.seed)],
            f"evaluate {fid}",
        )  # fmt: skip
        got = json.loads((ev / "metrics.json").read_text())
        for r in got:
            r["test_data"] = fid
        rows.extend(got)
    from agents.prognostics.evaluate import write_table
    from simulator.io import atomic_write_text, write_json

    for r in rows:
        r.pop("run", None)
    write_table(rows, out)
    wall = time.perf_counter() - t_start
    times["total_s"] = wall
    write_json(out / "timings.json", times)
    for fid, d in data.items():  # the dataset cards and figures beside the results
        dst = out / fid / "dataset"
        dst.mkdir(parents=True, exist_ok=True)
        for f in ("README.md", "figures/paths.png", "figures/lives.png"):
            src = d / f
            if src.exists():
                shutil.copyfile(src, dst / Path(f).name)
    meta = {fid: json.loads((d / "meta.json").read_text())["counts"] for fid, d in data.items()}
    cmd = "python experiments/prognostics_results.py " + " ".join(argv or sys.argv[1:])
    lines = [
        "# Prognostics results (issue 14)",
        "",
        f"Command: `{cmd.strip()}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} logical cores "
        f"({platform.processor() or platform.platform()}), shared with other jobs. "
        f"Wall time: {wall / 60:.1f} min.",
        "",
        f"Surrogate table: the **{grid}** grid"
        + (
            " (no default table was cached; the coarse grid is the tests' 32-node table)."
            if grid == "coarse"
            else "."
        ),  # fmt: skip
        "",
        f"Data: v1 (`bigend/BearingWear-v1`), policy `held`, episodes cut at {a.max_steps} "
        f"steps ({a.max_steps * 25} h). Surrogate: {json.dumps(meta['surrogate'])}. "
        f"Full fidelity: {json.dumps(meta['full'])}. Splits 60/20/20 by unit; the methods "
        "train on the surrogate training units only; each test unit is scored at its "
        "random truncation step (point metrics) and over its whole run (profile metrics).",
        "",
        f"RUL cap {a.max_rul_h:.0f} h for every method (the true RUL is not capped: a "
        "method's cap costs it on long-lived units). Alpha-lambda: alpha 0.2, lambda 0.5 "
        "as a fraction of life. CIs: percentile bootstrap over units (2000 resamples).",
        "",
        "## Table",
        "",
        (out / "metrics.md").read_text(),
        "## The issue's checks",
        "",
        *_checks(rows),
        "",
        "## Timings [s]",
        "",
        "```json",
        json.dumps({k: round(v, 1) for k, v in times.items()}, indent=1),
        "```",
        "",
        "Figures: `surrogate/` and `full/` hold `rul_profiles.png` (predicted against true "
        "RUL with the alpha cone), `rul_error_vs_life.png`, `feature_quality.png` and the "
        "datasets' `paths.png` and `lives.png`.",
    ]
    atomic_write_text(out / "README.md", "\n".join(lines) + "\n")
    print(f"wrote {out} in {wall / 60:.1f} min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
