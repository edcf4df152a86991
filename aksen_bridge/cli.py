"""The one command line: ``aksen-bridge plan | run | emulate | check | courses | bench``."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

from . import __version__
from .usage import UsageError, check_output, check_pty_link, option_error

__all__ = ["UsageError", "main"]

# Which option sets each Scenario field, for errors that name the option.
_SCENARIO_OPTIONS = {"baud": "--baud", "lamp_on_ms": "--lamp-ms", "seed": "--seed"}


def _cmd_bench(args: argparse.Namespace) -> int:
    from .benchmarks import run_benchmarks

    return run_benchmarks(args.only, args.out, quick=args.quick)


def _load_course(args: argparse.Namespace) -> Any:
    from .courses import Course, catalogue, load_course_file

    # --map and --file first: --course may hold a default where the course is optional.
    if args.map is not None:
        return Course.parse(args.map, args.start, columns=args.columns, rows=args.rows)
    if args.file is not None:
        return load_course_file(args.file).course(args.start)
    return catalogue.course(args.course, args.start)


def _cmd_plan(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config
    from .courses import CourseError
    from .planner import PlanError, plan
    from .planner.render import render_plan
    from .planner.svg import render_svg

    if args.svg:
        check_output("--svg", args.svg)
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


def _faults(spec: str | None) -> Any:
    """``--faults SPEC`` as a FaultPlan (None without the option); a bad spec is one line."""
    if spec is None:
        return None
    from .emulator.faultspec import FaultSpecError, parse_faults

    try:
        return parse_faults(spec)
    except FaultSpecError as exc:
        raise UsageError(str(exc)) from None


def _cmd_emulate(args: argparse.Namespace) -> int:
    import asyncio
    import signal

    from pydantic import ValidationError

    from .courses import CourseError
    from .emulator import Emulator, FaultPlan, Scenario, wait_until_open
    from .transport import PtyPort

    _check_outputs(args)
    if args.pty_link:
        check_pty_link(args.pty_link)
    try:
        course = _load_course(args)
        scenario = Scenario(
            course=course,
            seed=args.seed,
            baud=args.baud,
            board=args.board,
            clock="realtime",
            lamp_on_ms=args.lamp_ms,
            faults=_faults(args.faults) or FaultPlan(),
        )
    except ValidationError as exc:
        raise option_error(exc, _SCENARIO_OPTIONS) from None
    except (CourseError, ValueError) as exc:
        raise UsageError(" ".join(str(exc).split())) from None
    port = PtyPort(args.pty_link)

    async def main() -> None:
        emulator = Emulator(scenario, port=port, record=args.record)
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, emulator.stop)  # end cleanly: summary, link removed
        task = loop.create_task(emulator.run())
        await wait_until_open(port, task)
        print(
            f"emulated AkSen board on {port.path} ({port.slave_path}), {args.baud} baud", flush=True
        )
        print(f"point `aksen-bridge run --port {port.path}` at it; Ctrl-C ends", flush=True)
        try:
            result = await task
        finally:
            port.close()
            port.remove_link()
        for event in result.events:
            print(f"{event.t_ms:>8} ms  {event.kind}  {event.cell}  {event.detail}")
        if args.picture:
            _write_pictures(emulator.world, args.picture, sys.stdout)

    asyncio.run(main())
    return 0


def _check_outputs(args: argparse.Namespace) -> None:
    """--record and --picture can be written, before a run spends its time."""
    if args.record:
        check_output("--record", args.record)
    if args.picture:
        check_output("--picture", f"{args.picture}.svg")


def _write_pictures(world: Any, stem: str, note: Any) -> None:
    """The run's trajectory as ``stem``.svg and ``stem``.png, and a line saying so."""
    from .emulator import render_png, render_svg

    with open(f"{stem}.svg", "w", encoding="utf-8") as text:
        text.write(render_svg(world.geometry, world.trail, world.events))
    with open(f"{stem}.png", "wb") as binary:
        binary.write(render_png(world.geometry, world.trail, world.events))
    print(f"wrote {stem}.svg and {stem}.png", file=note)


