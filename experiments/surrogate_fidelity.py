"""Issue 11 fidelity numbers: surrogate against full fidelity, the values the fidelity tests
assert, written to a result file (``docs/surrogate.md`` quotes it).

* **coarse grid, at the nodes** (20 node states x 32 windows; the table's nominal
  roughness, then roughness uniform over the env's range): the cross-validated AUC of a
  logistic regression separating surrogate from full feature vectors, the same for the
  issue's old model (independent Gaussian per feature), and h_min's relative error;
* **default grid, off the nodes** (six draws of 20 random states x 32 windows,
  :data:`OFF_NODE_SEEDS`, the fast test's): each draw's AUC and their mean, the pooled
  AUC and the old model's, each feature's pooled median difference in units of the full
  fidelity's seed-to-seed spread, h_min's relative error;
* **h_min off the nodes** on the default grid at three more sets of random states (cycle
  only, seeds 123, 777 and 2027, 100 states each);
* **roughness** (is the bank's missing roughness axis the cause of the coarse AUC?): the
  coarse-node AUC on the same states and windows with the full fidelity at each state's
  roughness and forced to the table's nominal one; the full fidelity's own features and
  h_min at 0.25, 0.35 and 0.45 um, fixed state and unit
  (:func:`tests.envs._two_sample.roughness_sensitivity`, 12 states x 32 windows);
* **the bank's structures**: the coarse-node AUC over :data:`AUC_SEEDS` (six independent
  draws of 20 node states: one draw's AUC spreads by about 0.1) with the coarse bank's 4
  structures and with :data:`WIDE_STRUCTURES`.

The machinery is ``tests/envs/_two_sample.py`` (shared with the tests). Writes
``fidelity.json`` and ``fidelity.md`` into ``--out`` (atomically)::

    python experiments/surrogate_fidelity.py
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

# the machinery lives in tests/envs/_two_sample.py (shared with the tests): the repository
# root on the path, so that the documented command works from any shell
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def hmin_errors(table, n, seed):
    """Relative h_min errors of the surrogate against the full fidelity's cycle at ``n``
    random states (:func:`tests.envs._two_sample.hmin_errors`)."""
    from tests.envs._two_sample import hmin_errors as errors

    return errors(table, n, seed, progress=True)


#: State seeds of the coarse-node AUC's spread (20 node states each).
AUC_SEEDS = (5, 6, 7, 8, 9, 10)
#: State seeds of the default grid's off-node check (the fast test's six draws).
OFF_NODE_SEEDS = (11, 12, 13, 14, 15, 16)
#: The wider bank of the comparison: the coarse grid with this many sampled structures.
WIDE_STRUCTURES = 16


def _stats(e):
    e = np.asarray(e)
    return {
        "max": float(e.max()),
        "median": float(np.median(e)),
        "n_over_3pct": int((e > 0.03).sum()),
        "n": int(e.size),
    }


def run():
    from envs.backend import EnvPhysics
    from envs.surrogate import GRIDS, ResponseTable
    from tests.envs import _two_sample as T

    t0 = time.perf_counter()
    coarse = ResponseTable.load_or_build(GRIDS["coarse"], EnvPhysics())
    default = ResponseTable.load_or_build(GRIDS["default"], EnvPhysics())
    out = {"coarse_key": coarse.key, "default_key": default.key}
    nominal = GRIDS["coarse"].roughness[1]
    # the same states and windows; the full fidelity at the state's roughness or nominal
    auc, auc_g, h = T.at_nodes(coarse, 20, 32, 5, None, full_roughness=nominal)
    out["coarse_nodes_nominal_roughness"] = {
        "auc": auc, "auc_gaussian": auc_g, "hmin_rel_err": _stats(h)
    }  # fmt: skip
    auc, auc_g, h = T.at_nodes(coarse, 20, 32, 5, None)
    out["coarse_nodes_unit_roughness"] = {
        "auc": auc, "auc_gaussian": auc_g, "hmin_rel_err": _stats(h)
    }  # fmt: skip
    wide_grid = replace(GRIDS["coarse"], n_structures=WIDE_STRUCTURES)
    from envs.surrogate import cache_dir

    key = ResponseTable.cache_key(wide_grid, EnvPhysics())
    built = not os.path.exists(os.path.join(cache_dir(), f"surrogate-{key}.npz"))
    tb = time.perf_counter()
    wide = ResponseTable.load_or_build(wide_grid, EnvPhysics(), workers=1)
    # the build's wall time on one worker, or None where the cache held the table
    out["coarse_wide_build_s_one_worker"] = time.perf_counter() - tb if built else None
    spread = {}
    for name, tab in (("coarse", coarse), (f"coarse_{WIDE_STRUCTURES}_structures", wide)):
        a = [T.at_nodes(tab, 20, 32, seed, None)[0] for seed in AUC_SEEDS]
        spread[name] = {
            "n_structures": tab.n_structures,
            "auc_by_seed": dict(zip((str(s) for s in AUC_SEEDS), a, strict=True)),
            "auc_mean": float(np.mean(a)),
            "auc_se": float(np.std(a, ddof=1) / np.sqrt(len(a))),
        }
    out["coarse_nodes_auc_over_seeds"] = spread
    rs = T.roughness_sensitivity(12, 32, 31)
    hr = rs["hmin_um"][:, -1] / rs["hmin_um"][:, 0] - 1
    med = np.median(np.abs(rs["shift_sd"]), axis=0)
    out["full_roughness_sensitivity"] = {
        "roughness_um": rs["roughness_um"],
        "n_states": 12,
        "n_windows": 32,
        "auc_full_vs_full": rs["auc"],
        "shift_sd_median_abs": dict(zip(rs["names"], med.tolist(), strict=True)),
        "shift_sd_median_abs_no_effect": float(0.6745 * np.sqrt(2 / 32)),
        "z_mean_max_abs": float(np.abs(rs["z_mean"]).max()),
        "z_mean_max_abs_feature": rs["names"][int(np.argmax(np.abs(rs["z_mean"])))],
        "n_state_feature_over_3": int((np.abs(rs["z"]) > 3).sum()),
        "hmin_rel_change_first_to_last": {
            "min": float(hr.min()),
            "median": float(np.median(hr)),
            "max": float(hr.max()),
        },
        "hmin_um": rs["hmin_um"].tolist(),
    }
    r = T.compare(default, n_states=20, n_windows=32, seed=OFF_NODE_SEEDS)
    z = np.abs(r["median_surrogate"] - r["median_full"]) / (np.sqrt(2) * r["median_spread"])
    by = [r["auc_by_draw"][s] for s in OFF_NODE_SEEDS]
    out["default_off_nodes"] = {
        "seeds": list(OFF_NODE_SEEDS),
        "auc": float(np.mean(by)),
        "auc_se": float(np.std(by, ddof=1) / np.sqrt(len(by))),
        "auc_by_seed": {str(s): a for s, a in zip(OFF_NODE_SEEDS, by, strict=True)},
        "auc_pooled": r["auc"],
        "auc_gaussian_pooled": r["auc_gaussian"],
        "median_z_max": float(z.max()),
        "median_z_max_feature": r["names"][int(np.argmax(z))],
        "hmin_rel_err": _stats(r["hmin_rel_err"]),
    }
    out["default_hmin_off_nodes"] = {
        str(seed): _stats(hmin_errors(default, 100, seed)) for seed in (123, 777, 2027)
    }
    interp = {}
    for name, n, seed, vmax in (("uniform", 120, 2027, None), ("below_1625_rpm", 80, 99, 1625.0)):
        sts, e = T.hmin_interp_errors(default, n, seed, vmax)
        k = int(np.argmax(np.abs(e)))
        interp[name] = {
            "n_states": n,
            "seed": seed,
            **_stats(np.abs(e)),
            "worst": {"error": float(e[k]), **{q: sts[k][q] for q in
                      ("speed", "load", "clearance", "viscosity")}},
        }  # fmt: skip
    out["default_hmin_interpolation"] = interp
    out["wall_s"] = time.perf_counter() - t0
    return out


def _markdown(r):
    def pct(x):
        return f"{100 * x:.1f} %"

    cn, cu, d = (
        r["coarse_nodes_nominal_roughness"],
        r["coarse_nodes_unit_roughness"],
        r["default_off_nodes"],
    )
    rows = [
        "# Surrogate fidelity (issue 11)",
        "",
        f"`{r['command']}`; {r['machine']}; wall time {r['wall_s'] / 60:.1f} min. Tables: "
        f"coarse `{r['coarse_key']}`, default `{r['default_key']}`.",
        "",
        "| check | AUC surrogate vs full | AUC old Gaussian model | h_min error max (median) |",
        "|---|---|---|---|",
        f"| coarse, 20 node states (seed 5), full at the nominal roughness | {cn['auc']:.3f} | "
        f"{cn['auc_gaussian']:.3f} | {pct(cn['hmin_rel_err']['max'])} "
        f"({pct(cn['hmin_rel_err']['median'])}) |",
        f"| coarse, the same states, full at the unit's roughness | {cu['auc']:.3f} | "
        f"{cu['auc_gaussian']:.3f} | {pct(cu['hmin_rel_err']['max'])} "
        f"({pct(cu['hmin_rel_err']['median'])}) |",
        f"| default, 20 off-node states, mean of six draws (seeds "
        f"{', '.join(map(str, d['seeds']))}; SE {d['auc_se']:.3f}) | {d['auc']:.3f} | | "
        f"{pct(d['hmin_rel_err']['max'])} ({pct(d['hmin_rel_err']['median'])}) over the "
        f"{20 * len(d['seeds'])} |",
        f"| default, the six draws pooled (120 states) | {d['auc_pooled']:.3f} | "
        f"{d['auc_gaussian_pooled']:.3f} | |",
        "",
        "Default grid, AUC by draw: "
        + ", ".join(f"{k} {v:.3f}" for k, v in d["auc_by_seed"].items())
        + ".",
        "",
        f"Default grid, per-feature medians (120 states pooled): largest difference "
        f"{d['median_z_max']:.2f} "
        f"times the spread of the difference of two independent medians "
        f"(`{d['median_z_max_feature']}`; the test's bound is 3).",
        "",
        "h_min off the nodes, default grid, cycle only (100 random states each):",
        "",
        "| seed | max | median | states over 3 % |",
        "|---|---|---|---|",
    ]
    for seed, s in r["default_hmin_off_nodes"].items():
        rows.append(f"| {seed} | {pct(s['max'])} | {pct(s['median'])} | {s['n_over_3pct']} |")
    rows += [
        "",
        "h_min interpolation alone (full fidelity at the table's nominal roughness), default "
        "grid:",
        "",
        "| states | max | median | over 3 % | worst state |",
        "|---|---|---|---|---|",
    ]
    for name, v in r["default_hmin_interpolation"].items():
        w = v["worst"]
        rows.append(
            f"| {v['n_states']} {name.replace('_', ' ')} (seed {v['seed']}) | {pct(v['max'])} "
            f"| {pct(v['median'])} | {v['n_over_3pct']} | {w['speed']:.0f} rpm, "
            f"{w['load']:.1f} N m, {w['clearance'] * 1e6:.0f} um, {w['viscosity'] * 1e3:.1f} "
            f"mPa s: {100 * w['error']:+.1f} % |"
        )
    sp = r["coarse_nodes_auc_over_seeds"]
    rows += [
        "",
        "Coarse-node AUC over six draws of 20 node states (seeds "
        f"{', '.join(next(iter(sp.values()))['auc_by_seed'])}), by the bank's structures:",
        "",
        "| bank | structures | AUC by seed | mean (SE) |",
        "|---|---|---|---|",
    ]
    for name, v in sp.items():
        by = ", ".join(f"{a:.3f}" for a in v["auc_by_seed"].values())
        rows.append(
            f"| {name} | {v['n_structures']} | {by} | {v['auc_mean']:.3f} ({v['auc_se']:.3f}) |"
        )
    bs = r["coarse_wide_build_s_one_worker"]
    rows.append(
        "\nBuild of the wider coarse table, one worker: "
        + ("cached" if bs is None else f"{bs:.0f} s")
        + "."
    )
    rs = r["full_roughness_sensitivity"]
    med = rs["shift_sd_median_abs"]
    hr = rs["hmin_rel_change_first_to_last"]
    rows += [
        "",
        f"Full fidelity against roughness ({rs['n_states']} states x {rs['n_windows']} windows, "
        f"roughness {', '.join(f'{v:g}' for v in rs['roughness_um'])} um, fixed state and unit): "
        "AUC full vs full "
        + ", ".join(f"{k} um {v:.3f}" for k, v in rs["auc_full_vs_full"].items())
        + f"; shift {rs['roughness_um'][0]:g} -> {rs['roughness_um'][-1]:g} um, median over "
        f"states of |shift| per feature {min(med.values()):.3f}-{max(med.values()):.3f} window "
        f"SDs (no effect: {rs['shift_sd_median_abs_no_effect']:.3f}); largest |mean z| "
        f"{rs['z_mean_max_abs']:.2f} (`{rs['z_mean_max_abs_feature']}`); "
        f"{rs['n_state_feature_over_3']} (state, feature) pairs over |z| 3; h_min change "
        f"{pct(hr['min'])} to {pct(hr['max'])} (median {pct(hr['median'])}).",
    ]
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--out", default=os.path.join(os.path.dirname(__file__), "results", "surrogate")
    )
    a = ap.parse_args(argv)
    from simulator.io import atomic_write_text, write_json

    r = run()
    args = sys.argv[1:] if argv is None else argv
    r["command"] = ("python experiments/surrogate_fidelity.py " + " ".join(args)).strip()
    r["machine"] = (
        f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or 'cpu'}, "
        f"Python {platform.python_version()}"
    )
    os.makedirs(a.out, exist_ok=True)
    write_json(os.path.join(a.out, "fidelity.json"), r)
    atomic_write_text(os.path.join(a.out, "fidelity.md"), _markdown(r))
    print(_markdown(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
