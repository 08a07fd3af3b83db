"""``bigend evaluate``: the held-out evaluation protocol from the command line.

The lead wires :func:`add_evaluate_parser` / :func:`cmd_evaluate` into ``bigend``::

    bigend evaluate --runs RUN... --baselines best_constant,threshold,oracle,random \\
        --units 100 --out DIR [--fidelity surrogate|full] [--env-id ID] [--env-kwargs JSON]
"""

from __future__ import annotations

import argparse
import json

__all__ = ["add_evaluate_parser", "cmd_evaluate"]


def _baselines(text):
    from .baselines import ALL_BASELINES

    names = [s.strip() for s in text.split(",") if s.strip()] if text else []
    bad = [n for n in names if n not in ALL_BASELINES]
    if bad:
        raise argparse.ArgumentTypeError(
            f"--baselines: {bad} not allowed; choose from {','.join(ALL_BASELINES)} (or 'none')"
        )
    return names


def _env_kwargs(text):
    try:
        v = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"--env-kwargs is not JSON: {exc.msg}") from None
    if not isinstance(v, dict):
        raise argparse.ArgumentTypeError(f"--env-kwargs must be a JSON object, got {text!r}")
    return v


def add_evaluate_parser(subparsers):
    """Add the ``evaluate`` subcommand to ``subparsers``."""
    from simulator._cli_common import _range

    from .baselines import BASELINES
    from .protocol import FIDELITIES, HELD_OUT_SEED_START, TRAIN_SEED_START
    from .runner import DEFAULT_ENV_ID

    p = subparsers.add_parser(
        "evaluate",
        help="evaluate trained agents and tuned baselines on fixed held-out units",
    )
    p.add_argument("--runs", nargs="*", default=[], help="run folders of `bigend train`")
    p.add_argument(
        "--baselines",
        type=lambda t: [] if t == "none" else _baselines(t),
        default=list(BASELINES),
        help=f"comma-separated subset of {','.join(BASELINES)} (and ae_binned with "
        "obs_mode features+ae), or 'none' (default: the four)",
    )
    p.add_argument(
        "--units",
        type=_range("--units", 1, 10**6, integer=True),
        default=100,
        help=f"held-out units, reset seeds from {HELD_OUT_SEED_START} (default 100)",
    )
    p.add_argument(
        "--train-units",
        type=_range("--train-units", 1, 10**6, integer=True),
        default=100,
        help=f"baseline-tuning units, reset seeds from {TRAIN_SEED_START} (default 100)",
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--fidelity", choices=FIDELITIES, default="surrogate")
    p.add_argument(
        "--env-id",
        default=None,
        help=f"env id (default: the runs', else {DEFAULT_ENV_ID})",
    )
    p.add_argument(
        "--env-kwargs",
        type=_env_kwargs,
        default=None,
        help='JSON object merged over the runs\' env_kwargs, e.g. \'{"surrogate_grid": "coarse"}\'',
    )
    p.add_argument(
        "--grid",
        type=_range("--grid", 1, 101, integer=True),
        default=5,
        help="points per axis of the constant set-point grid (default 5: 5 x 5)",
    )
    p.add_argument(
        "--n-boot",
        type=_range("--n-boot", 100, 10**6, integer=True),
        default=2000,
        help="bootstrap replicates (default 2000)",
    )
    p.add_argument("--seed", type=_range("--seed", 0, 2**31 - 1, integer=True), default=0)
    p.add_argument(
        "--trajectories",
        type=_range("--trajectories", 0, 100, integer=True),
        default=3,
        help="held-out units whose trajectories are plotted (default 3)",
    )
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=cmd_evaluate)
    return p


def cmd_evaluate(args) -> int:
    """``bigend evaluate``: :func:`agents.evaluation.protocol.run_protocol`; prints the
    KPI table (Markdown) and the files written."""
    import sys
    from pathlib import Path

    from agents.train import CONFIG_FILE

    from .baselines import SetpointGrid
    from .protocol import check_out_dir, run_protocol

    for r in args.runs:
        if not (Path(r) / CONFIG_FILE).is_file():
            print(
                f"bigend: error: --runs: {r!r} holds no {CONFIG_FILE} (not a run folder)",
                file=sys.stderr,
            )
            return 2
    if not args.runs and not args.baselines:
        print("bigend: error: --runs and --baselines are both empty", file=sys.stderr)
        return 2
    if args.trajectories > args.units:
        print(
            f"bigend: error: --trajectories={args.trajectories} exceeds --units={args.units}",
            file=sys.stderr,
        )
        return 2
    from simulator._cli_common import CLIError, prepare_outputs

    try:
        prepare_outputs(dirs={"--out": args.out})
        out = check_out_dir(args.out)
    except CLIError as exc:
        print(f"bigend: error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"bigend: error: --out: {exc}", file=sys.stderr)
        return 2
    run_protocol(
        args.runs,
        args.baselines,
        n_units=args.units,
        out_dir=out,
        fidelity=args.fidelity,
        env_id=args.env_id,
        env_kwargs=args.env_kwargs,
        n_train_units=args.train_units,
        grid=SetpointGrid(args.grid, args.grid),
        n_trajectories=args.trajectories,
        n_boot=args.n_boot,
        seed=args.seed,
        progress=not args.no_progress,
        figures=not args.no_figures,
    )
    print((out / "kpi.md").read_text(), end="")
    print(f"wrote {out}/kpi.csv, kpi.json, kpi.md, summary.json, units.csv, figures/")
    return 0
