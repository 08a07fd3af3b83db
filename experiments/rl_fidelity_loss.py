"""Issue 15: where a grid agent's gain goes between the surrogate and the full simulator.

The full-fidelity check (``experiments/rl_results.py --full-units N``) runs each training
seed's agent on the first held-out units at both fidelities (``full/units.csv``);
``experiments/rl_commit_map.py --full-units N`` records the grid point each seed commits
each of those units to from the surrogate's probe reading and from the full simulator's
(``commit_map.json``). Joined, they split the agent's unit-runs (seed x unit) into those
whose committed grid point is the same at both fidelities and those the full-fidelity
reading *moved* to another point, and the energy the agent loses at full fidelity
(full minus surrogate, summed over unit-runs) between the two.

Writes ``--results/fidelity_loss.json`` and ``--results/figures/fidelity_loss.png``
(each unit-run's full-fidelity energy against its surrogate energy, moved ones marked,
the best constant's units beside them). Reads only committed files; the command::

    python experiments/rl_fidelity_loss.py --results experiments/results/rl-commit-grid-risk \
        --algo ppo_commit_grid_risk
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from simulator.io import write_json  # noqa: E402


def build_parser():
    from simulator._cli_common import _Parser

    p = _Parser(prog="rl_fidelity_loss", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="a protocol results folder of a grid agent")
    p.add_argument("--algo", required=True, help="the agent (a policy of full/units.csv)")
    return p


def unit_runs(results, policy):
    """``(agent, best)``: the agent's unit-runs of the full-fidelity check, indexed by
    (run seed, unit seed), with columns ``energy_surrogate``, ``energy_full`` [kWh],
    ``failed_surrogate``, ``failed_full``, ``power_surrogate``, ``power_full`` (speed x
    load of the grid point committed from each probe reading [rpm N m]) and ``moved``
    (the two differ), and the best constant's units with the two energies.
    Refuses a folder without both files or whose commit map lacks a unit-run."""
    import pandas as pd

    results = Path(results)
    for f in ("full/units.csv", "commit_map.json"):
        if not (results / f).is_file():
            raise FileNotFoundError(
                f"{results / f} is missing: the split needs the full-fidelity check "
                "(full/units.csv) and its commit map (commit_map.json)"
            )
    u = pd.read_csv(results / "full" / "units.csv")
    if policy not in set(u.policy):
        raise ValueError(
            f"policy={policy!r} is not in {results}/full/units.csv: {sorted(set(u.policy))}"
        )
    a = u[u.policy == policy].pivot_table(
        index=["run_seed", "unit_seed"], columns="fidelity", values=["energy_kwh", "failed"],
        aggfunc="first",
    )  # fmt: skip
    out = pd.DataFrame(index=a.index)
    for fid in ("surrogate", "full"):
        out[f"energy_{fid}"] = a["energy_kwh"][fid].astype(float)
        out[f"failed_{fid}"] = a["failed"][fid].astype(bool)
    with open(results / "commit_map.json", encoding="utf-8") as f:
        cm = {r["unit_seed"]: r for r in json.load(f)["full_fidelity"]["units"]}
    try:
        sp = {f: [cm[us][f"seed{rs}"][f] for rs, us in out.index] for f in ("surrogate", "full")}
    except KeyError as e:
        raise ValueError(f"{results}/commit_map.json has no commit for unit-run {e}") from None
    out["moved"] = [a != b for a, b in zip(sp["surrogate"], sp["full"], strict=True)]
    for fid, v in sp.items():
        out[f"power_{fid}"] = [float(x[0] * x[1]) for x in v]
    b = u[u.policy == "best_constant"].pivot_table(
        index="unit_seed", columns="fidelity", values="energy_kwh", aggfunc="first"
    )
    best = pd.DataFrame({"energy_surrogate": b["surrogate"], "energy_full": b["full"]})
    return out, best


def fidelity_loss(results, policy, runs=None) -> dict:
    """The split of :func:`unit_runs`: unit-runs in all and moved, the moved ones' share
    of the summed energy difference (full minus surrogate) [%], the mean difference of
    the others and of the best constant's units [kWh], and the others that survive on the
    surrogate and fail at full fidelity. ``runs``: :func:`unit_runs`'s tables, if read."""
    a, best = runs if runs is not None else unit_runs(results, policy)
    d = a["energy_full"] - a["energy_surrogate"]
    same = ~a["moved"]
    return {
        "policy": policy,
        "unit_runs": int(len(a)),
        "moved_runs": int(a["moved"].sum()),
        "moved_share_pct": float(100.0 * d[a["moved"]].sum() / d.sum()),
        "energy_difference_kwh": float(d.sum()),
        "same_mean_kwh": float(d[same].mean()),
        "best_constant_mean_kwh": float((best["energy_full"] - best["energy_surrogate"]).mean()),
        "same_fail_flips": int((a["failed_full"] & ~a["failed_surrogate"] & same).sum()),
        "moved_fail_flips": int((a["failed_full"] & ~a["failed_surrogate"] & a["moved"]).sum()),
    }


def figure(runs, policy, rec, path: Path) -> None:
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    a, best = runs
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    k = 1e-3
    ax.scatter(best["energy_surrogate"] * k, best["energy_full"] * k, s=28, marker="s",
               facecolors="none", edgecolors="0.55", label="best constant (units)")  # fmt: skip
    s = a[~a["moved"]]
    ax.scatter(s["energy_surrogate"] * k, s["energy_full"] * k, s=14, color="tab:blue",
               label=f"{policy}: same grid point ({len(s)} unit-runs)")  # fmt: skip
    m = a[a["moved"]]
    ax.scatter(m["energy_surrogate"] * k, m["energy_full"] * k, s=34, color="tab:red", marker="x",
               label=f"moved by the full probe ({len(m)}; "
               f"{rec['moved_share_pct']:.0f} % of the "
               f"{'loss' if rec['energy_difference_kwh'] < 0 else 'net gain'})")  # fmt: skip
    hi = 1.05 * k * max(a[["energy_surrogate", "energy_full"]].to_numpy().max(),
                        best.to_numpy().max())  # fmt: skip
    ax.plot([0, hi], [0, hi], color="k", lw=0.8)
    ax.set_xlim(0, hi)
    ax.set_ylim(0, hi)
    ax.set_xlabel("life energy on the surrogate [MWh]")
    ax.set_ylabel("life energy at full fidelity [MWh]")
    ax.set_title("Full fidelity against the surrogate, per unit-run")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    t = time.time()
    res = Path(args.results)
    runs = unit_runs(res, args.algo)
    rec = fidelity_loss(res, args.algo, runs)
    figure(runs, args.algo, rec, res / "figures" / "fidelity_loss.png")
    rec["wall_s"] = round(time.time() - t, 1)
    write_json(res / "fidelity_loss.json", rec)
    print(f"wrote {res}/fidelity_loss.json and figures/fidelity_loss.png in {rec['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
