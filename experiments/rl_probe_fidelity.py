"""Issue 15: the probe reading at full fidelity against the surrogate, on chosen units.

The probe-then-commit agents and the AE rule read a unit's mean acoustic-emission level
over a 4-step probe at the best constant (``agents.policies.ProbeThenCommit``). The
surrogate's reading of a unit differs from the full simulator's
(``experiments/rl_commit_map.py --full-units`` measures it on held-out units, where it
explains the commit agents' loss at full fidelity). This measures it on the *training*
(baseline-tuning) units by default, so that a training-time model of the difference (for
example noise on the reading) can be sized without looking at the held-out units.

Writes ``--results/probe_fidelity_<units>.json``: per unit the two readings [dB] and the
AE rule's bin at each, the difference's mean, standard deviation and 5 / 95 % quantiles,
and the number of units whose rule bin changes. The command::

    python experiments/rl_probe_fidelity.py --results experiments/results/rl-commit-grid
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

    p = _Parser(prog="rl_probe_fidelity", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="a features+ae protocol results folder")
    p.add_argument(
        "--units", choices=("tuning", "held_out"), default="tuning",
        help="the protocol's baseline-tuning units (default) or held-out units",
    )  # fmt: skip
    p.add_argument("--n-units", type=_range("--n-units", 1, 10**4, integer=True), default=40)
    return p


def probe_levels(env_id, env_kwargs, rule, seeds, fidelity) -> np.ndarray:
    """Each unit's mean probe reading [dB] at ``fidelity`` (the rule's probe; the episode
    is cut one step after it)."""
    from rl_commit_map import probe_batches, probe_runner

    runner = probe_runner(env_id, env_kwargs, fidelity, truncate=True)
    try:
        out = []
        for b in probe_batches(runner, seeds):
            runner.run(b, rule)
            out.append(rule.probe_level)
    finally:
        runner.close()
    return np.concatenate(out)


def main(argv=None) -> int:
    from agents.evaluation.baselines import AEBinnedSetpoint, ae_bin

    args = build_parser().parse_args(argv)
    t0 = time.time()
    res = Path(args.results)
    proto = json.loads((res / "protocol.json").read_text())
    r = json.loads((res / "baselines.json").read_text()).get("ae_binned")
    if r is None:
        raise SystemExit(f"rl_probe_fidelity: {res}/baselines.json has no ae_binned rule")
    key = "baseline_tuning_seeds" if args.units == "tuning" else "held_out_seeds"
    lo, hi = proto[key]
    seeds = list(range(int(lo), int(hi) + 1))[: args.n_units]
    rule = AEBinnedSetpoint.from_record(r)
    lv = {f: probe_levels(proto["env_id"], proto["env_kwargs"], rule, seeds, f)
          for f in ("surrogate", "full")}  # fmt: skip
    bins = {f: ae_bin(r["edges_db"], v) for f, v in lv.items()}
    d = lv["full"] - lv["surrogate"]
    rec = {
        "units": args.units,
        "unit_seeds": [seeds[0], seeds[-1]],
        "n_units": len(seeds),
        "difference_db": {
            "mean": float(d.mean()), "sd": float(d.std(ddof=1)) if d.size > 1 else None,
            "p05": float(np.quantile(d, 0.05)), "p95": float(np.quantile(d, 0.95)),
            "abs_max": float(np.abs(d).max()),
        },  # fmt: skip
        "ae_binned_bin_changes": int(np.sum(bins["surrogate"] != bins["full"])),
        "per_unit": [
            {"unit_seed": s, "surrogate_db": float(lv["surrogate"][k]),
             "full_db": float(lv["full"][k]), "bin_surrogate": int(bins["surrogate"][k]),
             "bin_full": int(bins["full"][k])}
            for k, s in enumerate(seeds)
        ],  # fmt: skip
        "wall_s": round(time.time() - t0, 1),
        "machine": machine(),
        "command": "python experiments/rl_probe_fidelity.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
    }
    path = res / f"probe_fidelity_{args.units}.json"
    write_json(path, rec)
    dd = rec["difference_db"]
    print(f"wrote {path}: full - surrogate {dd['mean']:+.2f} dB (sd {dd['sd']:.2f}, 5-95 % "
          f"{dd['p05']:+.2f} to {dd['p95']:+.2f}); rule bin changes {rec['ae_binned_bin_changes']}"
          f" of {len(seeds)}; {rec['wall_s']:.0f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
