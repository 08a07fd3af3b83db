"""Issue 14's results: RUL prognostics on v1 (or, ``--env-id``, v2) run-to-failure data,
surrogate and full fidelity.

The one documented command (about 30 minutes on a shared 2-core machine)::

    python experiments/prognostics_results.py --out experiments/results/prognostics

1. ``agents.datasets.generate_dataset`` (``bigend dataset``): a v1 surrogate dataset of
   ``--surrogate-units`` (default 300) units (the shipped default table) and a full-fidelity
   dataset of ``--full-units`` (default 40), policy ``held`` (a set-point drawn per unit:
   speed uniform in ``--speed-range-rpm``, :data:`SPEED_RANGE_RPM`, load over the env's
   range), episodes to failure or the v1 limit of 1,000 steps (25,000 h; ``--max-steps``),
   into ``--work/data-surrogate`` and ``--work/data-full`` (a finished dataset is reused,
   an unfinished one resumed);
2. the RUL cap: the Kaplan-Meier median life of the surrogate TRAINING units
   (:func:`agents.prognostics.cap.rul_cap_h`, ``--cap-quantile``);
3. tuning on the surrogate VALIDATION units only (never the test units): each method's small
   grid (:data:`GRIDS`), each candidate trained on the training units (early stopping on the
   validation units for the regressors) and scored by the unit-weighted RMSE of the capped
   RUL on the validation units (:func:`agents.prognostics.evaluate.unit_weighted_rmse`, the
   expected headline error); the best of each method is saved as a run;
3b. the seed study: the chosen MLP and sequence configurations trained again at
   ``--train-seeds`` - 1 more seeds (default 5 in all; same units, same early stopping),
   each evaluated as in step 4 without ProgPy (``seeds.json``); the transfer check compares
   the mean RMSEs over the seeds, since one seed's full/surrogate ratio moves by about 0.2
   between seeds (1.11 and 1.32 for two tables that differ in one corner);
4. ``bigend evaluate-rul --progpy``: the runs (``constant``, ``health-index``, ``mlp``,
   ``sequence``) and the ProgPy baseline on the surrogate test units and on EVERY unit of the
   full-fidelity dataset (``--units all``: the models never see full-fidelity data), scored
   against the true RUL capped at the same cap (conventions: ``docs/prognostics.md``);
5. writes ``--out``: ``metrics.json`` (a list of rows with ``method``, ``test_data``,
   ``rmse_h``, ``rmse_ci95``, ``phm08`` (d in steps), ``rmse_traj_h``, ``alpha_lambda``,
   ``prognostic_horizon_h`` and more), ``metrics.csv``, ``metrics.md``, ``tuning.json``,
   ``checks.json`` (paired bootstrap comparisons), each evaluation's figures under
   ``surrogate/`` and ``full/``, and ``README.md`` (command, machine, wall time, checks).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

#: Rows of each unit's healthy baseline that every learned method's vibration features
#: are taken relative to (``agents.prognostics.transform``), fixed before the results for
#: the health index, the MLP and the sequence model alike: the features are dominated by
#: the unit's own transfer path (its structure), which the surrogate draws from a finite
#: bank and the full simulator afresh per unit, so absolute features do not carry over
#: (the run before this choice, with absolute features: full-fidelity RMSE 1.39x the
#: surrogate's, and no method better than the constant at full fidelity). 5 rows = 125 h.
#: A unit that fails sooner (at the harsh held set-points a quarter of the units fail
#: within 7 steps) has its history so far as baseline, so its relative features say
#: little; the set-point and the age stay absolute for every unit.
BASELINE_STEPS = 5

#: Validation grids (stated before the results; the chosen entry is in ``tuning.json``).
GRIDS = {
    "health-index": [
        {"fit_points": fp, "min_t_stat": ts}
        for fp in (5, 10, 20, 40)
        for ts in (1.0, 2.0, 3.0)
    ],
    "mlp": [
        {"hidden": 64, "layers": 2, "lr": 3e-4, "weight_decay": 1e-4},
        {"hidden": 64, "layers": 2, "lr": 1e-4, "weight_decay": 1e-3},
        {"hidden": 128, "layers": 2, "lr": 3e-4, "weight_decay": 1e-3},
    ],
    "sequence": [
        {"window": 8, "hidden": 64, "layers": 1, "lr": 1e-3},
        {"window": 8, "hidden": 64, "layers": 1, "lr": 3e-4},
        {"window": 16, "hidden": 64, "layers": 1, "lr": 3e-4},
        {"window": 4, "hidden": 64, "layers": 1, "lr": 3e-4},
    ],
}
for _grid in GRIDS.values():  # every learned method on the same healthy baseline
    for _kw in _grid:
        _kw["baseline_steps"] = BASELINE_STEPS
#: Held set-point speeds [rpm] of both datasets: the upper half of the env's 1500-3000 rpm,
#: where 86 % of the units fail within the 1,000-step limit (63 % over the whole range) and
#: a unit runs about 250 steps on average (470 over the whole range), which keeps the
#: full-fidelity dataset affordable. Loads span the env's whole range.
SPEED_RANGE_RPM = (2250.0, 3000.0)

#: The learned regressors whose training seed is varied (the health index, the constant
#: and ProgPy are deterministic given the data).
SEED_METHODS = ("mlp", "sequence")

#: Shared training settings of the regressors (sequence windows: every 4th training step).
TRAIN = {"batch_size": 256, "patience": 6}
SEQ_STRIDE = 4


def _run(argv, what):
    from agents.cli import main

    t0 = time.perf_counter()
    rc = main(argv)
    dt = time.perf_counter() - t0
    if rc != 0:
        raise SystemExit(f"{what} failed (exit {rc}): bigend {' '.join(argv)}")
    print(f"[{what}] {dt:.0f} s", flush=True)
    return dt


def _regressor_config(method, cap, max_epochs, seed, params):
    """The RegressorConfig of ``method`` with a grid entry ``params``: the shared training
    settings (:data:`TRAIN`; the sequence model on every :data:`SEQ_STRIDE`-th window)."""
    from agents.prognostics.regressors import RegressorConfig

    extra = {"stride": SEQ_STRIDE} if method == "sequence" else {}
    return RegressorConfig(
        model=method, max_rul_h=cap, max_epochs=max_epochs, seed=seed, **TRAIN, **extra, **params
    )


def _tune(ds, cap, max_epochs, seed, work):
    """Fit each method's grid on the training units, score on the validation units, save
    the best as ``work/run-<method>``; returns (run dirs, tuning record)."""
    from tqdm.auto import tqdm

    from agents.prognostics.constant import ConstantConfig, fit_constant
    from agents.prognostics.evaluate import unit_weighted_rmse
    from agents.prognostics.health_index import HealthIndexConfig, fit_health_index
    from agents.prognostics.regressors import train_regressor

    cols = list(ds.feature_columns)
    train, val = list(ds.splits["train"]), list(ds.splits["validation"])
    val_rows = ds.frame[ds.frame["unit"].isin(val)]
    runs, record = {}, {}

    def score(model):
        return unit_weighted_rmse(model.predict(val_rows), val_rows, cap)

    const = fit_constant(ds.frame, train, ConstantConfig(max_rul_h=cap))
    record["constant"] = {"value_h": const.value_h, "chosen": {}, "val_rmse_h": score(const)}
    runs["constant"] = const
    for method, grid in GRIDS.items():
        cands = []
        for kw in tqdm(grid, desc=f"tune {method}", unit="fit"):
            t0 = time.perf_counter()
            if method == "health-index":
                m = fit_health_index(ds.frame, cols, train, HealthIndexConfig(max_rul_h=cap, **kw))
            else:
                cfg = _regressor_config(method, cap, max_epochs, seed, kw)
                m = train_regressor(ds.frame, cols, train, cfg, val_units=val)
            cands.append((score(m), kw, m, time.perf_counter() - t0))
        best = min(cands, key=lambda c: c[0])
        runs[method] = best[2]
        record[method] = {
            "chosen": best[1],
            "val_rmse_h": best[0],
            "grid": [{"params": c[1], "val_rmse_h": c[0], "fit_s": c[3]} for c in cands],
        }
        print(f"[tune {method}] best {best[1]}: validation RMSE {best[0]:.0f} h", flush=True)
    dirs = {}
    for method, m in runs.items():
        d = work / f"run-{method}"
        if d.exists():
            shutil.rmtree(d)
        m.save(d)
        dirs[method] = d
    return dirs, record


def _retrain(ds, cap, max_epochs, tuning, seeds, work):
    """The learned regressors' chosen configurations (``tuning``) trained again at each
    of ``seeds`` (same units, same early stopping; only the seed differs), saved as
    ``work/seeds/run-<method>-seed<k>``; returns {seed: [run dirs]}."""
    from agents.prognostics.regressors import train_regressor

    cols = list(ds.feature_columns)
    train, val = list(ds.splits["train"]), list(ds.splits["validation"])
    out = {}
    for k in seeds:
        out[k] = []
        for method in SEED_METHODS:
            cfg = _regressor_config(method, cap, max_epochs, k, tuning[method]["chosen"])
            m = train_regressor(ds.frame, cols, train, cfg, val_units=val)
            d = work / "seeds" / f"run-{method}-seed{k}"
            if d.exists():
                shutil.rmtree(d)
            m.save(d)
            out[k].append(str(d))
        print(f"[retrain] seed {k} done", flush=True)
    return out


def _seed_table(seed_rows):
    """{method: {test_data: [rmse per seed]}} from the seed study's rows."""
    t = {}
    for r in seed_rows:
        t.setdefault(r["method"], {}).setdefault(r["test_data"], []).append(r["rmse_h"])
    return t


