"""Issue 15's results: train the agents over seeds, tune the baselines, evaluate held out.

The one documented command (16-19 minutes on the shared 2-core machine with the
defaults, measured; ``experiments/results/rl/README.md`` has the wall time)::

    python experiments/rl_results.py --out experiments/results/rl --runs-dir /tmp/rl-runs

1. trains each agent of ``--algos`` (default ``ppo,ppo_framestack,sac,ppo_residual``) for
   ``--seeds`` training seeds (default 5) with the budget per run of ``--timesteps``
   (default ``ppo=160000,ppo_framestack=160000,sac=40000,ppo_residual=160000``),
   ``--workers`` runs at a time (default 2 processes, torch and BLAS single-threaded, so a
   run is the same whatever the pool),
   each with a periodic deterministic evaluation on ``--eval-units`` validation units
   (the learning curves) into ``--runs-dir/<algo>/seed<k>``; a run folder that already
   holds ``config.yml`` is kept (the script resumes);
2. runs the protocol (``agents.evaluation.protocol.run_protocol``): the baselines tuned on
   ``--train-units`` training units, every policy on ``--units`` held-out units (default
   100) on the surrogate, into ``--out``;
3. with ``--full-units N`` (default 20; 0 skips it): the best agent's seeds (highest IQM
   energy above) and ``best_constant`` on the first N held-out units at full fidelity,
   and on the surrogate with the same time limit ``--full-max-steps`` (default 100 steps,
   2500 h: the full simulator runs about 15 steps/s on this host, so whole 1000-step
   episodes of 6 policies on 20 units do not fit the budget), and the share of the
   surrogate IQM improvement over the best constant kept at full fidelity
   (``full/retention.json``, ``full/units.csv``);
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

#: One thread per process for torch / BLAS / numba: the runs are independent and run
#: ``--workers`` at a time, and a run gives bit-identical results whatever the pool size.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

DEFAULT_ALGOS = "ppo,ppo_framestack,sac,ppo_residual"
DEFAULT_TIMESTEPS = (
    "ppo=160000,ppo_framestack=160000,sac=40000,ppo_residual=160000,sac_residual=40000,"
    "recurrentppo=16000,ppo_commit=100000,ppo_commit_grid=100000"
)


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
    from agents.train import ALGOS, VARIANTS
    from simulator._cli_common import _Parser, _range

    p = _Parser(prog="rl_results", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="results folder")
    p.add_argument("--runs-dir", default="runs/rl", help="training run folders (default runs/rl)")
    names = ",".join(ALGOS + tuple(VARIANTS))
    p.add_argument("--algos", default=DEFAULT_ALGOS, help=f"subset of {names}")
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
    p.add_argument(
        "--workers",
        type=_range("--workers", 1, 64, integer=True),
        default=2,
        help="training runs at a time (processes, torch single-threaded; default 2)",
    )
    p.add_argument(
        "--full-max-steps",
        type=_range("--full-max-steps", 1, 10**6, integer=True),
        default=100,
        help="time limit of the full-fidelity check (and of its paired surrogate runs) "
        "[steps] (default 100, 2500 h: the full simulator runs ~15 steps/s here)",
    )
    p.add_argument("--no-progress", action="store_true")
    return p


def _single_thread():
    import torch

    torch.set_num_threads(1)


def _train_one(job):
    """One training run (in a worker process): ``(key, seconds)``."""
    _single_thread()
    from agents.train import train

    t = time.time()
    train(**job["kwargs"])
    return job["key"], round(time.time() - t, 1)


def _train_all(jobs, workers, progress):
    """Run ``jobs`` (those without a finished run folder), ``workers`` at a time."""
    out = {}
    if not jobs:
        return out
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="training runs", unit="run", dynamic_ncols=True)
    try:
        if workers == 1:
            for job in jobs:
                k, dt = _train_one(job)
                out[k] = dt
                print(f"trained {k} in {dt:.0f} s", flush=True)
                if bar is not None:
                    bar.update(1)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_single_thread) as ex:
                futs = [ex.submit(_train_one, job) for job in jobs]
                for f in as_completed(futs):
                    k, dt = f.result()
                    out[k] = dt
                    print(f"trained {k} in {dt:.0f} s", flush=True)
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return out


#: Relative cost of one training step of each agent on two cores (measured on the default
#: v1 surrogate, README of the results): orders the pool's jobs, longest first.
#: A ``ppo_commit`` / ``ppo_commit_grid`` step is one decision, a whole life (about 700
#: env steps, batched).
STEP_COST = {
    "ppo": 1.0, "ppo_framestack": 1.1, "a2c": 1.0, "sac": 4.0, "recurrentppo": 6.0,
    "ppo_commit": 100.0, "ppo_commit_grid": 100.0, "ppo_commit_grid_noise": 100.0,
    "ppo_commit_grid_risk": 100.0, "ppo_commit_binned": 100.0,
}  # fmt: skip


def _cost(job):
    return job["n"] * STEP_COST.get(job["kwargs"]["algo"], 1.0)


def _best_agent(summary):
    """The agent with the highest IQM energy (held-out, surrogate), or None."""
    agents = {k: v for k, v in summary.items() if "improvement_vs_best_constant_ci95" in v}
    if not agents:
        return None
    return max(agents, key=lambda k: agents[k]["iqm_energy_kwh"])


def _full_job(job):
    """Per-unit KPIs of one policy on the first held-out units (in a worker process)."""
    _single_thread()
    from agents.evaluation.baselines import ConstantSetpoint
    from agents.evaluation.protocol import held_out_seeds
    from agents.evaluation.runner import UnitRunner
    from agents.train import load_agent

    t = time.time()
    runner = UnitRunner(job["env_id"], job["env_kwargs"])
    try:
        if job.get("rule") is not None:
            from agents.evaluation.baselines import AEBinnedSetpoint

            pol = AEBinnedSetpoint.from_record(job["rule"])
        elif job["run_dir"] is None:
            pol = ConstantSetpoint(*job["setpoint"], name="best_constant")
        else:
            agent, _, _ = load_agent(job["run_dir"], env=runner.single_env())
            pol = agent.batched(name=job["policy"])
        df, _ = runner.run(held_out_seeds(job["n_units"]), pol)
    finally:
        runner.close()
    df.insert(0, "fidelity", job["env_kwargs"]["fidelity"])
    df.insert(0, "run_seed", job["run_seed"])
    df.insert(0, "policy", job["policy"])
    return df, round(time.time() - t, 1)


def _full_fidelity(args, out, best, runs, setpoint, progress, rule=None):
    """The best agent's seeds and best_constant (and the tuned AE rule ``rule``, a record
    of ``baselines.json``, when given) on the first ``--full-units`` held-out units, at
    full fidelity and on the surrogate with the same horizon (``--full-max-steps``),
    ``--workers`` policies at a time; the IQM improvement over best_constant at each
    fidelity (stratified bootstrap CI) and the share kept."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    import pandas as pd

    from agents.evaluation.protocol import check_out_dir
    from agents.train import _read_config
    from simulator.io import write_dataframe_csv, write_json

    full = check_out_dir(out / "full")
    agent_runs = [d for d in runs if d.parent.name == best]
    base_kw = dict(_read_config(agent_runs[0]).get("env_kwargs") or {})
    base_kw.update(args.env_kwargs or {})
    # the episodes' own limit (the run's env kwargs, else the registration's)
    own_limit = base_kw.get("max_episode_steps")
    base_kw["max_episode_steps"] = args.full_max_steps
    jobs = []
    for fid in ("full", "surrogate"):
        kw = {**base_kw, "fidelity": fid}
        common = {"env_id": args.env_id, "env_kwargs": kw, "n_units": args.full_units}
        jobs.append({**common, "policy": "best_constant", "run_seed": 0, "run_dir": None,
                     "setpoint": setpoint})  # fmt: skip
        for d in agent_runs:
            seed = int(_read_config(d)["seed"])
            jobs.append({**common, "policy": best, "run_seed": seed, "run_dir": str(d)})
        if rule is not None:
            jobs.append({**common, "policy": "ae_binned", "run_seed": 0, "run_dir": None,
                         "rule": rule})  # fmt: skip
    frames, secs = [], {}
    ctx = mp.get_context("spawn")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="full fidelity", unit="policy", dynamic_ncols=True)
    with ProcessPoolExecutor(args.workers, mp_context=ctx, initializer=_single_thread) as ex:
        for job, (df, dt) in zip(jobs, ex.map(_full_job, jobs), strict=True):
            frames.append(df)
            secs[f"{job['env_kwargs']['fidelity']}/{job['policy']}/seed{job['run_seed']}"] = dt
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    units = pd.concat(frames, ignore_index=True)
    write_dataframe_csv(full / "units.csv", units)
    import gymnasium as gym

    limit = own_limit or gym.registry[args.env_id].max_episode_steps
    res = {"policy": best, "n_units": args.full_units,
           "max_episode_steps": args.full_max_steps, "seconds": secs,
           "whole_lives": bool(limit is not None and args.full_max_steps >= limit)}  # fmt: skip
    res.update(
        retention_from_units(units, best, args.env_id, base_kw, args.full_units, args.n_boot,
                             rule=rule is not None)
    )  # fmt: skip
    write_json(full / "retention.json", res)
    return res


