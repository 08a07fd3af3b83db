"""Issue 15: the full-fidelity check's share kept, with its CI, from a results folder.

Recomputes ``--results/full/retention.json`` from ``--results/full/units.csv`` (the
per-unit table that ``experiments/rl_results.py`` writes in the check) with
:func:`rl_results.retention_from_units`: the gains over the best constant at each
fidelity, the share of the surrogate gain kept at full fidelity, and that share's
stratified bootstrap 95 % CI (``retained_ci95``; the AE rule's too where it ran).
``rl_results.py`` computes the same in a fresh run; this brings a folder written before
the CI existed up to date without rerunning the 30-minute check. It refuses to write
unless the recomputed gains equal the stored ones (the same units, groups and bootstrap
draws). The command::

    python experiments/rl_retention.py --results experiments/results/rl-commit-grid
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rl_results import retention_from_units  # noqa: E402

from simulator.io import write_json  # noqa: E402


def build_parser():
    from simulator._cli_common import _Parser

    p = _Parser(prog="rl_retention", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="a protocol results folder with full/")
    return p


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return isinstance(b, dict) and all(_same(a[k], b.get(k)) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, float) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-9)
    return a == b


def main(argv=None) -> int:
    import pandas as pd

    args = build_parser().parse_args(argv)
    res = Path(args.results)
    proto = json.loads((res / "protocol.json").read_text())
    old = json.loads((res / "full" / "retention.json").read_text())
    units = pd.read_csv(res / "full" / "units.csv")
    new = retention_from_units(
        units, old["policy"], proto["env_id"], proto["env_kwargs"], int(old["n_units"]),
        int(proto["n_boot"]), rule="ae_binned" in old,
    )  # fmt: skip
    for k in ("surrogate", "full", "ae_binned", "retained", "held_out_seeds"):
        if k in old and not _same({x: v for x, v in old[k].items() if x != "retained_ci95"}
                                  if isinstance(old[k], dict) else old[k], new.get(k)):  # fmt: skip
            raise SystemExit(f"rl_retention: {k} recomputed differs from {res}/full/retention.json")
    write_json(res / "full" / "retention.json", {**old, **new})

    def pct(v):
        return "none (no surrogate gain)" if v is None else f"{v:.1%}"

    lo, hi = new["retained_ci95"]
    print(f"{old['policy']}: kept {pct(new['retained'])}, 95 % CI [{pct(lo)}, {pct(hi)}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
