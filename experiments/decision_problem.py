"""The decision problem of ``bigend/BearingWear-v1`` at the defaults, measured (issue 10).

::

    python experiments/decision_problem.py --out experiments/results/v1

writes ``decision_problem.json`` and ``decision_problem.md`` into ``--out`` (atomically):

1. episode lengths (steps and service hours: median, quartiles, share reaching the time
   limit, failure modes) of the random policy and of the harsh and gentle holds on
   ``--units`` units (default 100, reset seeds from ``--length-seed``, default the
   protocol's held-out range 1,000,000);
2. the best constant set-point over the unit population (a ``--grid`` x ``--grid``
   speed x load grid, default 5 x 5, over ``--train-units`` training units, default 48,
   seeds from 10,000) by mean return and by mean energy, and the per-unit best constant
   (an oracle that knows the unit), with their gains in energy and return
   (:mod:`agents.evaluation.decision`).

The surrogate table is the default grid's when it is already cached (``--surrogate-grid
auto``, the default), else the coarse one (about a minute to build); the files say which.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def build_parser():
    from agents.evaluation.runner import DEFAULT_ENV_ID
    from simulator._cli_common import _Parser, _range

    p = _Parser(prog="decision_problem", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="results folder")
    p.add_argument("--env-id", default=DEFAULT_ENV_ID)
    p.add_argument(
        "--surrogate-grid",
        choices=("auto", "coarse", "default"),
        default="auto",
        help="response table (auto: default if cached, else coarse)",
    )
    p.add_argument("--units", type=_range("--units", 1, 10**5, integer=True), default=100)
    p.add_argument(
        "--length-seed", type=_range("--length-seed", 0, 2**31 - 1, integer=True),
        default=1_000_000,
    )  # fmt: skip
    p.add_argument(
        "--train-units", type=_range("--train-units", 1, 10**5, integer=True), default=48
    )
    p.add_argument("--grid", type=_range("--grid", 1, 101, integer=True), default=5)
    p.add_argument(
        "--max-episode-steps",
        type=_range("--max-episode-steps", 1, 10**6, integer=True),
        default=None,
        help="time limit (default: the registration's)",
    )
    p.add_argument("--no-progress", action="store_true")
    return p


def _grid_choice(choice, env_id):
    """``(grid name, why)``: the default table if cached (or asked for), else coarse."""
    if choice != "auto":
        return choice, "asked for"
    import gymnasium as gym

    import envs  # noqa: F401
    from envs.surrogate import GRIDS, ResponseTable, cache_dir

    phys = gym.make(env_id, surrogate_grid="coarse").unwrapped.physics
    key = ResponseTable.cache_key(GRIDS["default"], phys)
    if os.path.exists(os.path.join(cache_dir(), f"surrogate-{key}.npz")):
        return "default", "the default table was cached"
    return "coarse", "no default table was cached (building it takes 5-20 min)"


def _fmt(x, nd=0):
    return f"{x:,.{nd}f}"


def _markdown(res) -> str:
    env = res["env"]
    lines = [
        f"# The decision problem of `{env['env_id']}` (issue 10)",
        "",
        f"Command: `{res['command']}`",
        "",
        f"Machine: {res['machine']}. Wall time: {res['wall_s'] / 60:.1f} min.",
        "",
        f"Surrogate table: `{env['surrogate_grid']}` ({env['surrogate_grid_why']}). Default "
        f"physics: {env['hours_per_step']:g} h steps, time limit {env['max_episode_steps']} "
        f"steps ({env['max_episode_steps'] * env['hours_per_step']:,.0f} h), failure penalty "
        f"{env['failure_penalty_kwh']:,.0f} kWh, stochastic degradation on.",
        "",
        f"## Episode lengths ({res['lengths_units']['n']} units, reset seeds "
        f"{res['lengths_units']['first']}-{res['lengths_units']['last']})",
        "",
        "| policy | steps q25 / median / q75 | hours q25 / median / q75 | reach time limit "
        "| failure modes | mean energy [kWh] | mean return [kWh] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in res["episode_lengths"].items():
        s, h = r["steps"], r["hours"]
        modes = ", ".join(f"{k} {v}" for k, v in r["failure_modes"].items())
        lines.append(
            f"| {name} | {s['q25']:g} / {s['median']:g} / {s['q75']:g} | "
            f"{_fmt(h['q25'])} / {_fmt(h['median'])} / {_fmt(h['q75'])} | "
            f"{r['share_time_limit']:.0%} | {modes} | {_fmt(r['mean_energy_kwh'])} | "
            f"{_fmt(r['mean_return_kwh'])} |"
        )
    v = res["value_of_information"]
    lines += [
        "",
        f"## Best constant and per-unit best constant ({v['grid'][0]} x {v['grid'][1]} grid, "
        f"{v['n_units']} training units, reset seeds {res['train_units']['first']}-"
        f"{res['train_units']['last']})",
        "",
    ]
    for sel, crit in (("by_return", "mean return"), ("by_energy", "mean energy")):
        s = v[sel]
        b, o = s["best_constant"], s["oracle"]
        lines += [
            f"Selected by {crit}:",
            "",
            "| policy | set-point | mean energy [kWh] | mean return [kWh] | failure rate "
            "| mean life [h] |",
            "|---|---|---|---|---|---|",
            f"| best population constant | {b['speed_rpm']:g} rpm / {b['load_nm']:g} N m | "
            f"{_fmt(b['mean_energy_kwh'])} | {_fmt(b['mean_return_kwh'])} | "
            f"{b['failure_rate']:.2f} | {_fmt(b['mean_life_h'])} |",
            "| oracle (per-unit best constant) | "
            + ", ".join(
                f"{p['speed_rpm']:g}/{p['load_nm']:g} x{p['units']}" for p in o["setpoints"][:6]
            )
            + (" ..." if len(o["setpoints"]) > 6 else "")
            + f" | {_fmt(o['mean_energy_kwh'])} | {_fmt(o['mean_return_kwh'])} | "
            f"{o['failure_rate']:.2f} | {_fmt(o['mean_life_h'])} |",
            "",
            f"Oracle gain: energy {s['energy_gain']:+.1%}, return {s['return_gain']:+.1%}.",
            "",
        ]
    g = v["by_return"]["return_gain"]
    e = v["by_energy"]["energy_gain"]
    verdict = (
        "at least 10 %: the decision problem is real (issue 10's check passes)"
        if min(g, e) >= 0.10
        else "**below 10 %: the decision problem is too easy to need learning**"
    )
    lines += [
        f"Verdict: the oracle gains {e:+.1%} energy (selection by energy) and {g:+.1%} return "
        f"(selection by return) over the best population constant, {verdict}. On v0 the "
        "energy gain was 64 %.",
        "",
        "### Mean KPIs of every grid point (training units)",
        "",
        "| speed [rpm] | load [N m] | mean energy [kWh] | mean return [kWh] | failure rate "
        "| mean life [h] |",
        "|---|---|---|---|---|---|",
    ]
    for row in res["grid_table"]:
        lines.append(
            f"| {row['speed_rpm']:g} | {row['load_nm']:g} | {_fmt(row['energy_kwh'])} | "
            f"{_fmt(row['return_kwh'])} | {row['failure_rate']:.2f} | {_fmt(row['life_h'])} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    import gymnasium as gym

    from agents.evaluation.baselines import SetpointGrid
    from agents.evaluation.decision import constant_value_of_information, episode_lengths
    from agents.evaluation.protocol import TRAIN_SEED_START, check_out_dir
    from agents.evaluation.runner import UnitRunner
    from simulator.io import atomic_write_text, to_jsonable, write_json

    out = check_out_dir(args.out)
    t0 = time.time()
    grid_name, why = _grid_choice(args.surrogate_grid, args.env_id)
    kw = {"surrogate_grid": grid_name}
    if args.max_episode_steps is not None:
        kw["max_episode_steps"] = args.max_episode_steps
    progress = not args.no_progress
    runner = UnitRunner(args.env_id, kw)
    try:
        ph = runner.physics
        limit = runner.single_env().spec.max_episode_steps
        lseeds = list(range(args.length_seed, args.length_seed + args.units))
        lengths = episode_lengths(runner, lseeds, progress=progress)
        tseeds = list(range(TRAIN_SEED_START, TRAIN_SEED_START + args.train_units))
        voi, table, _ = constant_value_of_information(
            runner, tseeds, SetpointGrid(args.grid, args.grid), progress=progress
        )
    finally:
        runner.close()
    wall = time.time() - t0
    cmd = "python experiments/decision_problem.py " + " ".join(argv or sys.argv[1:])
    machine = (
        f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or 'cpu'}, "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}"
    )
    res = {
        "command": cmd.strip(),
        "machine": machine,
        "wall_s": round(wall, 1),
        "env": {
            "env_id": args.env_id,
            "env_kwargs": kw,
            "surrogate_grid": grid_name,
            "surrogate_grid_why": why,
            "hours_per_step": ph.hours_per_step,
            "max_episode_steps": limit,
            "failure_penalty_kwh": ph.failure_penalty_kwh,
            "speed_range_rpm": list(ph.speed_range_rpm),
            "load_range_nm": list(ph.load_range_nm),
            "gymnasium": gym.__version__,
        },
        "lengths_units": {"n": args.units, "first": lseeds[0], "last": lseeds[-1]},
        "episode_lengths": lengths,
        "train_units": {"n": args.train_units, "first": tseeds[0], "last": tseeds[-1]},
        "value_of_information": voi,
        "grid_table": table.to_dict(orient="records"),
    }
    res = to_jsonable(res)
    write_json(out / "decision_problem.json", res)
    atomic_write_text(out / "decision_problem.md", _markdown(res))
    print(
        json.dumps(
            {
                "energy_gain": voi["by_energy"]["energy_gain"],
                "return_gain": voi["by_return"]["return_gain"],
                "wall_s": round(wall, 1),
            }
        )
    )
    print(f"wrote {out}/decision_problem.json, decision_problem.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