def retention_from_units(units, best, env_id, env_kwargs, n_units, n_boot, rule=False) -> dict:
    """The full-fidelity check from its per-unit table (``full/units.csv``): per fidelity
    the IQM energy gain of ``best`` (and, with ``rule``, of ``ae_binned``) over
    best_constant with its stratified bootstrap CI (units paired), the share kept, and
    that share's CI (:func:`agents.evaluation.stats.retention_ci`, one resample for both
    fidelities; its own generator, so the gains' intervals are those of a run without it)."""
    import numpy as np

    from agents.evaluation.protocol import held_out_seeds, unit_groups
    from agents.evaluation.stats import iqm, iqm_difference_ci, retention_ci

    held = held_out_seeds(n_units)
    groups = unit_groups(env_id, env_kwargs, held)
    rng = np.random.default_rng([0, 15, 1])
    res = {"held_out_seeds": [held[0], held[-1]]}

    def scores(u, name):
        if name == "best_constant":
            b = u[u.policy == name].set_index("unit_seed")["energy_kwh"]
            return b.reindex(held).to_numpy()[None, :]
        a = u[u.policy == name].pivot(index="run_seed", columns="unit_seed", values="energy_kwh")
        return a.reindex(columns=held).to_numpy()

    def compare(u, name):
        a, b = scores(u, name), scores(u, "best_constant")
        d, (lo, hi) = iqm_difference_ci(a, b, groups, rng=rng, n_boot=n_boot)
        return {
            "iqm_energy_kwh": iqm(a),
            "best_constant_iqm_energy_kwh": iqm(b),
            "improvement_kwh": d,
            "improvement_ci95": [lo, hi],
            "failure_rate": float(u[u.policy == name]["failed"].mean()),
            "best_constant_failure_rate": float(u[u.policy == "best_constant"]["failed"].mean()),
        }

    def kept_ci(name, seed):
        f, s = (units[units.fidelity == k] for k in ("full", "surrogate"))
        _, (lo, hi) = retention_ci(
            scores(f, name), scores(f, "best_constant"), scores(s, name),
            scores(s, "best_constant"), groups, rng=np.random.default_rng(seed), n_boot=n_boot,
        )  # fmt: skip
        return [lo if np.isfinite(lo) else None, hi if np.isfinite(hi) else None]

    for fid in ("surrogate", "full"):
        res[fid] = compare(units[units.fidelity == fid], best)
    if rule:
        res["ae_binned"] = {f: compare(units[units.fidelity == f], "ae_binned")
                            for f in ("surrogate", "full")}  # fmt: skip
        rs, rf = (res["ae_binned"][f]["improvement_kwh"] for f in ("surrogate", "full"))
        res["ae_binned"]["retained"] = (rf / rs) if rs > 0 else None
        res["ae_binned"]["retained_ci95"] = kept_ci("ae_binned", [0, 15, 4])
    gs, gf = res["surrogate"]["improvement_kwh"], res["full"]["improvement_kwh"]
    res["retained"] = (gf / gs) if gs > 0 else None
    res["retained_ci95"] = kept_ci(best, [0, 15, 3])
    # the check needs a gain to keep: the surrogate gain's CI above zero on these units
    res["surrogate_gain_resolved"] = bool(res["surrogate"]["improvement_ci95"][0] > 0)
    res["meets_80_percent"] = bool(res["surrogate_gain_resolved"] and gf / gs >= 0.8)
    return res


