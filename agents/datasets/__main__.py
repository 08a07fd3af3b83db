"""``python -m agents.datasets ...``: the ``bigend dataset`` command on its own (until the
``bigend`` entry point wires it; the arguments are the same)."""

import sys

from simulator._cli_common import _Parser

from .cli import add_dataset_parser


def main(argv=None) -> int:
    ap = _Parser(prog="bigend")
    sub = ap.add_subparsers(dest="cmd", required=True)
    add_dataset_parser(sub)
    a = ap.parse_args(["dataset", *(sys.argv[1:] if argv is None else argv)])
    try:
        return int(a.func(a) or 0)
    except ValueError as exc:
        print(f"bigend: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
