"""``bigend dataset``: the argparse sub-parser and the command (wired by ``agents.cli``).

Errors in the arguments exit 2 with one line naming the argument and its allowed range;
a request that does not fit the ``--out`` folder (another request's dataset, a non-empty
folder that is no dataset) raises :class:`agents.datasets.DatasetRequestError` (a
``ValueError``: ``bigend`` prints it on one line and exits 2).
"""

from __future__ import annotations

import argparse
import os

__all__ = ["add_dataset_parser", "cmd_dataset"]


def _policy(text: str) -> str:
    from .generate import POLICY_NAMES

    if text in POLICY_NAMES:
        return text
    if text.startswith("agent:"):
        d = text[len("agent:") :]
        if not os.path.isfile(os.path.join(d, "config.yml")):
            raise argparse.ArgumentTypeError(
                f"--policy={text}: {d!r} is not a trained agent's folder (no config.yml)"
            )
        return text
    raise argparse.ArgumentTypeError(
        f"--policy={text!r} is not allowed; choose one of {list(POLICY_NAMES)} or agent:DIR"
    )


def add_dataset_parser(subparsers):
    """Add the ``dataset`` sub-command to ``subparsers`` (an argparse sub-parsers action)."""
    from envs.surrogate import GRIDS
    from simulator._cli_common import _range

    from .generate import DEFAULT_ENV_ID, FIDELITIES

    p = subparsers.add_parser(
        "dataset",
        help="run-to-failure dataset generated in parallel on Dask (Parquet shards per unit)",
        description="Generate (or resume) a run-to-failure dataset in --out: one Parquet "
        "shard per unit, meta.json, splits.json, test_rul.csv, figures and a dataset card. "
        "Rerunning the same command resumes; a different one into the same folder is refused.",
    )
    p.add_argument("--units", type=_range("--units", 1, 10**6, integer=True), required=True)
    p.add_argument("--out", required=True, help="dataset folder")
    p.add_argument(
        "--policy",
        type=_policy,
        default="held",
        help="held (a set-point drawn per unit), duty (daily duty cycle), threshold "
        "(knock-threshold rule) or agent:DIR (a trained agent's folder); default held",
    )
    p.add_argument("--fidelity", choices=FIDELITIES, default="surrogate")
    p.add_argument("--seed", type=_range("--seed", 0, 2**63 - 1, integer=True), default=0)
    p.add_argument("--signals", action="store_true", help="also keep raw windows (signals.h5)")
    p.add_argument(
        "--workers",
        type=_range("--workers", 1, 1024, integer=True),
        default=2,
        help="process workers of the local Dask cluster (ignored with --scheduler)",
    )
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    p.add_argument("--env-id", default=DEFAULT_ENV_ID, help=f"default {DEFAULT_ENV_ID}")
    p.add_argument("--surrogate-grid", choices=sorted(GRIDS), default="default")
    p.add_argument(
        "--max-steps",
        type=_range("--max-steps", 1, 10**7, integer=True),
        default=None,
        help="episode time limit in steps (default: the env registration's)",
    )
    p.add_argument(
        "--batch-size",
        type=_range("--batch-size", 1, 10**6, integer=True),
        default=None,
        help="units per Dask task (default automatic)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_dataset)
    return p


def cmd_dataset(args) -> int:
    """Run ``bigend dataset``; 0 when the dataset is complete, 1 when units failed."""
    from simulator._cli_common import prepare_outputs

    from .generate import generate_dataset

    # checks the folder (not a file, writable, parents makeable) and makes it, before work
    prepare_outputs(dirs={"--out": args.out})
    out = os.path.abspath(args.out)
    env_kwargs = {"surrogate_grid": args.surrogate_grid}
    if args.max_steps is not None:
        env_kwargs["max_episode_steps"] = int(args.max_steps)
    s = generate_dataset(
        out,
        units=int(args.units),
        seed=int(args.seed),
        policy=args.policy,
        env_id=args.env_id,
        env_kwargs=env_kwargs,
        fidelity=args.fidelity,
        signals=bool(args.signals),
        workers=int(args.workers),
        scheduler=args.scheduler,
        batch_size=args.batch_size,
        progress=not args.no_progress,
    )
    if args.no_progress:  # the one-line summary is printed either way
        from .generate import _summary_line

        print(_summary_line(s))
    return 0 if s["complete"] else 1
