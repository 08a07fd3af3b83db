"""Issue 15: what the probe-then-commit agent learned, against the AE rule and the oracle.

For each held-out unit of a protocol run (``--results``, written by
``experiments/rl_results.py`` with ``ppo_commit`` runs, or ``ppo_commit_grid`` with
``--algo ppo_commit_grid``), the unit's mean probe reading
(the acoustic-emission column of the probe observation the agent sees, dB) and the
set-point each training seed's agent commits it to, beside the tuned AE rule's bins
(``baselines.json``) and the oracle's per-unit best constant. The map is what the agent
learned; the rule's staircase and the oracle's points are what it is judged against.

Writes ``--results/commit_map.json`` (per unit: seed, probe level, each seed's speed and
load, the rule's and the oracle's set-points) and ``--results/figures/commit_map.png``
(commanded power, speed x load, against the probe level). The command::

    python experiments/rl_commit_map.py --results experiments/results/rl-commit \
        --runs-dir /tmp/rl-commit
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rl_information import machine  # noqa: E402

from simulator.io import write_json  # noqa: E402


def build_parser():
    from simulator._cli_common import _Parser, _range

    p = _Parser(prog="rl_commit_map", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="a protocol results folder with --algo")
    p.add_argument("--runs-dir", required=True, help="training runs (RUNS/<algo>/seed*)")
    p.add_argument("--algo", default="ppo_commit")
    p.add_argument(
        "--full-units", type=_range("--full-units", 0, 10**4, integer=True), default=0,
        help="also probe the first N held-out units at full fidelity (the probe only: the "
        "readings and the set-points each seed commits them to there; default 0)",
    )  # fmt: skip
    return p


def _setpoints(env, actions):
    ph = env.unwrapped.physics
    return np.array([ph.action_to_setpoint(a) for a in actions], dtype=np.float64)


def probe_runner(env_id, env_kwargs, fidelity: str, truncate: bool):
    """A :class:`agents.evaluation.runner.UnitRunner` at ``fidelity``; with ``truncate``
    each episode is cut one step after the probe (the readings and the commit only)."""
    from agents.evaluation.runner import UnitRunner

    kw = {**env_kwargs, "fidelity": fidelity}
    if truncate:
        from agents.policies import PROBE_STEPS

        kw["max_episode_steps"] = PROBE_STEPS + 1
    return UnitRunner(env_id, kw)


def probe_batches(runner, seeds) -> list:
    """``seeds`` as the batches to run so that a probing policy's per-unit state can be
    read after each: one batch on the vector env; one unit each on the single env (full
    fidelity), which starts the policy per unit."""
    return [list(seeds)] if runner.vectorized else [[s] for s in seeds]


def commit_map(
    results: Path, runs_dir: Path, algo: str = "ppo_commit", n_units=None, fidelity="surrogate"
) -> dict:
    """Per held-out unit (the first ``n_units``; default all of the protocol's): probe
    level and each run's committed set-point, at ``fidelity`` (``"full"`` runs the probe
    only: the episode is cut one step after the commit)."""
    from agents.evaluation.baselines import ae_bin
    from agents.train import _read_config, load_agent

    proto = json.loads((results / "protocol.json").read_text())
    tuned = json.loads((results / "baselines.json").read_text())
    lo, hi = proto["held_out_seeds"]
    seeds = list(range(int(lo), int(hi) + 1))[: n_units or None]
    runs = sorted((runs_dir / algo).glob("seed*"), key=lambda d: int(_read_config(d)["seed"]))
    if not runs:
        raise ValueError(f"no runs under {runs_dir / algo}")
    runner = probe_runner(proto["env_id"], proto["env_kwargs"], fidelity, fidelity != "surrogate")
    level, per_seed = None, {}
    try:
        env = runner.single_env()
        for d in runs:
            agent, _, cfg = load_agent(d, env=env)
            pol = agent.batched(name=algo)
            means, held = [], []
            for b in probe_batches(runner, seeds):
                runner.run(b, pol)
                means.append(pol.probe.mean[:, -1])
                held.append(pol.probe.held)
            lv = np.concatenate(means)
            if level is None:
                level = lv
            elif not np.array_equal(level, lv, equal_nan=True):
                raise RuntimeError("probe readings differ between runs: the env is not seeded")
            per_seed[int(cfg["seed"])] = _setpoints(env, np.concatenate(held))
    finally:
        runner.close()
    rule = tuned.get("ae_binned")
    orc = tuned["oracle"]["setpoints"]
    units = []
    for k, s in enumerate(seeds):
        row = {"unit_seed": s, "probe_level_db": float(level[k])}
        for rs, sp in per_seed.items():
            row[f"seed{rs}"] = [float(sp[k, 0]), float(sp[k, 1])]
        if rule is not None:
            b = int(ae_bin(rule["edges_db"], level[k]))
            row["ae_binned"] = [float(v) for v in rule["bin_setpoints"][b]]
        row["oracle"] = [float(v) for v in orc[str(s)]]
        units.append(row)
    return {"algo": algo, "runs": [str(d) for d in runs], "units": units, "rule": rule}


def _compare_full(rec, res, runs_dir, args) -> dict:
    """The first ``--full-units`` units probed at full fidelity against the surrogate:
    per unit the two probe readings and, per seed, the two committed set-points."""
    full = commit_map(res, runs_dir, args.algo, args.full_units, "full")
    seeds = [k for k in full["units"][0] if k.startswith("seed")]
    rows, d_level, d_power = [], [], []
    for s, f in zip(rec["units"], full["units"], strict=False):
        row = {"unit_seed": f["unit_seed"], "probe_level_db": {"surrogate": s["probe_level_db"],
               "full": f["probe_level_db"]}}  # fmt: skip
        d_level.append(f["probe_level_db"] - s["probe_level_db"])
        for k in seeds:
            row[k] = {"surrogate": s[k], "full": f[k]}
            d_power.append(f[k][0] * f[k][1] / (s[k][0] * s[k][1]) - 1.0)
        rows.append(row)
    d_level, d_power = np.asarray(d_level), np.asarray(d_power)
    changes = None
    if rec.get("rule") is not None:
        from agents.evaluation.baselines import ae_bin

        e = np.asarray(rec["rule"]["edges_db"])
        lv = {f: np.array([r["probe_level_db"][f] for r in rows]) for f in ("surrogate", "full")}
        changes = int(np.sum(ae_bin(e, lv["surrogate"]) != ae_bin(e, lv["full"])))
    return {
        "n_units": len(rows),
        "probe_level_difference_db": {
            "mean": float(d_level.mean()), "abs_max": float(np.abs(d_level).max()),
            "p05": float(np.quantile(d_level, 0.05)), "p95": float(np.quantile(d_level, 0.95)),
        },
        "committed_power_ratio_minus_1": {
            "mean": float(d_power.mean()), "abs_max": float(np.abs(d_power).max()),
        },
        "ae_binned_bin_changes": changes,
        "units": rows,
    }  # fmt: skip


def figure(rec, path: Path) -> None:
    from simulator.plotting import _plt, save_figure

    plt = _plt()
    u = rec["units"]
    lv = np.array([r["probe_level_db"] for r in u])
    order = np.argsort(lv)
    fig, ax = plt.subplots(figsize=(8, 4.8))
    seeds = [k for k in u[0] if k.startswith("seed")]
    for k in seeds:
        p = np.array([r[k][0] * r[k][1] for r in u]) / 1e3
        ax.plot(lv[order], p[order], ".-", lw=0.8, ms=3, alpha=0.7, label=f"{rec['algo']} {k}")
    if "ae_binned" in u[0]:
        p = np.array([r["ae_binned"][0] * r["ae_binned"][1] for r in u]) / 1e3
        ax.step(lv[order], p[order], where="post", color="k", lw=2, label="AE rule (tuned)")
    p = np.array([r["oracle"][0] * r["oracle"][1] for r in u]) / 1e3
    ax.scatter(lv, p, s=18, facecolors="none", edgecolors="tab:red", label="oracle (per unit)")
    ax.set_xlabel("mean probe AE reading [dB] (4 steps at the best constant)")
    ax.set_ylabel("committed speed x load [10$^3$ rpm N m]")
    ax.set_title("What each unit is committed to, by its probe reading (held-out units)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    t0 = time.time()
    res = Path(args.results)
    rec = commit_map(res, Path(args.runs_dir), args.algo)
    figure(rec, res / "figures" / "commit_map.png")
    if args.full_units:
        rec["full_fidelity"] = _compare_full(rec, res, Path(args.runs_dir), args)
    rec["wall_s"] = round(time.time() - t0, 1)
    rec["machine"] = machine()
    rec["command"] = "python experiments/rl_commit_map.py " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    write_json(res / "commit_map.json", rec)
    print(f"wrote {res / 'commit_map.json'} and figures/commit_map.png in {rec['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
