"""The one command line: ``aksen-bridge plan | run | emulate | check | calibrate | drive |
replay | picture | courses | bench | serve``."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from . import __version__
from .usage import UsageError, check_output, check_pty_link, option_error

__all__ = ["UsageError", "main"]

# Which option sets each Scenario field, for errors that name the option.
_SCENARIO_OPTIONS = {"baud": "--baud", "lamp_on_ms": "--lamp-ms", "seed": "--seed"}


def _cmd_bench(args: argparse.Namespace) -> int:
    from .benchmarks import run_benchmarks

    if args.out:
        check_output("--out", args.out)  # before minutes of measuring, not after
    return run_benchmarks(args.only, args.out, quick=args.quick)


def _load_course(args: argparse.Namespace) -> Any:
    from .courses import Course, course_named, load_course_file

    # --map and --file first: --course may hold a default where the course is optional.
    start = args.start or "A"  # run without --start: DIP 0 picks on a robot, A on the emulator
    if args.map is not None:
        return Course.parse(args.map, start, columns=args.columns, rows=args.rows)
    if args.file is not None:
        return load_course_file(args.file).course(start)
    return course_named(args.course, start)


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
        costs = load_config(args.config).costs
        result = plan(course, args.strategy, costs, time_budget_s=args.time_budget)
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


def _count(text: str) -> int:
    """A whole number of things, 0 or more (argparse's type: its error names the option)."""
    try:
        number = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if number < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {number}")
    return number


def _positive(text: str) -> int:
    """A whole number of things, 1 or more."""
    number = _count(text)
    if number < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {number}")
    return number


def _cmd_calibrate_costs(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config, write_costs
    from .courses import CourseError, catalogue, generated_number
    from .job.calibrate import CalibrationError, calibrate, calibrate_catalogue, timed_from_record

    try:
        config = load_config(args.config)
        if args.record:
            if args.generated:
                raise UsageError("--generated fits emulated runs; it does not go with --record")
            result = calibrate([timed_from_record(path) for path in args.record], config.costs)
        else:
            names = args.courses.split(",") if args.courses else None
            for name in names or ():
                if generated_number(name) is None:
                    catalogue.template(name)
            profile = args.profile or config.pilot.profile.value
            seeds = range(args.seeds)
            result = calibrate_catalogue(
                config=config, profile=profile, names=names, seeds=seeds, generated=args.generated
            )
        if args.write:
            write_costs(args.write, result.costs)
    except (CalibrationError, ConfigError, CourseError) as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    print(json.dumps(result.to_dict()) if args.json else result.summary())
    return 0


def _cmd_courses(args: argparse.Namespace) -> int:
    from .courses import catalogue

    for name in catalogue.names():
        entry = catalogue.template(name)
        size = f"{entry.columns}x{entry.rows}"
        print(f"{name:<14} {size:>6}  {entry.description}")
    print(f"{'generated-N':<14} {'7x10':>6}  Made from the number N: a fifth of the inner crossings"
          " blocked, three to five stations on the border (the benchmarks use 0 to 9)")  # fmt: skip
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

    try:
        with open(f"{stem}.svg", "w", encoding="utf-8") as text:
            text.write(render_svg(world.geometry, world.trail, world.events))
        with open(f"{stem}.png", "wb") as binary:
            binary.write(render_png(world.geometry, world.trail, world.events))
    except OSError as exc:  # checked before the run; the disk may have filled since
        raise UsageError(f"--picture {stem}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {stem}.svg and {stem}.png", file=note)


def _cmd_run(args: argparse.Namespace) -> int:
    import asyncio

    from .config import ConfigError, load_config
    from .courses import CourseError
    from .emulator import Emulator
    from .job import JobResult, StopRequest, run_on_board, run_on_emulator, start_letter
    from .link import LinkError
    from .transport import TransportClosed

    if args.port and (
        args.lockstep or args.seed is not None or args.faults or args.board is not None
    ):
        raise UsageError("--lockstep, --seed, --faults and --board need the emulator, not --port")
    if args.port and args.picture:
        raise UsageError(
            "--picture draws the emulator's world; with --port give --record FILE and draw it "
            "with `aksen-bridge picture FILE`"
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
            # --start fixes the plan and DIP 0 is not read (a cell that is no start letter's is
            # driven from that cell, as on the emulator); without it DIP 0 picks, as the seed's.
            start = None if args.start is None else start_letter(course)
            board_result = await run_on_board(
                args.port,
                course,
                config=config,
                profile=profile,
                strategy=args.strategy,
                start=start,
                record=args.record,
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


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .config import ConfigError, load_config
    from .link import LinkError
    from .table import Aborted, CalibrationSettings, LineReader, TableError, calibrate, run_guarded
    from .transport import TransportClosed

    if not 5 <= args.samples <= 500:
        raise UsageError(f"--samples must be 5..500, not {args.samples}")
    check_output("--config", args.config)
    try:
        config = load_config(args.config if Path(args.config).exists() else None)
    except ConfigError as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    _probe(args.port, config.link.baudrate)
    settings = CalibrationSettings(Path(args.config), args.samples, motors=not args.skip_motors)

    def say(line: str) -> None:
        print(line, flush=True)

    ask = None if args.yes else LineReader(sys.stdin.fileno(), say).ask
    try:
        return run_guarded(lambda: calibrate(args.port, config, settings, ask, say))
    except (TableError, Aborted, ConfigError, LinkError, TransportClosed) as exc:
        print(f"aksen-bridge calibrate: error: {exc}; nothing written", file=sys.stderr)
        return 1


def _cmd_drive(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config
    from .link import LinkError
    from .table import DriveSettings, TableError, drive_by_hand, run_guarded
    from .transport import TransportClosed

    if not os.isatty(sys.stdin.fileno()):
        raise UsageError("stdin is not a terminal: drive reads the arrow keys from one")
    if not 50 <= args.ttl_ms <= 1000 or not 3 <= args.speed <= 10:
        raise UsageError("--ttl-ms must be 50..1000 and --speed 3..10")
    try:
        config = load_config(args.config)
    except ConfigError as exc:
        raise UsageError(" ".join(str(exc).split())) from exc
    _probe(args.port, config.link.baudrate)
    settings = DriveSettings(args.ttl_ms, args.speed)
    try:
        return run_guarded(
            lambda: drive_by_hand(args.port, config, settings, sys.stdin.fileno(), sys.stdout)
        )
    except (TableError, LinkError, TransportClosed) as exc:
        print(f"aksen-bridge drive: error: {exc}", file=sys.stderr)
        return 1


def _cmd_replay(args: argparse.Namespace) -> int:
    from .config import ConfigError, load_config
    from .job.replay import replay_pilot, timeline
    from .record import RecordError, RunRecord

    if args.limit < 0:
        raise UsageError(f"--limit must be 0 or more, not {args.limit}")
    try:
        record = RunRecord(args.record)
        config = load_config(args.config) if args.config else None
        for line in timeline(record):
            print(line)
        if args.pilot or config is not None or args.profile:
            print()
            for line in replay_pilot(record, config, args.profile).lines(args.limit):
                print(line)
    except (RecordError, ConfigError) as exc:
        raise UsageError(" ".join(str(exc).split())) from None
    return 0


def _cmd_picture(args: argparse.Namespace) -> int:
    from .job.record_picture import draw_record
    from .record import RecordError, RunRecord

    out = args.out or f"{os.path.splitext(args.record)[0]}.svg"
    check_output("--out", out)
    try:
        what = draw_record(RunRecord(args.record), out)
    except RecordError as exc:
        raise UsageError(" ".join(str(exc).split())) from None
    except OSError as exc:
        raise UsageError(f"--out {out}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote {out}: {what}")
    return 0


def _probe(port: str, baud: int) -> None:
    """A board that speaks this protocol is on ``port``, or one line saying what is there."""
    from .table import PortProblem, probe

    try:
        probe(port, baud)
    except PortProblem as exc:
        raise UsageError(f"--port: {exc}") from None


def _course_arguments(
    parser: argparse.ArgumentParser, *, required: bool, start_help: str | None = None
) -> None:
    """--course | --map | --file, --start, and the grid size for --map: shared by the commands
    that take a course. Without ``required`` the seed course is the default; with
    ``start_help`` --start may be left out (that help says what happens then)."""
    source = parser.add_mutually_exclusive_group(required=required)
    source.add_argument(
        "--course", metavar="NAME", help="a course of the catalogue, or generated-N (see courses)"
    )
    source.add_argument("--map", metavar="CELLS", help="the AkSen map string, row 0 first")
    source.add_argument("--file", metavar="PATH", help="a TOML course file")
    if not required:
        parser.set_defaults(course="seed")
    parser.add_argument("--start", required=start_help is None, metavar="A|B|CELL",
                        help=start_help or "start crossing")  # fmt: skip
    parser.add_argument("--columns", type=int, default=7, help="with --map: columns (default 7)")
    parser.add_argument("--rows", type=int, default=10, help="with --map: rows (default 10)")


def _board_argument(parser: argparse.ArgumentParser, *, default: str | None) -> None:
    """--board: which emulated board runs in the world (emulate, and run without --port)."""
    parser.add_argument(
        "--board", choices=("python", "c-host", "ucsim"), default=default,
        help="the emulated board: the Python board (default), the C stub's host build "
        "(needs gcc) or its uCsim build (needs sdcc, s51; real time only)",
    )  # fmt: skip


def _record_parsers(sub: Any) -> None:
    """replay and picture: a run record read back."""
    replay = sub.add_parser("replay", help="print a run record as a timeline; replay its pilot")
    replay.add_argument("record", metavar="RECORD", help="a run record (run or emulate --record)")
    replay.add_argument(
        "--pilot", action="store_true",
        help="also replay the recorded reports through the pilot and show where its decisions "
        "differ from the recorded ones",
    )  # fmt: skip
    replay.add_argument(
        "--config",
        metavar="FILE",
        help="replay the pilot with this configuration instead (implies --pilot)",
    )
    replay.add_argument(
        "--profile",
        choices=("brisk", "smooth", "seed"),
        help="replay the pilot with this profile instead (implies --pilot)",
    )
    replay.add_argument("--limit", type=int, default=20, metavar="N",
                        help="list at most N differing decisions (default 20)")  # fmt: skip
    replay.set_defaults(func=_cmd_replay)
    picture = sub.add_parser("picture", help="draw a run record over its course (SVG or PNG)")
    picture.add_argument("record", metavar="RECORD", help="a run record (run or emulate --record)")
    picture.add_argument("--out", metavar="FILE.svg|FILE.png",
                         help="where to write it (default: RECORD with .svg)")  # fmt: skip
    picture.set_defaults(func=_cmd_picture)


class _Parser(argparse.ArgumentParser):
    """A mistake on the command line is one line, as every other user's mistake, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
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
    plan.add_argument("--time-budget", type=float, metavar="S",
                      help="at most S seconds for fast's search of the trip order "
                      "(default: until no single move helps)")  # fmt: skip
    plan.add_argument("--config", metavar="FILE", help="robot configuration (TOML or JSON)")
    plan.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    plan.add_argument("--svg", metavar="FILE", help="also draw the course and route as SVG")
    plan.set_defaults(func=_cmd_plan)

    cal = sub.add_parser("calibrate-costs", help="fit the planner's costs to measured runs")
    cal.add_argument("--record", metavar="FILE", action="append",
                     help="fit to run records (JSONL), not emulated runs; repeatable")  # fmt: skip
    cal.add_argument("--courses", metavar="A,B",
                     help="catalogue courses or generated-N (default: the catalogue)")  # fmt: skip
    cal.add_argument(
        "--profile", choices=("brisk", "smooth", "seed"), help="pilot profile (default: own)"
    )
    cal.add_argument("--seeds", type=_positive, default=1, metavar="N",
                     help="noise seeds 0..N-1 each")  # fmt: skip
    cal.add_argument("--generated", type=_count, default=0, metavar="N",
                     help="also generated courses 0..N-1 (they fit start_turn_s)")  # fmt: skip
    cal.add_argument("--config", metavar="FILE", help="robot configuration to start from")
    cal.add_argument("--write", metavar="FILE", help="write the fitted costs into this config")
    cal.add_argument("--json", action="store_true", help="print the calibration as JSON")
    cal.set_defaults(func=_cmd_calibrate_costs)

    courses = sub.add_parser("courses", help="list the courses of the catalogue")
    courses.set_defaults(func=_cmd_courses)
    run = sub.add_parser(
        "run", help="run a whole delivery job on the emulator (default) or a robot (--port)"
    )
    _course_arguments(run, required=False, start_help=(
        "start crossing (default: on the emulator A; on a robot, --port, DIP 0 picks A or B "
        "as on the seed's board; given, it is fixed and DIP 0 is not read)"))  # fmt: skip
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
    run.add_argument("--record", metavar="FILE",
                     help="write the run record (JSON lines; see replay and picture)")  # fmt: skip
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

    calib = sub.add_parser(
        "calibrate", help="measure the sensors' thresholds, check the wheels, write a config"
    )
    calib.add_argument(
        "--port", required=True, metavar="DEV", help="serial port, e.g. /dev/ttyUSB0"
    )
    calib.add_argument("--config", default="robot.toml", metavar="FILE",
                       help="the configuration to read and write (default robot.toml)")  # fmt: skip
    calib.add_argument(
        "--yes", action="store_true", help="no questions: sample at once, skip the wheel check"
    )
    calib.add_argument("--skip-motors", action="store_true", help="no wheel direction check")
    calib.add_argument("--samples", type=int, default=25, help="reports per step (default 25)")
    calib.set_defaults(func=_cmd_calibrate)

    drive = sub.add_parser("drive", help="drive the robot by hand with the arrow keys")
    drive.add_argument(
        "--port", required=True, metavar="DEV", help="serial port, e.g. /dev/ttyUSB0"
    )
    drive.add_argument("--ttl-ms", type=int, default=400,
                       help="each key press drives this long (50..1000, default 400)")  # fmt: skip
    drive.add_argument("--speed", type=int, default=5, help="wheel speed 3..10 (default 5)")
    drive.add_argument("--config", metavar="FILE", help="robot configuration: wiring, period")
    drive.set_defaults(func=_cmd_drive)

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

    _record_parsers(sub)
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
