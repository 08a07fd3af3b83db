"""Issue 15's results: train the agents over seeds, tune the baselines, evaluate held out.

The one documented command (about 2 hours on a 2-core machine with the defaults)::

    python experiments/rl_results.py --out experiments/results/rl

1. trains each agent of ``--algos`` (default ``ppo,sac,recurrentppo``) for ``--seeds``
   training seeds (default 5) with the budget per run of ``--timesteps`` (default
   ``ppo=150000,sac=30000,recurrentppo=60000``), each run with a periodic deterministic
   evaluation on 20 validation units (the learning curves) into
   ``--runs-dir/<algo>/seed<k>``; a run folder that already holds ``config.yml`` is
   kept (the script resumes);
2. runs the protocol (``agents.evaluation.protocol.run_protocol``): the baselines tuned on
   ``--train-units`` training units, every policy on ``--units`` held-out units (default
   100) on the surrogate, into ``--out``;
3. with ``--full-units N`` (default 20; 0 skips it), the same on the first N held-out
   units at full fidelity into ``--out/full``, and the share of each agent's surrogate
   improvement over the best constant that it keeps there, on the same units
   (``full/retention.json``);
4. writes ``--out/README.md``: the command, machine, wall time, budgets, seed ranges, the
   value of information (oracle minus best constant) first, then the table and the
   verdicts of the issue's checks.

Use ``--env-id`` (default ``bigend/BearingWear-v1``) and ``--env-kwargs`` (JSON, e.g.
``'{"surrogate_grid": "coarse"}'`` for a quick check) to change the env.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DEFAULT_ALGOS = "ppo,sac,recurrentppo"
DEFAULT_TIMESTEPS = "ppo=150000,sac=30000,recurrentppo=60000"


def _timesteps(text):
    out = {}
    for part in text.split(","):
        if not part.strip():
            continue
        try:
            k, v = part.split("=")
            out[k.strip()] = int(float(v))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"--timesteps: {part!r} is not ALGO=STEPS (e.g. ppo=150000)"
            ) from None
        if out[k.strip()] < 1:
            raise argparse.ArgumentTypeError(f"--timesteps: {part!r} must be >= 1 step")
    return out


def build_parser():
    from agents.evaluation.cli import _env_kwargs
    from agents.evaluation.runner import DEFAULT_ENV_ID
    from agents.train import ALGOS
    from simulator._cli_common import _Parser, _range

    p = _Parser(prog="rl_results", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="results folder")
    p.add_argument("--runs-dir", default="runs/rl", help="training run folders (default runs/rl)")
    p.add_argument("--algos", default=DEFAULT_ALGOS, help=f"subset of {','.join(ALGOS)}")
    p.add_argument("--seeds", type=_range("--seeds", 1, 100, integer=True), default=5)
    p.add_argument("--timesteps", type=_timesteps, default=_timesteps(DEFAULT_TIMESTEPS))
    p.add_argument("--units", type=_range("--units", 1, 10**6, integer=True), default=100)
    p.add_argument(
        "--train-units", type=_range("--train-units", 1, 10**6, integer=True), default=100
    )
    p.add_argument("--full-units", type=_range("--full-units", 0, 10**4, integer=True), default=20)
    p.add_argument("--eval-freq", type=_range("--eval-freq", 1, 10**9, integer=True), default=None)
    p.add_argument("--eval-units", type=_range("--eval-units", 1, 10**5, integer=True), default=20)
    p.add_argument("--grid", type=_range("--grid", 1, 101, integer=True), default=5)
    p.add_argument("--n-boot", type=_range("--n-boot", 100, 10**6, integer=True), default=2000)
    p.add_argument("--env-id", default=DEFAULT_ENV_ID)
    p.add_argument("--env-kwargs", type=_env_kwargs, default={})
    p.add_argument("--no-progress", action="store_true")
    return p


def _retention(sur_units, full_units, n):
    """Share of each agent's IQM improvement over best_constant kept at full fidelity,
    both measured on the same first ``n`` held-out units."""
    import numpy as np

    from agents.evaluation.stats import iqm

    out = {}
    seeds = sorted(full_units["unit_seed"].unique())[:n]

    def gain(df, name):
        a = df[(df.policy == name) & df.unit_seed.isin(seeds)]["energy_kwh"].to_numpy()
        b = df[(df.policy == "best_constant") & df.unit_seed.isin(seeds)]["energy_kwh"]
        return iqm(a) - iqm(b.to_numpy())

    for name in sorted(set(full_units.policy) - {"best_constant", "threshold", "oracle", "random"}):
        gs, gf = gain(sur_units, name), gain(full_units, name)
        out[name] = {
            "surrogate_improvement_kwh": gs,
            "full_improvement_kwh": gf,
            "retained": (gf / gs) if gs > 0 else None,
            "meets_80_percent": bool(gs > 0 and gf / gs >= 0.8) if np.isfinite(gs) else False,
            "n_units": len(seeds),
        }
    return out


def _verdicts(summary):
    lines = []
    bc, orc = summary.get("best_constant"), summary.get("oracle")
    if bc and orc:
        voi = orc["iqm_energy_kwh"] - bc["iqm_energy_kwh"]
        rel = voi / bc["iqm_energy_kwh"] if bc["iqm_energy_kwh"] else float("nan")
        lines.append(
            f"* Value of information (oracle minus best constant, IQM energy): {voi:.0f} kWh "
            f"({rel:+.1%})."
        )
        if rel < 0.10:
            lines.append(
                "* **The oracle gains less than 10 % over the best constant: the decision "
                "problem is too easy to need learning** (issue 15: change the env's "
                "economics)."
            )
    agents = {k: v for k, v in summary.items() if "improvement_vs_best_constant_ci95" in v}
    if agents and bc:
        best = max(agents, key=lambda k: agents[k]["iqm_energy_kwh"])
        a = agents[best]
        lo, hi = a["improvement_vs_best_constant_ci95"]
        lines.append(
            f"* Best agent: `{best}`, IQM gain over best constant "
            f"{a['improvement_vs_best_constant_kwh']:+.0f} kWh, "
            f"95 % CI [{lo:+.0f}, {hi:+.0f}]: "
            + ("**above zero**" if lo > 0 else "**not above zero**")
            + f"; failure rate {a['failure_rate']:.2f} vs {bc['failure_rate']:.2f} "
            + ("(no higher)." if a["failure_rate"] <= bc["failure_rate"] else "(**higher**).")
        )
        if orc:
            gap = orc["iqm_energy_kwh"] - bc["iqm_energy_kwh"]
            closed = a["improvement_vs_best_constant_kwh"] / gap if gap > 0 else float("nan")
            lines.append(
                f"* Share of the best-constant-to-oracle gap closed: {closed:.0%} "
                + ("(at least half)." if closed >= 0.5 else "(**less than half**).")
            )
    return lines


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from agents.evaluation.baselines import SetpointGrid
    from agents.evaluation.protocol import (
        HELD_OUT_SEED_START,
        TRAIN_SEED_START,
        check_out_dir,
        run_protocol,
    )
    from agents.train import ALGOS, CONFIG_FILE, EVAL_SEED_START, train
    from simulator.io import atomic_write_text, write_json

    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    bad = [a for a in algos if a not in ALGOS]
    if bad:
        print(
            f"rl_results: error: --algos: {bad} not allowed; choose from {ALGOS}", file=sys.stderr
        )
        return 2
    missing = [a for a in algos if a not in args.timesteps]
    if missing:
        print(f"rl_results: error: --timesteps has no budget for {missing}", file=sys.stderr)
        return 2
    out = check_out_dir(args.out)
    runs_dir = check_out_dir(args.runs_dir)
    t0 = time.time()
    progress = not args.no_progress
    runs, train_s = [], {}
    for algo in algos:
        n = args.timesteps[algo]
        eval_freq = args.eval_freq or max(n // 10, 1)
        for seed in range(args.seeds):
            d = runs_dir / algo / f"seed{seed}"
            t = time.time()
            if not (d / CONFIG_FILE).is_file():
                print(f"training {algo} seed {seed}: {n} steps -> {d}", flush=True)
                train(
                    algo,
                    env_id=args.env_id,
                    n_timesteps=n,
                    seed=seed,
                    out_dir=d,
                    env_kwargs_override=args.env_kwargs or None,
                    progress=progress,
                    eval_freq=eval_freq,
                    eval_units=args.eval_units,
                )
            train_s[f"{algo}/seed{seed}"] = round(time.time() - t, 1)
            runs.append(d)
    t_train = time.time() - t0
    grid = SetpointGrid(args.grid, args.grid)
    common = dict(
        env_id=args.env_id,
        env_kwargs=args.env_kwargs,
        n_train_units=args.train_units,
        grid=grid,
        n_boot=args.n_boot,
        progress=progress,
    )
    summary = run_protocol(runs, n_units=args.units, out_dir=out, fidelity="surrogate", **common)
    t_sur = time.time() - t0 - t_train
    retention = None
    if args.full_units:
        import pandas as pd

        full = out / "full"
        run_protocol(
            runs,
            n_units=args.full_units,
            out_dir=full,
            fidelity="full",
            n_trajectories=1,
            **common,
        )
        retention = _retention(
            pd.read_csv(out / "units.csv"), pd.read_csv(full / "units.csv"), args.full_units
        )
        write_json(full / "retention.json", retention)
    wall = time.time() - t0
    write_json(out / "timings.json", {"train_s": train_s, "wall_s": round(wall, 1)})
    cmd = "python experiments/rl_results.py " + " ".join(
        json.dumps(a) if " " in a or "{" in a else a for a in (argv or sys.argv[1:])
    )
    machine = (
        f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or 'cpu'}, "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}"
    )
    lines = [
        "# RL results (issue 15)",
        "",
        f"Command: `{cmd}`",
        "",
        f"Machine: {machine}. Wall time: {wall / 60:.1f} min (training {t_train / 60:.1f} min, "
        f"surrogate evaluation {t_sur / 60:.1f} min).",
        "",
        f"Env `{args.env_id}` with env kwargs `{json.dumps(args.env_kwargs)}`. Agents: "
        + ", ".join(f"{a} ({args.timesteps[a]} steps per run)" for a in algos)
        + f", {args.seeds} training seeds each (seeds 0..{args.seeds - 1}). Baselines tuned "
        f"on {args.train_units} training units (reset seeds from {TRAIN_SEED_START}); "
        f"learning curves on {args.eval_units} validation units (seeds from "
        f"{EVAL_SEED_START}); {args.units} held-out units (seeds from {HELD_OUT_SEED_START}). "
        "Protocol: `docs/evaluation.md`.",
        "",
        "## Value of information and the checks",
        "",
        *_verdicts(summary),
        "",
        "## KPI table (surrogate)",
        "",
        (out / "kpi.md").read_text(),
    ]
    if retention is not None:
        lines += ["## Full fidelity", "", (out / "full" / "kpi.md").read_text(), ""]
        for name, r in retention.items():
            kept = "n/a" if r["retained"] is None else f"{r['retained']:.0%}"
            lines.append(
                f"* `{name}`: improvement over best constant on the same {r['n_units']} units, "
                f"surrogate {r['surrogate_improvement_kwh']:+.0f} kWh, full "
                f"{r['full_improvement_kwh']:+.0f} kWh: kept {kept}"
                + (" (>= 80 %)." if r["meets_80_percent"] else " (**below 80 %** or no gain).")
            )
        lines.append("")
    lines += [
        "## Figures",
        "",
        *[f"* `figures/{p.name}`" for p in sorted((out / "figures").glob("*.png"))],
        "",
    ]
    atomic_write_text(out / "README.md", "\n".join(lines))
    print(f"wrote {out}/README.md, summary.json, kpi.*, figures/ in {wall / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
