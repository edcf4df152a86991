"""``aksen-bridge serve``: the command line's side of the service. Imports stay inside the
functions so the other commands start without aiohttp."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_serve_parser"]

DEFAULT_LISTEN = "127.0.0.1:8080"


class ServeError(Exception):
    """Bad input: one line, exit status 2."""


def add_serve_parser(sub: Any) -> None:
    serve = sub.add_parser("serve", help="the HTTP and WebSocket service that owns the robot")
    where = serve.add_mutually_exclusive_group()
    where.add_argument("--port", metavar="DEV", help="the robot's serial port or pyserial URL")
    where.add_argument("--emulator", action="store_true", help="the built-in emulator (default)")
    course = serve.add_mutually_exclusive_group()
    course.add_argument(
        "--course",
        metavar="NAME",
        default="seed",
        help="the catalogue course (or generated-N) for missions that name none (default seed)",
    )
    course.add_argument("--map", metavar="CELLS", help="the AkSen map string, row 0 first")
    serve.add_argument(
        "--start",
        choices=("A", "B"),
        help="queue a mission of this course from A or B at start, and start it when ready",
    )
    serve.add_argument(
        "--listen",
        metavar="HOST:PORT",
        default=DEFAULT_LISTEN,
        help=f"where to listen (default {DEFAULT_LISTEN}; port 0 picks one)",
    )
    serve.add_argument("--db", metavar="PATH", help="the mission database (SQLite)")
    serve.add_argument("--config", metavar="FILE", help="robot configuration (TOML or JSON)")
    serve.add_argument("--seed", type=int, default=0, help="the emulator's noise seed")
    serve.add_argument(
        "--lockstep",
        action="store_true",
        help="the emulator on the virtual clock: missions run as fast as the machine allows "
        "(for tests and demos; between missions time follows the wall clock)",
    )
    serve.add_argument(
        "--token-file",
        metavar="PATH",
        help="the API token off loopback (default: in the data directory)",
    )
    serve.add_argument(
        "--cors-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="a web origin allowed to call the API (repeat; default none)",
    )
    serve.add_argument(
        "--ws-interval",
        type=float,
        default=0.1,
        metavar="S",
        help="WebSocket updates at most this often (default 0.1 s)",
    )
    serve.set_defaults(func=_cmd_serve)


def _listen(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or int(port) > 65535:
        raise ServeError(f"--listen wants HOST:PORT, got {text!r}")
    return host, int(port)


def _cmd_serve(args: argparse.Namespace) -> int:
    from ..config import ConfigError, load_config
    from ..courses import Course, CourseError, course_named
    from .store import default_data_dir

    try:
        host, port = _listen(args.listen)
        config = load_config(args.config)
        if args.map is not None:
            course = Course.parse(args.map, args.start or "A")
        else:
            course = course_named(args.course, args.start or "A")
    except (CourseError, ConfigError) as exc:
        print(f"aksen-bridge serve: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except ServeError as exc:
        print(f"aksen-bridge serve: error: {exc}", file=sys.stderr)
        return 2
    data = default_data_dir()
    db = Path(args.db) if args.db else data / "missions.sqlite3"
    token_file = Path(args.token_file) if args.token_file else data / "token"
    if args.lockstep and args.port:
        print("aksen-bridge serve: error: --lockstep needs the emulator, not --port",
              file=sys.stderr)  # fmt: skip
        return 2
    import asyncio

    from .run import run_lockstep, serve

    options: dict[str, Any] = {
        "config": config, "course": course, "port": args.port, "host": host,
        "listen_port": port, "db": db, "token_file": token_file,
        "cors": frozenset(args.cors_origin), "seed": args.seed, "start": args.start,
        "ws_interval_s": args.ws_interval,
    }  # fmt: skip
    if args.lockstep:
        return run_lockstep(**options)
    return asyncio.run(serve(**options))