def _kept(r) -> str:
    """``r``'s share kept and, where computed, its 95 % CI (an open end: replicates
    without a surrogate gain)."""
    if r["retained"] is None:
        return "n/a"
    ci = r.get("retained_ci95")
    if not ci:
        return f"{r['retained']:.1%}"
    lo, hi = ("-inf" if v is None else f"{v:.1%}" for v in ci)
    return f"{r['retained']:.1%} (95 % CI [{lo}, {hi}])"


def _retention_verdict(r, whole=None):
    """The full-fidelity check's line; ``whole``: the agent's summary entry (whole
    episodes on the surrogate), for what an unresolved short-horizon gain means."""
    kept = _kept(r)
    g = r["full"]["improvement_kwh"]
    lo, hi = (whole or {}).get("improvement_vs_best_constant_ci95", (None, None))
    if r.get("whole_lives"):
        over = (
            f" (these are whole lives: {r['n_units']} units are too few to resolve the gain "
            "that the 100 units above do)"
        )
    elif hi is not None and hi < 0:
        over = " (and over whole episodes the agent loses to the best constant, above)"
    elif lo is not None and lo > 0:
        over = (
            " (over whole episodes its gain is resolved, above: the horizon is too short "
            "to show it)"
        )
    else:
        over = ""
    return [
        f"* Full fidelity ({r['n_units']} held-out units, {r['max_episode_steps']}-step "
        f"horizon): `{r['policy']}` gains {g:+.0f} kWh IQM over the best constant against "
        f"{r['surrogate']['improvement_kwh']:+.0f} on the surrogate, kept {kept}: "
        + (
            "**meets** the 80 % check."
            if r["meets_80_percent"]
            else "**not met**"
            + (
                ": the surrogate gain's 95 % CI includes zero on these units and horizon, so "
                f"there is no resolved gain to keep{over}."
                if not r["surrogate_gain_resolved"]
                else "."
            )
        )
    ] + _rule_retention_line(r)


