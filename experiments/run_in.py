"""Issue 10 items 1 and 6 together: the running-in and abrasion of ``wear_growth="run-in"``
(``bigend/BearingWear-v2``), calibrated and measured.

::

    python experiments/run_in.py --out experiments/results/v2

writes ``run_in.json``, ``run_in.md`` and ``figures/run_in.png`` into ``--out``
(atomically):

1. **Run-in depth scale.** The FD film's profile-growth runs of
   ``experiments/results/v1/worn_profile.json`` (nominal unit, three set-points) against
   the uniform runs at the same set-points: the run-in factor
   ``f(delta) = exp(-(delta / d_r)^2)`` of the mean wear depth that, applied to the
   uniform run's rate, gives the profile run's hours to each mean depth
   (``t(delta) = integral A / (q_uniform f) d delta``, least squares in log hours over the
   samples past 0.3 um). The default ``run_in_depth_um`` is the geometric mean of the
   three fits, rounded to 0.1 um.
2. **Abrasion, calibrated on the design life.** ``abrasion_um_per_kh`` such that the
   nominal unit held at the moderate duty (2250 rpm / 80 N m) from new lives the middle of
   the cited 5,000-6,250 h (``info["rul_h"]`` at reset on the default table, under the
   expected oil factor); the default is that value rounded to two significant figures.
3. **Uniform against run-in lives** of the nominal unit at five holds (v1's uniform
   growth, v2's run-in with abrasion, and the run-in alone: the FD result that the
   mixed-lubrication wear conforms away), and the nominal life's sensitivity to the run-in
   scale (over the fitted spread and the 0.3-6 um spread of the FD runs across the unit
   box, ``worn_profile_units.json``) and to the particle-size exponent.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

#: The cited design life of a passenger-car big end [h] (docs/physics.md, "Service time
#: scale": about 250,000 km at an average 40-50 km/h).
DESIGN_LIFE_H = (5000.0, 6250.0)
#: Holds of the lives table (speed [rpm], load [N m]).
HOLDS = ((3000.0, 110.0), (2625.0, 95.0), (2250.0, 80.0), (1875.0, 80.0), (1500.0, 50.0))
#: Depth scales of the sensitivity [um]: the FD runs' mean depth at their uniform lives
#: spans about 0.3 um (1500/110) to 6 um (the thin-film unit at 3000/110).
BOX_DEPTH_SCALES_UM = (0.3, 6.0)


def fit_depth_scales(path):
    """Least-squares run-in depth scale d_r [um] of each FD set-point (module docstring)."""
    from scipy.integrate import cumulative_trapezoid
    from scipy.optimize import minimize_scalar

    from simulator import default_preset

    base = default_preset()
    area_mm2 = 2.0 * math.pi * base.bearing.radius * base.bearing.length * 1e6
    mm3_per_um = area_mm2 * 1e-3
    d = json.loads(Path(path).read_text())["worn_film"]
    rows = []
    for t in d["trajectories"]:
        du = np.array([r["mean_depth_um"] for r in t["uniform"]])
        ru = np.array([r["rate_mm3_h"] for r in t["uniform"]]) / mm3_per_um  # um/h
        dp = np.array([r["mean_depth_um"] for r in t["profile"]])
        hp = np.array([r["hours"] for r in t["profile"]])
        grid = np.linspace(0.0, dp.max(), 4001)
        qu = np.interp(grid, du, ru)
        sel = dp > 0.3

        def loss(ldr, grid=grid, qu=qu, dp=dp, hp=hp, sel=sel):
            f = np.exp(-((grid / math.exp(ldr)) ** 2))
            tm = np.interp(dp[sel], grid, cumulative_trapezoid(1.0 / (qu * f), grid, initial=0))
            return float(np.mean((np.log(tm) - np.log(hp[sel])) ** 2))

        r = minimize_scalar(loss, bounds=(math.log(0.1), math.log(30.0)), method="bounded")
        dr = math.exp(r.x)
        f = np.exp(-((grid / dr) ** 2))
        rows.append(
            {
                "speed_rpm": t["speed_rpm"],
                "load_nm": t["load_nm"],
                "d_r_um": dr,
                "rms_log_hours": math.sqrt(r.fun),
                "samples": int(sel.sum()),
                # for the figure: the FD runs and the fitted model's hours to each depth
                "curve": {
                    "profile_depth_um": dp.tolist(),
                    "profile_hours": hp.tolist(),
                    "uniform_depth_um": du.tolist(),
                    "uniform_hours": [r_["hours"] for r_ in t["uniform"]],
                    "model_depth_um": grid[1::40].tolist(),
                    "model_hours": cumulative_trapezoid(1.0 / (qu * f), grid,
                                                        initial=0)[1::40].tolist(),
                },
            }
        )
    return rows


def _action(speed, load):
    from envs.backend import EnvPhysics

    ph = EnvPhysics()
    (s0, s1), (l0, l1) = ph.speed_range_rpm, ph.load_range_nm
    return np.array([2 * (speed - s0) / (s1 - s0) - 1, 2 * (load - l0) / (l1 - l0) - 1], np.float32)


def _nominal(physics, grid, stochastic=None):
    """A new nominal unit (``envs.bench.NOMINAL_UNIT``) in an env of ``physics``: (env,
    reset info)."""
    from envs.bearing_wear import BearingWearEnv
    from envs.bench import NOMINAL_UNIT

    env = BearingWearEnv(surrogate_grid=grid, physics=physics)
    opts = dict(NOMINAL_UNIT) if stochastic is None else {**NOMINAL_UNIT, "stochastic": stochastic}
    _, info = env.reset(seed=0, options=opts)
    return env, info


def held_life(physics, speed, load, grid="default"):
    """(Hours to the first failure event of the nominal unit held at (speed, load) from
    new under the expected oil factor, that event)."""
    env, _ = _nominal(physics, grid, stochastic=False)
    _, _, term, _, info = env.step(_action(speed, load))
    return info["rul_h"] + info["operating_hours"], info["failure_mode_next"] or info["failure"]


def depth_after(physics, speed, load, hours, grid="default"):
    """Mean wear depth [um] of the nominal unit held at (speed, load) for ``hours`` from
    new (in equal steps of at most 1000 h)."""
    from envs.bench import NOMINAL_UNIT

    n = max(1, math.ceil(hours / 1000.0))
    env, info = _nominal({**physics, "hours_per_step": hours / n}, grid, stochastic=False)
    a = _action(speed, load)
    for _ in range(n):
        _, _, term, _, info = env.step(a)
        if term:
            break
    return info["clearance_um"] - NOMINAL_UNIT["clearance_um"]


def nominal_life(physics, grid="default"):
    """The nominal unit's life at the moderate duty: ``info["rul_h"]`` at reset
    (``nominal_life_h`` of the benchmark)."""
    _, info = _nominal(physics, grid)
    return float(info["rul_h"]), info["failure_mode_next"]


def calibrate_abrasion(physics, target_h, grid="default"):
    """``abrasion_um_per_kh`` at which :func:`nominal_life` is ``target_h`` (bisection in
    log; the life falls monotonically with the abrasion rate)."""
    from scipy.optimize import brentq

    def f(la):
        return math.log(nominal_life({**physics, "abrasion_um_per_kh": math.exp(la)}, grid)[0])

    return math.exp(brentq(lambda la: f(la) - math.log(target_h), math.log(0.1), math.log(1e3),
                           xtol=1e-6))  # fmt: skip


def run(source, grid="default"):
    from envs.backend import EnvPhysics

    t0 = time.perf_counter()
    fits = fit_depth_scales(source)
    d_r_fit = math.exp(np.mean([math.log(r["d_r_um"]) for r in fits]))
    ph = EnvPhysics()
    # the run-in alone (no abrasion, m = 1 as in the FD runs) against the FD profile runs
    # at their last hours: the mean depth each reached
    fd = json.loads(Path(source).read_text())["worn_film"]["trajectories"]
    steady = {"wear_growth": "run-in", "abrasion_um_per_kh": 0.0, "oil_ageing": 0.0,
              "contamination_rate_per_kh": 0.0}  # fmt: skip
    horizon = []
    for t in fd:
        last = t["profile"][-1]
        horizon.append(
            {
                "speed_rpm": t["speed_rpm"],
                "load_nm": t["load_nm"],
                "hours": last["hours"],
                "fd_mean_depth_um": last["mean_depth_um"],
                "env_mean_depth_um": depth_after(steady, t["speed_rpm"], t["load_nm"],
                                                 last["hours"], grid),  # fmt: skip
            }
        )
    target = 0.5 * (DESIGN_LIFE_H[0] + DESIGN_LIFE_H[1])
    runin = {"wear_growth": "run-in", "run_in_depth_um": ph.run_in_depth_um,
             "abrasion_size_exponent": ph.abrasion_size_exponent}  # fmt: skip
    abr_cal = calibrate_abrasion(runin, target, grid)
    default_runin = {"wear_growth": "run-in"}
    life_default, mode_default = nominal_life(default_runin, grid)
    holds = []
    for s, ld in HOLDS:
        u_life, u_mode = held_life({}, s, ld, grid)
        r_life, r_mode = held_life(default_runin, s, ld, grid)
        a_life, a_mode = held_life({**default_runin, "abrasion_um_per_kh": 0.0}, s, ld, grid)
        holds.append(
            {
                "speed_rpm": s,
                "load_nm": ld,
                "life_uniform_h": u_life,
                "failure_uniform": u_mode,
                "life_run_in_h": r_life,
                "failure_run_in": r_mode,
                "life_run_in_archard_only_h": a_life,
                "ratio_run_in_over_uniform": r_life / u_life if math.isfinite(u_life) else None,
            }
        )
    sens = []
    lo = min(r["d_r_um"] for r in fits)
    hi = max(r["d_r_um"] for r in fits)
    for name, val in (("d_r fit min", lo), ("d_r fit max", hi),
                      ("d_r box low", BOX_DEPTH_SCALES_UM[0]),
                      ("d_r box high", BOX_DEPTH_SCALES_UM[1])):  # fmt: skip
        life, _ = nominal_life({**default_runin, "run_in_depth_um": val}, grid)
        sens.append({"setting": name, "run_in_depth_um": val, "nominal_life_h": life,
                     "change_pct": 100.0 * (life / life_default - 1.0)})  # fmt: skip
    for beta in (ph.abrasion_size_exponent - 0.5, ph.abrasion_size_exponent + 0.5):
        life, _ = nominal_life({**default_runin, "abrasion_size_exponent": beta}, grid)
        sens.append({"setting": f"beta {beta:g}", "abrasion_size_exponent": beta,
                     "nominal_life_h": life,
                     "change_pct": 100.0 * (life / life_default - 1.0)})  # fmt: skip
    return {
        "command": "python experiments/run_in.py --out experiments/results/v2",
        "source": str(source),
        "surrogate_grid": grid,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "depth_scale_fits": fits,
        "depth_scale_geomean_um": d_r_fit,
        "run_in_horizon": horizon,
        "run_in_depth_um": ph.run_in_depth_um,
        "design_life_h": list(DESIGN_LIFE_H),
        "target_life_h": target,
        "abrasion_calibrated_um_per_kh": abr_cal,
        "abrasion_um_per_kh": ph.abrasion_um_per_kh,
        "abrasion_size_exponent": ph.abrasion_size_exponent,
        "nominal_life_h": life_default,
        "nominal_life_failure": mode_default,
        "holds": holds,
        "sensitivity": sens,
        "wall_s": time.perf_counter() - t0,
    }


def figure(r, path):
    """Left: the FD runs' hours to each mean depth (profile and uniform growth) and the
    fitted run-in model; right: the nominal unit's lives at the holds, v1 against v2."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from simulator.plotting import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, x in enumerate(r["depth_scale_fits"]):
        c = x["curve"]
        col = f"C{k}"
        lab = f"{x['speed_rpm']:.0f}/{x['load_nm']:.0f}"
        a.loglog(c["profile_hours"][1:], c["profile_depth_um"][1:], ".", color=col, ms=3,
                 label=f"{lab} FD profile")  # fmt: skip
        a.loglog(c["uniform_hours"][1:], c["uniform_depth_um"][1:], ":", color=col,
                 label=f"{lab} FD uniform")  # fmt: skip
        a.loglog(c["model_hours"], c["model_depth_um"], "-", color=col, lw=1.2,
                 label=f"{lab} run-in fit, d_r = {x['d_r_um']:.2f} um")  # fmt: skip
    a.set_xlabel("service hours [h]")
    a.set_ylabel("mean wear depth [um]")
    a.set_ylim(0.1, 200)
    a.set_title("Running-in: FD profile runs and the fitted factor")
    a.legend(fontsize=6.5, ncol=1)
    labels = [f"{x['speed_rpm']:.0f}/{x['load_nm']:.0f}" for x in r["holds"]]
    xs = np.arange(len(labels))
    cap = 1e6

    def clip(v):
        return cap if v is None or not math.isfinite(v) else v

    b.bar(xs - 0.2, [clip(x["life_uniform_h"]) for x in r["holds"]], 0.4,
          label="v1: uniform growth")  # fmt: skip
    b.bar(xs + 0.2, [clip(x["life_run_in_h"]) for x in r["holds"]], 0.4,
          label="v2: run-in + abrasion")  # fmt: skip
    lo, hi = r["design_life_h"]
    b.axhspan(lo, hi, color="0.85", zorder=0, label="cited design life")
    b.set_yscale("log")
    b.set_xticks(xs, labels)
    b.set_xlabel("held set-point [rpm / N m]")
    b.set_ylabel("life of the nominal unit [h] (bars at 1e6: never fails)")
    b.set_title("Lives at held set-points")
    b.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _h(x):
    return "never" if x is None or not math.isfinite(x) else f"{x:,.0f}"


