"""The one command line: ``aksen-bridge plan | run | serve | bench``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from . import __version__

__all__ = ["main"]


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


def _cmd_bench(args: argparse.Namespace) -> int:
    from .benchmarks import run_benchmarks

    return run_benchmarks(args.only, args.out, quick=args.quick)


def _load_course(args: argparse.Namespace) -> Any:
    from .courses import Course, catalogue, load_course_file

    if args.course is not None:
        return catalogue.course(args.course, args.start)
    if args.file is not None:
        return load_course_file(args.file).course(args.start)
    return Course.parse(args.map, args.start, columns=args.columns, rows=args.rows)


def _cmd_plan(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config
    from .courses import CourseError
    from .planner import PlanError, plan
    from .planner.render import render_plan
    from .planner.svg import render_svg

    try:
        course = _load_course(args)
        result = plan(course, args.strategy, load_config(args.config).costs)
    except (CourseError, ConfigError, PlanError) as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    if args.svg:
        try:
            with open(args.svg, "w", encoding="utf-8") as fh:
                fh.write(render_svg(course, result))
        except OSError as exc:
            raise UsageError(f"cannot write {args.svg}: {exc.strerror or exc}") from exc
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(render_plan(course, result))
    return 0


def _cmd_courses(args: argparse.Namespace) -> int:
    from .courses import catalogue

    for name in catalogue.names():
        entry = catalogue.template(name)
        size = f"{entry.columns}x{entry.rows}"
        print(f"{name:<14} {size:>6}  {entry.description}")
    return 0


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

    plan = sub.add_parser("plan", help="plan a delivery run and show or print it")
    source = plan.add_mutually_exclusive_group(required=True)
    source.add_argument("--course", metavar="NAME", help="a course of the catalogue (see courses)")
    source.add_argument("--map", metavar="CELLS", help="the AkSen map string, row 0 first")
    source.add_argument("--file", metavar="PATH", help="a TOML course file")
    plan.add_argument("--start", required=True, metavar="A|B|CELL", help="start crossing")
    plan.add_argument("--strategy", choices=("fast", "seed"), default="fast")
    plan.add_argument("--columns", type=int, default=7, help="with --map: columns (default 7)")
    plan.add_argument("--rows", type=int, default=10, help="with --map: rows (default 10)")
    plan.add_argument("--config", metavar="FILE", help="robot configuration (TOML or JSON)")
    plan.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    plan.add_argument("--svg", metavar="FILE", help="also draw the course and route as SVG")
    plan.set_defaults(func=_cmd_plan)

    courses = sub.add_parser("courses", help="list the courses of the catalogue")
    courses.set_defaults(func=_cmd_courses)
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
