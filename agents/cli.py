"""``bigend``: the command-line front door.

Each package owns its subcommands, as ``add_<name>_parser(subparsers)`` functions that
set ``func`` to their ``cmd_<name>(args) -> int``: the simulator's (:mod:`simulator.cli`:
simulate, orbit, paper, vibration), the benchmark (:mod:`agents.bench`) and the agents'
own (:mod:`agents.rollout`, :mod:`agents.train`). :data:`SUBCOMMANDS` composes them; a
new subcommand is one more entry there. Shared argument validation (``_range``,
``CLIError``, the exit-2 parser) lives in :mod:`simulator._cli_common`.

Subcommands import their layer lazily, so ``bigend simulate`` never loads torch.
Bad arguments print one line naming the argument and its allowed range, and exit 2.
"""

from __future__ import annotations

import argparse
import sys

from agents.bench import add_benchmark_parser
from agents.datasets.cli import add_dataset_parser
from agents.evaluation.cli import add_evaluate_parser
from agents.prognostics.cli import add_evaluate_rul_parser, add_fit_rul_parser
from agents.rollout import add_rollout_parser
from agents.train import add_train_parser
from envs.cli import add_surrogate_parser
from simulator._cli_common import CLIError, _Parser, silence_broken_pipe
from simulator.cli import (
    add_orbit_parser,
    add_paper_parser,
    add_simulate_parser,
    add_vibration_parser,
)

__all__ = ["main", "build_parser", "SUBCOMMANDS"]

#: The ``add_<name>_parser`` of every subcommand, in the order ``bigend --help`` lists them.
SUBCOMMANDS = (
    add_simulate_parser,
    add_orbit_parser,
    add_benchmark_parser,
    add_paper_parser,
    add_vibration_parser,
    add_rollout_parser,
    add_train_parser,
    add_dataset_parser,
    add_fit_rul_parser,
    add_evaluate_rul_parser,
    add_evaluate_parser,
    add_surrogate_parser,
)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="bigend", description="Big-end bearing simulator, wear, vibration and RL envs"
    )
    sub = ap.add_subparsers(dest="cmd", metavar="SUBCOMMAND", parser_class=_Parser)
    for add in SUBCOMMANDS:
        add(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    a = ap.parse_args(argv)
    if a.cmd is None:
        names = ", ".join(ap._subparsers._group_actions[0].choices)
        print(
            f"bigend: error: give a subcommand, one of: {names} (bigend SUBCOMMAND --help)",
            file=sys.stderr,
        )
        return 2
    try:
        rc = int(a.func(a) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
        return rc
    except BrokenPipeError:
        # `bigend ... | head`: the reader left; no traceback
        return silence_broken_pipe()
    except CLIError as exc:
        print(f"bigend: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        # parameter dataclasses raise ValueError naming the parameter and its range
        print(f"bigend: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        # the simulator's SimulationError (imported lazily: the parser loads no physics)
        result = sys.modules.get("simulator.dynamics.result")
        if result is None or not isinstance(exc, result.SimulationError):
            raise
        print(f"bigend: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