def _rule_retention_line(r):
    """The AE rule's full-fidelity line, where the check ran it."""
    a = r.get("ae_binned")
    if not a:
        return []
    kept = _kept(a)
    lo, hi = a["full"]["improvement_ci95"]
    return [
        f"* The AE rule on the same units and horizon: {a['full']['improvement_kwh']:+.0f} kWh "
        f"IQM at full fidelity (95 % CI [{lo:+.0f}, {hi:+.0f}]) against "
        f"{a['surrogate']['improvement_kwh']:+.0f} on the surrogate, kept {kept}; failure rate "
        f"{a['full']['failure_rate']:.2f} at full fidelity, {a['surrogate']['failure_rate']:.2f} "
        "on the surrogate."
    ]


def _throughput(algos, args, train_s, runs_dir):
    """Rows of the budget table: steps asked and trained (on-policy algorithms round up
    to whole rollouts), the mean training time of the runs timed and their steps/s."""
    import yaml

    rows = []
    for a in algos:
        trained = []
        for d in sorted((runs_dir / a).glob("seed*")):
            if (d / "config.yml").is_file():
                trained.append(yaml.safe_load((d / "config.yml").read_text())["trained_timesteps"])
        n = trained[0] if trained else args.timesteps[a]
        t = [v for k, v in train_s.items() if k.startswith(f"{a}/")]
        if not t:
            rows.append(f"| {a} | {args.timesteps[a]} | {n} | {len(trained)} | - | - |")
            continue
        m = sum(t) / len(t)
        rows.append(f"| {a} | {args.timesteps[a]} | {n} | {len(trained)} | {m:.0f} | {n / m:.0f} |")
    return rows