def _cmd_run(args: argparse.Namespace) -> int:
    import asyncio

    from .config import ConfigError, load_config
    from .courses import CourseError
    from .emulator import Emulator
    from .job import JobResult, StopRequest, run_on_board, run_on_emulator
    from .link import LinkError
    from .transport import TransportClosed

    if args.port and (
        args.lockstep or args.record or args.seed is not None or args.picture or args.faults
        or args.board is not None
    ):  # fmt: skip
        raise UsageError(
            "--lockstep, --seed, --record, --picture, --faults and --board need the emulator, "
            "not --port"
        )
    if args.board == "ucsim" and args.lockstep:
        raise UsageError("--board ucsim runs on the simulator's own clock: leave out --lockstep")
    _check_outputs(args)
    faults = _faults(args.faults)
    try:
        config = load_config(args.config)
        course = _load_course(args)
    except (CourseError, ConfigError) as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    profile = args.profile or config.pilot.profile.value
    if args.port:
        _probe(args.port, config.link.baudrate)
    stop = StopRequest()

    async def job() -> tuple[JobResult, Emulator | None]:
        # SIGINT, SIGTERM and SIGHUP stop the motors first (the drive e-stops the robot and
        # waits for the confirmation), then the partial result is printed as usual.
        loop = asyncio.get_running_loop()
        task = asyncio.current_task()
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            loop.add_signal_handler(sig, stop.request, signal.Signals(sig).name, task)
        if args.port:
            start = args.start.upper() if args.start.upper() in ("A", "B") else None
            board_result = await run_on_board(
                args.port,
                course,
                config=config,
                profile=profile,
                strategy=args.strategy,
                start=start,
                progress=not args.quiet,
                stop=stop,
            )
            return board_result, None
        return await run_on_emulator(
            course,
            config=config,
            profile=profile,
            strategy=args.strategy,
            seed=args.seed or 0,
            lockstep=args.lockstep,
            board=args.board or "python",
            record=args.record,
            progress=not args.quiet,
            stop=stop,
            faults=faults,
        )

    try:
        result, emulator = asyncio.run(job())
    except TransportClosed as exc:
        raise UsageError(str(exc)) from exc
    except LinkError as exc:
        # Only the opening can fail this way (no board, wrong version): nothing has moved.
        print(f"aksen-bridge run: error: {exc}", file=sys.stderr)
        return 1
    if args.picture and emulator is not None:
        _write_pictures(emulator.world, args.picture, sys.stderr)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(result.summary())
    if stop.reason is not None:
        return 128 + int(signal.Signals[stop.reason])
    return 0 if result.success else 1


