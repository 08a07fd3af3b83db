"""Benchmark script: ``python experiments/benchmark.py --json out/bench.json [--quick]``.

Same as ``bigend benchmark``; the sections live in each package's ``bench`` module
(:mod:`simulator.bench`, :mod:`envs.bench`), composed by :mod:`agents.bench`.
"""

import sys

from agents.cli import main

if __name__ == "__main__":
    sys.exit(main(["benchmark", *sys.argv[1:]]))