def _first_obs_mode(runs):
    """The observation mode of the first run's env (None without runs)."""
    from agents.train import _read_config

    for d in runs:
        return (_read_config(d).get("env_kwargs") or {}).get("obs_mode")
    return None


def agent_seeds(r):
    return [k for k in r["seconds"] if k.startswith(f"full/{r['policy']}/")]


def _residual_base_lines(algos, out):
    """The residual agents' base set-point (their hyperparameter file) against the best
    constant this run tuned on the training units: they must be the same point."""
    from agents.policies import RESIDUAL_BASE
    from agents.train import VARIANTS, load_hyperparams

    bc = json.loads((out / "baselines.json").read_text()).get("best_constant")
    lines = []
    for a in algos:
        if a not in VARIANTS:
            continue
        for w in load_hyperparams(a).get("env_wrapper") or []:
            if isinstance(w, dict) and "agents.policies.ResidualSetpointActions" in w:
                kw = w["agents.policies.ResidualSetpointActions"] or {}
                base = (
                    float(kw.get("speed_rpm", RESIDUAL_BASE[0])),
                    float(kw.get("load_nm", RESIDUAL_BASE[1])),
                )
                same = bc is not None and base == (bc["speed_rpm"], bc["load_nm"])
                lines.append(
                    f"* `{a}` residual base {base[0]:g} rpm / {base[1]:g} N m: "
                    + ("the best constant tuned here." if same else
                       "**not the best constant tuned here**: update its hyperparameter file.")
                )
    return lines