def _cmd_check(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config
    from .table import PortProblem, check_board

    if not 0.5 <= args.seconds <= 600:
        raise UsageError(f"--seconds must be 0.5..600, not {args.seconds:g}")
    if args.baud is not None and args.baud <= 0:
        raise UsageError(f"--baud must be a positive number of bits per second, not {args.baud}")
    try:
        config = load_config(args.config)
    except ConfigError as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    try:
        report = check_board(
            args.port, baud=args.baud or config.link.baudrate, wiring=config.wiring,
            seconds=args.seconds, period_ms=config.report_period_ms,
            out=lambda line: print(line, flush=True),
        )  # fmt: skip
    except PortProblem as exc:
        raise UsageError(str(exc)) from None
    print(f"verdict   {report.verdict}", flush=True)
    return 0 if report.healthy else 1


def _probe(port: str, baud: int) -> None:
    """A board that speaks this protocol is on ``port``, or one line saying what is there."""
    from .table import PortProblem, probe

    try:
        probe(port, baud)
    except PortProblem as exc:
        raise UsageError(f"--port: {exc}") from None


def _course_arguments(parser: argparse.ArgumentParser, *, required: bool) -> None:
    """--course | --map | --file, --start, and the grid size for --map: shared by the commands
    that take a course. Without ``required`` the seed course is the default."""
    source = parser.add_mutually_exclusive_group(required=required)
    source.add_argument("--course", metavar="NAME", help="a course of the catalogue (see courses)")
    source.add_argument("--map", metavar="CELLS", help="the AkSen map string, row 0 first")
    source.add_argument("--file", metavar="PATH", help="a TOML course file")
    if not required:
        parser.set_defaults(course="seed")
    parser.add_argument("--start", required=True, metavar="A|B|CELL", help="start crossing")
    parser.add_argument("--columns", type=int, default=7, help="with --map: columns (default 7)")
    parser.add_argument("--rows", type=int, default=10, help="with --map: rows (default 10)")


def _board_argument(parser: argparse.ArgumentParser, *, default: str | None) -> None:
    """--board: which emulated board runs in the world (emulate, and run without --port)."""
    parser.add_argument(
        "--board", choices=("python", "c-host", "ucsim"), default=default,
        help="the emulated board: the Python board (default), the C stub's host build "
        "(needs gcc) or its uCsim build (needs sdcc, s51; real time only)",
    )  # fmt: skip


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
    _course_arguments(plan, required=True)
    plan.add_argument("--strategy", choices=("fast", "seed"), default="fast",
                      help="fast: the planner's best order; seed: the seed program's")  # fmt: skip
    plan.add_argument("--config", metavar="FILE", help="robot configuration (TOML or JSON)")
    plan.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    plan.add_argument("--svg", metavar="FILE", help="also draw the course and route as SVG")
    plan.set_defaults(func=_cmd_plan)

    courses = sub.add_parser("courses", help="list the courses of the catalogue")
    courses.set_defaults(func=_cmd_courses)
    run = sub.add_parser(
        "run", help="run a whole delivery job on the emulator (default) or a robot (--port)"
    )
    _course_arguments(run, required=False)
    where = run.add_mutually_exclusive_group()
    where.add_argument("--port", metavar="DEV", help="the robot's serial port or pyserial URL")
    where.add_argument(
        "--emulator", action="store_true", help="the built-in emulator (the default)"
    )
    run.add_argument(
        "--lockstep",
        action="store_true",
        help="emulator in lockstep: deterministic and as fast as the machine allows "
        "(default: real time, behind a pty at the configured baud)",
    )
    run.add_argument("--seed", type=int, help="the emulator's noise seed (default 0)")
    run.add_argument(
        "--profile", choices=("seed", "smooth", "brisk"), help="pilot profile (default brisk)"
    )
    run.add_argument("--strategy", choices=("fast", "seed"), default="fast",
                     help="fast: the planner's best order; seed: the seed program's")  # fmt: skip
    run.add_argument("--config", metavar="FILE", help="robot configuration (TOML or JSON)")
    run.add_argument("--json", action="store_true", help="print the result as one JSON object")
    run.add_argument("--record", metavar="FILE", help="write the emulator's run record (JSONL)")
    run.add_argument("--picture", metavar="PREFIX", help="write the trajectory as PREFIX.svg/.png")
    run.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    run.add_argument(
        "--faults",
        metavar="SPEC",
        help="byte faults both ways and timed events, e.g. "
        "drop=0.01,corrupt=0.01,duplicate=0.001,delay=0.001,pull=30s:2s,reset=60s",
    )
    _board_argument(run, default=None)
    run.set_defaults(func=_cmd_run)

    check = sub.add_parser(
        "check", help="identify the board on a port, measure it for a few seconds, say if healthy"
    )
    check.add_argument(
        "--port", required=True, metavar="DEV", help="serial port, e.g. /dev/ttyUSB0"
    )
    check.add_argument("--baud", type=int, help="bits per second (default: the config's, 9600)")
    check.add_argument("--seconds", type=float, default=3.0, help="how long to measure (default 3)")
    check.add_argument("--config", metavar="FILE", help="robot configuration: wiring, period")
    check.set_defaults(func=_cmd_check)

    emulate = sub.add_parser("emulate", help="run the emulated robot on a pty, in real time")
    _course_arguments(emulate, required=False)
    emulate.add_argument("--pty-link", metavar="PATH", help="a stable symlink to the pty")
    emulate.add_argument(
        "--baud", type=int, default=9600, help="the wire's baud rate (default 9600)"
    )
    emulate.add_argument("--seed", type=int, default=0, help="the noise seed (default 0)")
    emulate.add_argument("--lamp-ms", type=int, default=1000, help="start lamp on after (ms)")
    emulate.add_argument("--record", metavar="FILE", help="write the run record (JSON lines)")
    emulate.add_argument(
        "--faults",
        metavar="SPEC",
        help="byte faults both ways and timed events, e.g. "
        "drop=0.01,corrupt=0.01,duplicate=0.001,delay=0.001,pull=30s:2s,reset=60s",
    )
    emulate.add_argument("--picture", metavar="PREFIX", help="at the end, write PREFIX.svg/.png")
    _board_argument(emulate, default="python")
    emulate.set_defaults(func=_cmd_emulate)

    from .service.cli_serve import add_serve_parser

    add_serve_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result: int = args.func(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
    except UsageError as exc:
        print(f"aksen-bridge {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        # The reader went away (``| head``): no more output, and no traceback on the way out.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        print(f"aksen-bridge {args.command}: error: the output pipe closed early",
              file=sys.stderr)  # fmt: skip
        return 2
    return result


if __name__ == "__main__":
    sys.exit(main())