def markdown(r):
    lines = [
        "# Running-in and abrasion (`wear_growth=\"run-in\"`, bigend/BearingWear-v2)",
        "",
        f"`{r['command']}`, {r['wall_s']:.0f} s ({r['machine']}), {r['surrogate_grid']} "
        "surrogate table, nominal unit (100 um, 11.5 mPa s, 0.35 um, multiplier 1).",
        "",
        "![run-in fit and lives](figures/run_in.png)",
        "",
        "## Run-in depth scale, fitted on the FD profile runs",
        "",
        "| set-point | d_r [um] | rms error of log hours | samples |",
        "|---|---|---|---|",
    ]
    for x in r["depth_scale_fits"]:
        lines.append(f"| {x['speed_rpm']:.0f}/{x['load_nm']:.0f} | {x['d_r_um']:.2f} | "
                     f"{x['rms_log_hours']:.2f} | {x['samples']} |")  # fmt: skip
    lines += [
        "",
        f"Geometric mean {r['depth_scale_geomean_um']:.2f} um; the default "
        f"`run_in_depth_um` is {r['run_in_depth_um']:g} um.",
        "",
        "The run-in alone (no abrasion, no oil factor, as in the FD runs) on the env's table "
        "rate, held to each FD run's last hours, against the FD run's mean depth then:",
        "",
        "| set-point | hours | FD profile run [um] | env, run-in alone [um] |",
        "|---|---|---|---|",
    ]
    for x in r["run_in_horizon"]:
        lines.append(f"| {x['speed_rpm']:.0f}/{x['load_nm']:.0f} | {x['hours']:,.0f} | "
                     f"{x['fd_mean_depth_um']:.2f} | {x['env_mean_depth_um']:.2f} |")  # fmt: skip
    lines += [
        "",
        "## Abrasion calibrated on the design life",
        "",
        f"The nominal unit at 2250/80 lives the middle of the cited "
        f"{r['design_life_h'][0]:,.0f}-{r['design_life_h'][1]:,.0f} h at "
        f"`abrasion_um_per_kh` = {r['abrasion_calibrated_um_per_kh']:.3f}; the default, "
        f"{r['abrasion_um_per_kh']:g}, gives {r['nominal_life_h']:,.0f} h "
        f"({r['nominal_life_failure']}).",
        "",
        "## Lives of the nominal unit at held set-points [h]",
        "",
        "| hold | uniform growth (v1) | run-in + abrasion (v2) | run-in alone | v2 / v1 |",
        "|---|---|---|---|---|",
    ]
    for x in r["holds"]:
        ratio = x["ratio_run_in_over_uniform"]
        lines.append(
            f"| {x['speed_rpm']:.0f}/{x['load_nm']:.0f} | {_h(x['life_uniform_h'])} "
            f"({x['failure_uniform'] or '-'}) | {_h(x['life_run_in_h'])} "
            f"({x['failure_run_in'] or '-'}) | {_h(x['life_run_in_archard_only_h'])} | "
            f"{'-' if ratio is None else f'{ratio:.2f}'} |"
        )
    lines += ["", "## Sensitivity of the nominal life", "", "| setting | life [h] | change |",
              "|---|---|---|"]  # fmt: skip
    for x in r["sensitivity"]:
        val = x.get("run_in_depth_um", x.get("abrasion_size_exponent"))
        lines.append(f"| {x['setting']} ({val:.2f}) | {x['nominal_life_h']:,.0f} | "
                     f"{x['change_pct']:+.1f} % |")  # fmt: skip
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    import argparse

    from simulator.io import atomic_write_text, write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--source", default="experiments/results/v1/worn_profile.json")
    ap.add_argument("--out", default="experiments/results/v2")
    ap.add_argument("--surrogate-grid", choices=("default", "coarse"), default="default")
    a = ap.parse_args(argv)
    r = run(a.source, a.surrogate_grid)
    os.makedirs(a.out, exist_ok=True)
    write_json(os.path.join(a.out, "run_in.json"), r)
    atomic_write_text(os.path.join(a.out, "run_in.md"), markdown(r))
    figure(r, os.path.join(a.out, "figures", "run_in.png"))
    print(markdown(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
