"""Dataset-generation throughput: ``python experiments/bench_datasets.py --json out/b.json``.

Units per second for N surrogate and M full-fidelity units with 1 and 2 workers and the
parallel efficiency (:func:`agents.datasets.bench.benchmark_datasets`). The issue's run:
``--surrogate 200 --full 20`` (defaults); ``--surrogate 1000`` checks "1000 surrogate
units in at most 60 s".
"""

import argparse
import json
import sys

from agents.datasets.bench import benchmark_datasets


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", required=True)
    ap.add_argument("--surrogate", type=int, default=200)
    ap.add_argument("--full", type=int, default=20)
    ap.add_argument("--env-id", default=None)
    ap.add_argument("--surrogate-grid", default="default")
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--full-max-steps", type=int, default=None)
    a = ap.parse_args(argv)
    r = benchmark_datasets(
        a.surrogate,
        a.full,
        env_id=a.env_id,
        surrogate_grid=a.surrogate_grid,
        max_episode_steps=a.max_steps,
        full_max_episode_steps=a.full_max_steps,
        json_path=a.json,
    )
    print(json.dumps({k: r[k]["efficiency"] for k in ("surrogate", "full") if k in r}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
