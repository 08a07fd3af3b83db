"""Check numbers quoted in ``docs/physics.md`` against the current code's outputs.

Recomputes, from a fresh 27-condition study (``bigend paper``) and from the v1 result
files, the numbers the physics document quotes, and reports every quoted number that no
longer matches. Exit status 1 if any does::

    python experiments/check_docs.py                 # runs the paper study (about a minute)
    python experiments/check_docs.py --table3 out/paper/table3.csv

Checked now: the Table III pattern counts, the rows with h_min < 1 um and the smallest
h_min of the default preset; the worn-profile lives (``experiments/results/v1``); the
v1 wear coefficient. Add a check here whenever the document quotes a new number.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import pandas as pd

DOC = os.path.join("docs", "physics.md")


def _table3(path):
    if path:
        return pd.read_csv(path)
    out = tempfile.mkdtemp(prefix="bigend-paper-")
    subprocess.run([sys.executable, "-m", "agents.cli", "paper", "--out", out], check=True)
    return pd.read_csv(os.path.join(out, "table3.csv"))


def expected_strings(t3: pd.DataFrame, worn: dict | None) -> list[str]:
    """The strings the document must contain, computed from the outputs."""
    want = []
    for preset, g in t3.groupby("preset"):
        paper_nz = g.paper_wear_rate_mm3_s > 0
        eq28 = int(((g.wear_rate_paper_mm3_s > 0) == paper_nz).sum())
        mixed = int(((g.wear_rate_mixed_mm3_s > 0) == paper_nz).sum())
        if preset == "default":
            low = [int(n) for n in g.no[g.hmin_um < 1.0]]
            i = g.hmin_um.idxmin()
            wears = ", ".join(str(int(n)) for n in g.no[g.wear_rate_mixed_mm3_s > 0])
            want += [
                f"h_min < 1 um in {len(low)} rows ({', '.join(map(str, low))}; smallest "
                f"{g.hmin_um.min():.3f} um, row",
                f"the eq 28 rule matches {eq28} of 27 rows",
                f"({mixed} of 27 match)",
            ]
            want.append(f"The mixed law wears in rows {wears[:40]}")
            _ = i
        else:
            want += [f"Paper preset, eq 28 rule: {eq28} of 27 rows", f"paper preset: {mixed} of 27"]
    if worn:
        lives = ", ".join(f"{r['life_uniform_h']:,.0f} h" for r in worn["points"][:-1])
        want.append(lives)
    from envs.backend import EnvPhysics

    k = f"{EnvPhysics().wear_coefficient:.0e}".replace("e-0", "e-")
    want.append(f"Archard K = {k}")
    return want


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table3", help="table3.csv of a `bigend paper` run of the current code")
    ap.add_argument(
        "--worn", default=os.path.join("experiments", "results", "v1", "worn_profile.json")
    )
    a = ap.parse_args(argv)
    doc = open(DOC, encoding="utf-8").read()
    flat = " ".join(doc.split())
    worn = json.load(open(a.worn)) if os.path.exists(a.worn) else None
    bad = [s for s in expected_strings(_table3(a.table3), worn) if " ".join(s.split()) not in flat]
    for s in bad:
        print(f"{DOC}: no longer says: {s!r}")
    print(f"{'FAILED' if bad else 'ok'}: {len(bad)} quoted number(s) out of date")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
