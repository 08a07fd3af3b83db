"""Issue 10 item 6: life of a held set-point under uniform and under profile wear growth.

Both runs integrate the same mixed-lubrication Archard law of the simulator
(:func:`simulator.bearing.wear.cycle_wear`, K and H of the v1 env's default bimetal
shell) from a new nominal unit until the mean radial wear depth reaches the v1 service
limit (clearance 2.5 c0, mean depth 1.5 c0):

* **uniform**: the paper's assumption (and the v1 env's): the wear volume spreads evenly
  over the shell, the bore stays round with clearance c0 + V / (2 pi R L);
* **profile**: the local depth map deepens where the asperities carry load (the shell
  frame's time-mean depth rate), and the asperity pressure of the next cycles is
  computed on that worn bore, ``h = c0 + delta(psi) - e cos(psi - psi_min)``.

The hydrodynamic film (finite-length model) sees the equivalent round bore in both runs:
the in-loop FD Reynolds solve with a worn bore is not available in the cycle driver, so
what is measured is the effect of conformal wear on the asperity contact, which is what
drives the wear-rate runaway. Each increment is sized so that the mean depth grows by at
most 1 % of c0 (uniform) or the deepest point by at most 2 % of c0 (profile).

Writes ``experiments/results/v1/worn_profile.json`` and ``.md``::

    python experiments/worn_profile.py
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import time

import numpy as np

from envs.backend import EnvPhysics
from envs.degradation import SHELLS
from simulator import OperatingPoint, default_preset, simulate
from simulator.bearing.wear import cycle_wear
from simulator.io import atomic_write_text, write_json

POINTS = ((3000.0, 110.0), (2625.0, 95.0), (2250.0, 80.0))
NOMINAL = {"clearance": 100e-6, "viscosity": 0.0115, "roughness": 0.35e-6}


def _params(clearance):
    ph = EnvPhysics()
    lining = SHELLS[ph.shell][0]
    return default_preset(
        bearing__clearance=clearance,
        bearing__viscosity=NOMINAL["viscosity"],
        surface__roughness=NOMINAL["roughness"],
        surface__wear_coefficient=ph.wear_coefficient,
        surface__hardness_hv=lining.hardness_hv,
    )


def life(speed, load, growth, n_shell=360, max_increments=400):
    """Hours until the mean wear depth reaches 1.5 c0, and the trajectory."""
    c0 = NOMINAL["clearance"]
    p0 = _params(c0)
    R, L = p0.bearing.radius, p0.bearing.length
    target = 1.5 * c0
    depth = np.zeros(n_shell)
    hours = 0.0
    traj = []
    for _ in range(max_increments):
        mean = float(depth.mean())
        if mean >= target:
            break
        res = simulate(OperatingPoint(speed, load), _params(c0 + mean))
        if growth == "uniform":
            w = cycle_wear(res, n_shell=n_shell)
            rate = w.mean_rate_mixed / (2 * math.pi * R * L)  # mean depth rate [m/s]
            if rate <= 0:
                return math.inf, traj
            dd = min(0.01 * c0, target - mean)
            hours += dd / rate / 3600.0
            depth = depth + dd
        else:
            w = cycle_wear(res, wear_depth=depth if mean > 0 else None, n_shell=n_shell)
            map_ = w.mean_depth_rate
            if map_.max() <= 0:
                return math.inf, traj
            dt = 0.02 * c0 / map_.max()
            # do not overshoot the target mean depth
            if mean + map_.mean() * dt > target:
                dt = (target - mean) / map_.mean()
            hours += dt / 3600.0
            depth = depth + map_ * dt
        traj.append(
            {
                "hours": hours,
                "mean_depth_um": float(depth.mean()) * 1e6,
                "max_depth_um": float(depth.max()) * 1e6,
                "hmin_um": float(res.hmin.min()) * 1e6,
            }
        )
    return hours, traj


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join("experiments", "results", "v1"))
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    t0 = time.time()
    rows = []
    for s, l in POINTS:
        lu, tu = life(s, l, "uniform")
        lp, tp = life(s, l, "profile")
        rows.append(
            {
                "speed_rpm": s,
                "load_nm": l,
                "life_uniform_h": lu,
                "life_profile_h": lp,
                "ratio_profile_over_uniform": lp / lu if lu > 0 else math.nan,
                "max_depth_profile_um": tp[-1]["max_depth_um"] if tp else math.nan,
                "increments_uniform": len(tu),
                "increments_profile": len(tp),
            }
        )
        print(rows[-1], flush=True)
    out = {
        "points": rows,
        "unit": NOMINAL,
        "end": "mean wear depth 1.5 c0 (clearance 2.5 c0)",
        "machine": platform.processor() or platform.machine(),
        "wall_s": time.time() - t0,
        "command": "python experiments/worn_profile.py",
    }
    write_json(os.path.join(a.out, "worn_profile.json"), out)
    md = [
        "# Worn profile against uniform growth (issue 10 item 6)",
        "",
        f"`{out['command']}`, {out['wall_s']:.0f} s on a 2-core Xeon VM. Nominal unit "
        f"(100 um, 11.5 mPa s, 0.35 um), K = {EnvPhysics().wear_coefficient:g}, 40 HV lining "
        "(the v1 defaults), wear factor 1; life = hours until the mean wear depth reaches "
        "1.5 c0.",
        "",
        "| set-point | uniform [h] | profile [h] | profile / uniform | deepest point [um] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        md.append(
            f"| {r['speed_rpm']:.0f} rpm / {r['load_nm']:.0f} N m | {r['life_uniform_h']:.4g} "
            f"| {r['life_profile_h']:.4g} | {r['ratio_profile_over_uniform']:.3f} "
            f"| {r['max_depth_profile_um']:.1f} |"
        )
    atomic_write_text(os.path.join(a.out, "worn_profile.md"), "\n".join(md) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
