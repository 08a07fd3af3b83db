"""``bigend surrogate build``: build (or resume building) a surrogate response table.

The table is written atomically to ``--out`` (default: the cache file the environments
load, under ``BIGEND_CACHE_DIR`` or the user cache). Nodes are saved in chunks as they
finish (:data:`envs.surrogate.CHUNK_NODES` each), so an interrupted build, run again,
continues where it stopped. ``--out envs/data/surrogate-default.npz`` refreshes the table
shipped with the package (after a change of the simulator's physics code).
"""

from __future__ import annotations

import os

from simulator._cli_common import CLIError, _range

__all__ = ["add_surrogate_parser", "cmd_surrogate_build"]


def add_surrogate_parser(subparsers):
    """``bigend surrogate build [--grid] [--workers] [--out]``."""
    p = subparsers.add_parser("surrogate", help="surrogate response tables")
    sub = p.add_subparsers(dest="surrogate_cmd", required=True, parser_class=type(p))
    b = sub.add_parser(
        "build", help="build or resume the table of a grid (progress bar, resumable)"
    )
    from .surrogate import GRIDS

    b.add_argument("--grid", default="default", choices=sorted(GRIDS), help="named grid")
    b.add_argument(
        "--workers",
        type=_range("--workers", 1, 256, integer=True),
        default=None,
        help="worker processes (default: all cores)",
    )
    b.add_argument("--out", default=None, help="table file (.npz; default: the cache file)")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.set_defaults(func=cmd_surrogate_build)
    return p


def cmd_surrogate_build(args) -> int:
    """Build the table of ``args.grid`` unless a file holding its key is already there."""
    import time

    from .backend import EnvPhysics
    from .surrogate import GRIDS, ResponseTable

    out = args.out
    if out is not None:
        if not out.endswith(".npz"):
            raise CLIError(f"--out={out!r} must name a .npz file")
        d = os.path.dirname(os.path.abspath(out))
        if not os.path.isdir(d):
            raise CLIError(f"--out={out!r}: folder {d} does not exist")
    t0 = time.perf_counter()
    grid = GRIDS[args.grid]
    tab = ResponseTable.load_or_build(
        grid, EnvPhysics(), workers=args.workers, progress=not args.no_progress, path=out
    )
    path = out or os.path.join(
        os.environ.get("BIGEND_CACHE_DIR") or "<user cache>", f"surrogate-{tab.key}.npz"
    )
    print(
        f"surrogate table {args.grid} ({grid.n_nodes} nodes), key {tab.key}: {path} "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return 0