def _rule_lines(out, summary, best, n_boot):
    """With the AE rule in the table: its share of the gap, and the best agent minus the
    rule (IQM energy, units paired, stratified bootstrap 95 % CI over the agent's seeds;
    ``vs_ae_binned.json``)."""
    if "ae_binned" not in summary or best is None:
        return []
    import numpy as np
    import pandas as pd

    from agents.evaluation.stats import iqm_difference_ci
    from simulator.io import write_json

    u = pd.read_csv(out / "units.csv")

    def scores(name):
        sub = u[u.policy == name]
        return sub.pivot(index="run_seed", columns="unit_seed", values="energy_kwh")

    a, r = scores(best), scores("ae_binned")
    g = u[(u.policy == "ae_binned")].sort_values("unit_seed")["group"].to_numpy()
    diff, (lo, hi) = iqm_difference_ci(
        a[r.columns].to_numpy(), r.to_numpy(), g, rng=np.random.default_rng([0, 15, 2]),
        n_boot=n_boot,
    )  # fmt: skip
    bc, orc, rule = summary.get("best_constant"), summary.get("oracle"), summary["ae_binned"]
    gap = orc["iqm_energy_kwh"] - bc["iqm_energy_kwh"] if bc and orc else float("nan")
    share = (rule["iqm_energy_kwh"] - bc["iqm_energy_kwh"]) / gap if bc else float("nan")
    write_json(
        out / "vs_ae_binned.json",
        {"agent": best, "iqm_energy_difference_kwh": diff, "ci95": [lo, hi],
         "ae_binned_gap_share": share, "n_boot": n_boot, "bootstrap_seed": [0, 15, 2]},
    )  # fmt: skip
    return [
        f"* The AE rule (`ae_binned`, tuned on the training units, no learning): IQM energy "
        f"{rule['iqm_energy_kwh']:.0f} kWh, {share:.0%} of the gap.",
        f"* `{best}` minus the AE rule: {diff:+.0f} kWh IQM, 95 % CI [{lo:+.0f}, {hi:+.0f}] "
        + ("(**above** the rule)." if lo > 0 else "(**below** the rule)." if hi < 0
           else "(not distinguishable from the rule)."),
    ]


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
    from agents.train import ALGOS, CONFIG_FILE, EVAL_SEED_START, VARIANTS
    from simulator.io import atomic_write_text, write_json

    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    allowed = ALGOS + tuple(VARIANTS)
    bad = [a for a in algos if a not in allowed]
    if bad:
        print(
            f"rl_results: error: --algos: {bad} not allowed; choose from {allowed}",
            file=sys.stderr,
        )
        return 2
    missing = [a for a in algos if a not in args.timesteps]
    if missing:
        print(f"rl_results: error: --timesteps has no budget for {missing}", file=sys.stderr)
        return 2
    out = check_out_dir(args.out)
    runs_dir = check_out_dir(args.runs_dir)
    _single_thread()
    t0 = time.time()
    progress = not args.no_progress
    runs, jobs = [], []
    for algo in algos:
        n = args.timesteps[algo]
        eval_freq = args.eval_freq or max(n // 10, 1)
        for seed in range(args.seeds):
            d = runs_dir / algo / f"seed{seed}"
            runs.append(d)
            if (d / CONFIG_FILE).is_file():
                continue
            kwargs = dict(
                algo=algo,
                env_id=args.env_id,
                n_timesteps=n,
                seed=seed,
                out_dir=str(d),
                env_kwargs_override=args.env_kwargs or None,
                progress=False,
                eval_freq=eval_freq,
                eval_units=args.eval_units,
            )
            jobs.append({"key": f"{algo}/seed{seed}", "kwargs": kwargs, "n": n})
    if jobs:
        # the surrogate table, built (or loaded) once here: workers must not race to build it
        import gymnasium as gym

        import envs  # noqa: F401
        from agents.train import load_hyperparams

        kw = {**(load_hyperparams(jobs[0]["kwargs"]["algo"], args.env_id).get("env_kwargs") or {})}
        kw.update(args.env_kwargs or {})
        kw["fidelity"] = "surrogate"
        env = gym.make(args.env_id, **kw)
        _ = env.unwrapped.table
        env.close()
    # the longest runs first, so that the pool ends together
    jobs.sort(key=lambda j: -_cost(j))
    print(f"training {len(jobs)} run(s) of {len(runs)}, {args.workers} at a time", flush=True)
    train_s = _train_all(jobs, args.workers, progress)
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
    from agents.evaluation.baselines import BASELINES

    # on features+ae the AE rule is the baseline that reads the same channel
    ae = (args.env_kwargs.get("obs_mode") or _first_obs_mode(runs)) == "features+ae"
    baselines = BASELINES + (("ae_binned",) if ae else ())
    summary = run_protocol(
        runs, baselines, n_units=args.units, out_dir=out, fidelity="surrogate", **common
    )
    t_sur = time.time() - t0 - t_train
    retention = None
    best = _best_agent(summary)
    if args.full_units and best is not None:
        tuned = json.loads((out / "baselines.json").read_text())
        bc = tuned["best_constant"]
        retention = _full_fidelity(
            args, out, best, runs, (bc["speed_rpm"], bc["load_nm"]), progress,
            rule=tuned.get("ae_binned"),
        )  # fmt: skip
    wall = time.time() - t0
    t_full = wall - t_train - t_sur
    base_lines = _residual_base_lines(algos, out)
    import shutil

    lc = out / "learning_curves"
    lc.mkdir(exist_ok=True)
    for d in runs:
        src = d / "evaluations.csv"
        if src.is_file():
            shutil.copyfile(src, lc / f"{d.parent.name}_{d.name}.csv")
    old = {}
    if (out / "timings.json").is_file():
        old = json.loads((out / "timings.json").read_text()).get("train_s", {})
    train_s = {**old, **train_s}
    write_json(
        out / "timings.json",
        {
            "train_s": train_s,
            "train_wall_s": round(t_train, 1),
            "surrogate_evaluation_s": round(t_sur, 1),
            "full_evaluation_s": round(t_full, 1),
            "wall_s": round(wall, 1),
            "workers": args.workers,
            "note": "train_s of runs trained in an earlier invocation are kept from it",
        },
    )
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
        *_rule_lines(out, summary, best, args.n_boot),
        *(_retention_verdict(retention, summary.get(best)) if retention is not None else []),
        *base_lines,
        *(
            []
            if best is not None
            and summary[best]["improvement_vs_best_constant_ci95"][0] > 0
            else [
                "* Why the agents cannot beat the best constant from vibration (what decides "
                "the oracle's set-point, what the features reveal, an agent that sees the true "
                "state): `information.md` (`python experiments/rl_information.py`)."
            ]
        ),
        "",
        "Learning curves (deterministic validation energy against timesteps, each seed and "
        "the mean, baselines' IQM as lines; runs without periodic validation: the rolling "
        "mean of their training episodes' energy): `figures/learning_curves.png`; the runs' "
        "`evaluations.csv`, where they have one, are in `learning_curves/`.",
        "",
        "## Budget per run and throughput",
        "",
        "| agent | steps per run (asked) | steps trained | runs | mean training time per run "
        "[s] | steps/s per run |",
        "|---|---|---|---|---|---|",
        *_throughput(algos, args, train_s, runs_dir),
        "",
        f"Runs trained {args.workers} at a time on the 2 cores (each single-threaded); the "
        "times include each run's periodic validation."
        + (
            " A probe-then-commit step (`ppo_commit`, `ppo_commit_grid`) is one decision, a "
            "unit's whole life (its units run 256 at a time in the vector env: `agents.commit`)."
            if any(a.startswith("ppo_commit") for a in algos)
            else ""
        ),
        "",
        "## KPI table (surrogate)",
        "",
        (out / "kpi.md").read_text(),
    ]
    if retention is not None:
        r = retention
        sf, ff = r["surrogate"], r["full"]
        kept = (
            "n/a (no surrogate gain to keep)" if r["retained"] is None else f"{r['retained']:.1%}"
        )
        lines += [
            "## Full fidelity (the 80 % retention check)",
            "",
            f"`{r['policy']}` (its {len(agent_seeds(r))} training seeds) and `best_constant` "
            f"on the first {r['n_units']} held-out units (seeds {r['held_out_seeds'][0]}-"
            f"{r['held_out_seeds'][1]}), each run for at most {r['max_episode_steps']} steps "
            f"({r['max_episode_steps'] * 25} h) at full fidelity and, for the pairing, on the "
            "surrogate with the same horizon (`full/units.csv`, `full/retention.json`):",
            "",
            "| fidelity | agent IQM energy [kWh] | best constant IQM energy [kWh] | "
            "IQM gain [kWh] (95 % CI) | agent failure rate | best constant failure rate |",
            "|---|---|---|---|---|---|",
            *[
                f"| {name} | {x['iqm_energy_kwh']:.0f} | {x['best_constant_iqm_energy_kwh']:.0f} | "
                f"{x['improvement_kwh']:+.0f} [{x['improvement_ci95'][0]:+.0f}, "
                f"{x['improvement_ci95'][1]:+.0f}] | {x['failure_rate']:.2f} | "
                f"{x['best_constant_failure_rate']:.2f} |"
                for name, x in (("surrogate", sf), ("full", ff))
            ],
            "",
            f"Share of the surrogate gain kept at full fidelity: {kept}.",
            "",
            *_retention_verdict(r, summary.get(best)),
            "",
        ]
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
