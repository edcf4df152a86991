"""The one command line: ``aksen-bridge plan | run | serve | bench``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import __version__

__all__ = ["main"]


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


def _cmd_bench(args: argparse.Namespace) -> int:
    from .benchmarks import run_benchmarks

    return run_benchmarks(args.only, args.out, quick=args.quick)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aksen-bridge",
        description="Host-side planner and pilot for the AkSen pizza robot.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    bench = sub.add_parser("bench", help="run the benchmarks and write their figures as JSON")
    bench.add_argument("--only", action="append", metavar="NAME", help="run only this benchmark")
    bench.add_argument("--out", metavar="FILE", help="write the JSON here (default: stdout)")
    bench.add_argument("--quick", action="store_true", help="smaller workloads, for a smoke run")
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result: int = args.func(args)
    except UsageError as exc:
        print(f"aksen-bridge {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return result


if __name__ == "__main__":
    sys.exit(main())