def _paired(per_unit, a, b, rng):
    """Paired bootstrap over units of RMSE(a) - RMSE(b) and PHM08(a) - PHM08(b) at the
    truncation points (the same units for both)."""
    import numpy as np

    from agents.prognostics import metrics as M

    pa = per_unit[per_unit["method"] == a].dropna(subset=["rul_pred_trunc_h"])
    pb = per_unit[per_unit["method"] == b].dropna(subset=["rul_pred_trunc_h"])
    m = pa.merge(pb, on="unit", suffixes=("_a", "_b"))
    e = np.stack(
        [
            m["rul_pred_trunc_h_a"] - m["rul_true_trunc_h_a"],
            m["rul_pred_trunc_h_b"] - m["rul_true_trunc_h_b"],
        ],
        axis=1,
    )
    step_h = float(per_unit.attrs.get("step_hours", 25.0))

    def d_rmse(v):
        return float(np.sqrt(np.mean(v[:, 0] ** 2)) - np.sqrt(np.mean(v[:, 1] ** 2)))

    def d_phm(v):
        z = np.zeros(len(v))
        return M.phm08_score(v[:, 0], z, step_hours=step_h) - M.phm08_score(
            v[:, 1], z, step_hours=step_h
        )

    return {
        "a": a,
        "b": b,
        "n_units": int(len(m)),
        "rmse_diff_h": d_rmse(e),
        "rmse_diff_ci95": list(M.bootstrap_ci(e, d_rmse, rng=rng)),
        "phm08_diff": d_phm(e),
        "phm08_diff_ci95": list(M.bootstrap_ci(e, d_phm, rng=rng)),
    }


