"""Issue 15: what the probe-then-commit agent learned, against the AE rule and the oracle.

For each held-out unit of a protocol run (``--results``, written by
``experiments/rl_results.py`` with ``ppo_commit`` runs), the unit's mean probe reading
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
    from simulator._cli_common import _Parser

    p = _Parser(prog="rl_commit_map", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="a protocol results folder with ppo_commit")
    p.add_argument("--runs-dir", required=True, help="training runs (RUNS/ppo_commit/seed*)")
    p.add_argument("--algo", default="ppo_commit")
    return p


def _setpoints(env, actions):
    ph = env.unwrapped.physics
    return np.array([ph.action_to_setpoint(a) for a in actions], dtype=np.float64)


def commit_map(results: Path, runs_dir: Path, algo: str = "ppo_commit") -> dict:
    """Per held-out unit: probe level and each run's committed set-point."""
    from agents.evaluation.runner import UnitRunner
    from agents.train import _read_config, load_agent

    proto = json.loads((results / "protocol.json").read_text())
    tuned = json.loads((results / "baselines.json").read_text())
    lo, hi = proto["held_out_seeds"]
    seeds = list(range(int(lo), int(hi) + 1))
    runs = sorted((runs_dir / algo).glob("seed*"), key=lambda d: int(_read_config(d)["seed"]))
    if not runs:
        raise ValueError(f"no runs under {runs_dir / algo}")
    runner = UnitRunner(proto["env_id"], proto["env_kwargs"])
    level, per_seed = None, {}
    try:
        env = runner.single_env()
        for d in runs:
            agent, _, cfg = load_agent(d, env=env)
            pol = agent.batched(name=algo)
            runner.run(seeds, pol)
            lv = pol.probe.mean[:, -1]
            if level is None:
                level = lv
            elif not np.array_equal(level, lv, equal_nan=True):
                raise RuntimeError("probe readings differ between runs: the env is not seeded")
            per_seed[int(cfg["seed"])] = _setpoints(env, pol.probe.held)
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
            b = int(np.searchsorted(np.asarray(rule["edges_db"]), level[k], side="right"))
            row["ae_binned"] = [float(v) for v in rule["bin_setpoints"][b]]
        row["oracle"] = [float(v) for v in orc[str(s)]]
        units.append(row)
    return {"algo": algo, "runs": [str(d) for d in runs], "units": units, "rule": rule}


def figure(rec, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    t0 = time.time()
    res = Path(args.results)
    rec = commit_map(res, Path(args.runs_dir), args.algo)
    figure(rec, res / "figures" / "commit_map.png")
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