def _verdict(c, what):
    lo, hi = c[f"{what}_diff_ci95"]
    if hi < 0:
        return "lower, significant (95 % CI of the difference below 0)"
    if lo > 0:
        return "**higher**, significant (95 % CI above 0)"
    return "not significantly different (95 % CI contains 0)"


def _checks(rows, per_unit, seed, seeds_rmse=None):
    """The issue's checks; ``seeds_rmse`` ({method: {test_data: [RMSE per training seed]}},
    the seed study): the transfer check then compares the mean over the seeds."""
    import numpy as np

    by = {(r["method"], r["test_data"]): r for r in rows}
    rng = np.random.default_rng(seed)
    out, rec = [], {}
    for td in ("surrogate", "full"):
        pu = per_unit.get(td)
        if pu is None:
            continue
        pairs = [("sequence", "health_index")] + [
            (m, "constant") for m in ("mlp", "sequence", "health_index", "progpy")
        ]
        for a, b in pairs:
            if (a, td) not in by or (b, td) not in by:
                continue
            c = _paired(pu, a, b, rng)
            rec[f"{a}_vs_{b}_{td}"] = c
            ra, rb = by[(a, td)], by[(b, td)]
            out.append(
                f"* {td}: **{a} vs {b}** (truncation points, {c['n_units']} units): RMSE "
                f"{ra['rmse_h']:.0f} vs {rb['rmse_h']:.0f} h, difference "
                f"{c['rmse_diff_h']:+.0f} h [{c['rmse_diff_ci95'][0]:+.0f}, "
                f"{c['rmse_diff_ci95'][1]:+.0f}]: {_verdict(c, 'rmse')}; PHM08 "
                f"{ra['phm08']:.4g} vs {rb['phm08']:.4g}, difference {c['phm08_diff']:+.4g} "
                f"[{c['phm08_diff_ci95'][0]:+.4g}, {c['phm08_diff_ci95'][1]:+.4g}]: "
                f"{_verdict(c, 'phm08')}."
            )
    seq, hi = by.get(("sequence", "surrogate")), by.get(("health_index", "surrogate"))
    if seq and hi:
        win = seq["rmse_h"] < hi["rmse_h"] and seq["phm08"] < hi["phm08"]
        c = rec.get("sequence_vs_health_index_surrogate", {})
        sig = bool(c) and c["rmse_diff_ci95"][1] < 0 and c["phm08_diff_ci95"][1] < 0
        rec["sequence_beats_health_index"] = {"point_values": bool(win), "significant": sig}
        out.append(
            "* **Check 1** (sequence beats the health index on RMSE and PHM08, surrogate test "
            "units): "
            + (
                "passes on the point values"
                + (
                    ", and both paired differences are significant."
                    if sig
                    else "; **the paired 95 % intervals of the differences contain 0, so on "
                    f"these {c.get('n_units', '?')} units the win is not significant**."
                )
                if win
                else "**fails** (see the paired differences above)."
            )
        )
    trajs = {m: by[(m, "surrogate")]["rmse_traj_h"] for m in ("sequence", "health_index")}
    if all((m, "surrogate") in by for m in trajs):
        out.append(
            f"* Trajectory RMSE (every step, surrogate): sequence {trajs['sequence']:.0f} h, "
            f"health index {trajs['health_index']:.0f} h: "
            + (
                "the sequence model also wins over whole trajectories."
                if trajs["sequence"] < trajs["health_index"]
                else "**the health index wins over whole trajectories** (most steps are "
                "long-lived units' early life, where its age-conditioned prior is right)."
            )
        )
    learned = [m for m in ("mlp", "sequence") if (m, "surrogate") in by and (m, "full") in by]
    if learned and seeds_rmse:
        # over the training seeds: the best method by its mean surrogate RMSE, and the
        # ratio of its mean RMSEs (one seed's ratio moves by about 0.2 between seeds)
        mean = {m: {td: float(np.mean(v)) for td, v in seeds_rmse[m].items()} for m in learned}
        best = min(learned, key=lambda m: mean[m]["surrogate"])
        s, f = mean[best]["surrogate"], mean[best]["full"]
        per = [b / a for a, b in zip(seeds_rmse[best]["surrogate"], seeds_rmse[best]["full"],
                                     strict=True)]  # fmt: skip
        ok = f <= 1.3 * s
        n = len(per)
        rec["transfer"] = {
            "method": best, "n_seeds": n, "surrogate_rmse_h": s, "full_rmse_h": f,
            "ratio": f / s, "ratio_by_seed": per,
            "surrogate_rmse_by_seed_h": seeds_rmse[best]["surrogate"],
            "full_rmse_by_seed_h": seeds_rmse[best]["full"],
            "mean_rmse_h": mean,
        }  # fmt: skip
        out.append(
            f"* **Check 2** (transfer, best learned model by its mean surrogate RMSE over {n} "
            f"training seeds: {best}): mean full-fidelity RMSE {f:.0f} h = {f / s:.2f} x the "
            f"mean surrogate RMSE {s:.0f} h: "
            + ("within 1.3x." if ok else "**not within 1.3x**.")
            + " By seed (full / surrogate): "
            + ", ".join(
                f"{b:.0f} / {a:.0f} h = {b / a:.2f}"
                for a, b in zip(seeds_rmse[best]["surrogate"], seeds_rmse[best]["full"],
                                strict=True)
            )  # fmt: skip
            + f" (seed {seed} is the table's)."
        )
        for m in learned:
            v = seeds_rmse[m]
            out.append(
                f"* {m} over {len(v['surrogate'])} training seeds: surrogate RMSE "
                f"{np.mean(v['surrogate']):.0f} h (range {min(v['surrogate']):.0f}-"
                f"{max(v['surrogate']):.0f}), full {np.mean(v['full']):.0f} h (range "
                f"{min(v['full']):.0f}-{max(v['full']):.0f})."
            )
    elif learned:
        best = min(learned, key=lambda m: by[(m, "surrogate")]["rmse_h"])
        s, f = by[(best, "surrogate")]["rmse_h"], by[(best, "full")]["rmse_h"]
        ok = f <= 1.3 * s
        rec["transfer"] = {"method": best, "surrogate_rmse_h": s, "full_rmse_h": f, "ratio": f / s}
        out.append(
            f"* **Check 2** (transfer, best learned model on the surrogate test units: {best}): "
            f"full-fidelity RMSE {f:.0f} h {list(map(round, by[(best, 'full')]['rmse_ci95']))} "
            f"= {f / s:.2f} x the surrogate's {s:.0f} h "
            f"{list(map(round, by[(best, 'surrogate')]['rmse_ci95']))}: "
            + ("within 1.3x." if ok else "**not within 1.3x**.")
        )
    return out, rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="experiments/results/prognostics")
    ap.add_argument(
        "--work", default=None, help="datasets and runs (default: TMPDIR/bigend-prognostics)"
    )
    ap.add_argument("--surrogate-units", type=int, default=300)
    ap.add_argument("--full-units", type=int, default=40)
    ap.add_argument("--max-steps", type=int, default=None, help="default: the v1 limit (1000)")
    ap.add_argument(
        "--speed-range-rpm",
        type=float,
        nargs=2,
        default=SPEED_RANGE_RPM,
        help=f"held set-point speed range [rpm] (default {SPEED_RANGE_RPM})",
    )
    ap.add_argument("--cap-quantile", type=float, default=0.5)
    ap.add_argument("--max-epochs", type=int, default=30)
    ap.add_argument("--grid", choices=("default", "coarse"), default="default")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-progpy", action="store_true", help="skip the ProgPy baseline")
    ap.add_argument(
        "--env-id", default="bigend/BearingWear-v1",
        help="the env of the data: bigend/BearingWear-v1 (default) or -v2 (the run-in)",
    )  # fmt: skip
    ap.add_argument(
        "--train-seeds", type=int, default=5,
        help="training seeds of the learned regressors for the seed study (1: none)",
    )  # fmt: skip
    a = ap.parse_args(argv)
    if a.surrogate_units < 300 or a.full_units < 30:  # --full-units 0: surrogate only
        print("note: the issue asks for >= 300 surrogate and >= 30 full units", flush=True)
    t_start = time.perf_counter()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    work = Path(a.work) if a.work else Path(tempfile.gettempdir()) / "bigend-prognostics"
    work.mkdir(parents=True, exist_ok=True)
    times = {}
    data = {"surrogate": work / "data-surrogate", "full": work / "data-full"}
    if a.full_units == 0:  # a dry run without the full-fidelity data
        del data["full"]
    n_units = {"surrogate": a.surrogate_units, "full": a.full_units}
    env_kwargs = {"surrogate_grid": a.grid, "physics": {"speed_range_rpm": list(a.speed_range_rpm)}}
    if a.max_steps is not None:
        env_kwargs["max_episode_steps"] = int(a.max_steps)
    from agents.datasets import generate_dataset

    for fid, d in data.items():
        t0 = time.perf_counter()
        s = generate_dataset(
            d, units=n_units[fid], seed=a.seed + (fid == "full"), policy="held",
            env_id=a.env_id, env_kwargs=env_kwargs, fidelity=fid, workers=a.workers,
            progress=True,
        )  # fmt: skip
        if not s["complete"]:
            raise SystemExit(f"dataset {fid} in {d} is incomplete: rerun to resume")
        times[f"dataset_{fid}_s"] = time.perf_counter() - t0
        print(f"[dataset {fid}] {times[f'dataset_{fid}_s']:.0f} s", flush=True)
    from agents.datasets import load_dataset
    from agents.prognostics.cap import rul_cap_h

    ds = load_dataset(data["surrogate"])
    cap = rul_cap_h(ds.frame, ds.splits["train"], a.cap_quantile)
    print(f"[cap] Kaplan-Meier q={a.cap_quantile} life of the training units: {cap:.0f} h")
    t0 = time.perf_counter()
    dirs, tuning = _tune(ds, cap, a.max_epochs, a.seed, work)
    times["tuning_s"] = time.perf_counter() - t0
    extra_seeds = list(range(a.seed + 1, a.seed + max(1, a.train_seeds)))
    t0 = time.perf_counter()
    seed_runs = _retrain(ds, cap, a.max_epochs, tuning, extra_seeds, work)
    times["retrain_seeds_s"] = time.perf_counter() - t0
    del ds
    runs = [str(dirs[m]) for m in ("constant", "health-index", "mlp", "sequence")]
    rows, per_unit = [], {}
    import pandas as pd

    for fid, d in data.items():
        ev = out / fid
        argv_ev = ["evaluate-rul", "--data", str(d), "--runs", *runs, "--out", str(ev),
                   "--max-rul-h", repr(cap), "--seed", str(a.seed),
                   "--units", "test" if fid == "surrogate" else "all"]  # fmt: skip
        if not a.no_progpy:
            argv_ev.append("--progpy")
        times[f"evaluate_{fid}_s"] = _run(argv_ev, f"evaluate {fid}")
        got = json.loads((ev / "metrics.json").read_text())
        for r in got:
            r["test_data"] = fid
        rows.extend(got)
        pu = pd.read_csv(ev / "per_unit.csv")
        pu.attrs["step_hours"] = got[0]["step_hours"]
        per_unit[fid] = pu
    # the seed study: the same evaluation (no ProgPy) of the runs retrained at other seeds
    seed_rows = [
        {"method": r["method"], "test_data": r["test_data"], "seed": a.seed,
         "rmse_h": r["rmse_h"]}
        for r in rows if r["method"] in SEED_METHODS
    ]  # fmt: skip
    t0 = time.perf_counter()
    for k, runs_k in seed_runs.items():
        for fid, d in data.items():
            ev = work / "seeds" / f"eval-{fid}-seed{k}"
            _run(
                ["evaluate-rul", "--data", str(d), "--runs", *runs_k, "--out", str(ev),
                 "--max-rul-h", repr(cap), "--seed", str(a.seed),
                 "--units", "test" if fid == "surrogate" else "all"],
                f"evaluate {fid} seed {k}",
            )  # fmt: skip
            for r in json.loads((ev / "metrics.json").read_text()):
                seed_rows.append(
                    {"method": r["method"], "test_data": fid, "seed": k, "rmse_h": r["rmse_h"]}
                )
    times["evaluate_seeds_s"] = time.perf_counter() - t0
    seeds_rmse = _seed_table(sorted(seed_rows, key=lambda r: r["seed"]))
    from agents.prognostics.evaluate import write_table
    from simulator.io import atomic_write_text, write_json

    write_json(out / "seeds.json", seed_rows)
    for r in rows:
        r.pop("run", None)
    write_table(rows, out)
    check_lines, check_rec = _checks(rows, per_unit, a.seed, seeds_rmse if extra_seeds else None)
    write_json(out / "checks.json", check_rec)
    write_json(out / "tuning.json", {"cap_h": cap, "cap_quantile": a.cap_quantile, **tuning})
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
    tune_lines = [
        f"* {m}: chosen {json.dumps(t['chosen'])}, validation RMSE {t['val_rmse_h']:.0f} h"
        + (f" (of {len(t['grid'])} candidates)" if "grid" in t else f" (c = {t['value_h']:.0f} h)")
        for m, t in tuning.items()
    ]
    lines = [
        "# Prognostics results (issue 14)",
        "",
        f"Command: `{cmd.strip()}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} logical cores "
        f"({platform.processor() or platform.platform()}), shared with other jobs. "
        f"Wall time: {wall / 60:.1f} min.",
        "",
        f"Surrogate table: the **{a.grid}** grid (the shipped table).",
        "",
        f"Data: `{a.env_id}`, policy `held` (one set-point per unit, speed "
        f"uniform in {list(a.speed_range_rpm)} rpm, load over the env's 50-110 N m), episodes "
        "to failure or the time limit of "
        f"{a.max_steps or 1000} steps. Surrogate: {json.dumps(meta['surrogate'])}. "
        f"Full fidelity: {json.dumps(meta.get('full'))}. The methods train on the surrogate "
        "training units and are tuned on its validation units; they are scored on the "
        "surrogate test units and on every full-fidelity unit (never seen in training).",
        "",
        f"RUL cap **{cap:.0f} h** ({cap / rows[0]['step_hours']:.0f} steps): the Kaplan-Meier "
        f"{'median' if a.cap_quantile == 0.5 else f'q={a.cap_quantile}'} life of the surrogate "
        "training units (censored units count as surviving to their censoring time). Every "
        "method and every score uses it: the true RUL is capped too (the field's convention).",
        "",
        "Scores (definitions: `docs/prognostics.md`):",
        "",
        "* **headline** `rmse_h`, `mae_h`, `phm08`: one prediction per test unit at its "
        "truncation step (`test_rul.csv`, C-MAPSS style) against the capped true RUL; "
        "`phm08` with d in steps of 25 h (the challenge's cycles);",
        "* **trajectory** `rmse_traj_h`: every step of every test unit, pooled;",
        "* Saxena's `alpha_lambda` (alpha 0.2, lambda 0.5), `prognostic_horizon_h` and `cra` "
        "over each failed unit's prognostic window (its last `cap` hours);",
        "* censored units: scored only where their capped truth is known "
        "(`n_censored_skipped` truncation points fall in a censored unit's unknown tail);",
        "* `rmse_uncapped_h`: the truncation-point RMSE against the UNCAPPED true RUL of the "
        "failed units, the old convention, shown only to explain the earlier numbers;",
        "* CIs: percentile bootstrap over units (2000 resamples).",
        "",
        "## Table",
        "",
        (out / "metrics.md").read_text(),
        "## The issue's checks (paired bootstrap 95 % CIs over units)",
        "",
        *check_lines,
        "",
        "## Tuning (validation units only)",
        "",
        "Selection score: the unit-weighted RMSE of the capped RUL over every known row of the "
        "surrogate validation units. Regressors: Adam, batch 256, each unit drawn equally "
        f"often, early stopping (patience {TRAIN['patience']}) on the validation loss, at most "
        f"{a.max_epochs} epochs; the sequence model trains on every {SEQ_STRIDE}th window. "
        "Grids and scores: `tuning.json`.",
        "",
        *tune_lines,
        "",
        "## Timings [s]",
        "",
        "```json",
        json.dumps({k: round(v, 1) for k, v in times.items()}, indent=1),
        "```",
        "",
        "Figures: `surrogate/` and `full/` hold `rul_profiles.png` (predicted against true "
        "RUL with the alpha cone and the capped truth), `rul_error_vs_life.png` (capped), "
        "`feature_quality.png` and the datasets' `paths.png` and `lives.png`.",
    ]
    atomic_write_text(out / "README.md", "\n".join(lines) + "\n")
    print(f"wrote {out} in {wall / 60:.1f} min")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
