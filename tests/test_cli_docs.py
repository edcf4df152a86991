"""What the documentation promises about the command line holds: every command written out in
README.md and docs/*.md parses with the real parser (and the cheap ones run), the configuration
example loads with every value it sets in effect, and every option says what it is for."""

from __future__ import annotations

import argparse
import re
import shlex
import tomllib
from pathlib import Path
from typing import Any

import pytest

from aksen_bridge.cli import build_parser, main
from aksen_bridge.config import load_config

pytestmark = pytest.mark.parallel_safe

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Words that stand for something the reader fills in: such a line is a synopsis, not a command.
PLACEHOLDERS = {"...", "DEV", "FILE", "PATH", "NAME", "CELLS", "CELL", "SPEC", "PREFIX", "RECORD",
                "N", "S", "HOST:PORT"}  # fmt: skip
# Cheap to run for real, and nothing they need (a port, a board, minutes) is missing here.
CHEAP = ("plan", "courses")


def _placeholder(word: str) -> bool:
    return word in PLACEHOLDERS or word.startswith(("[", "(")) or "|" in word


def _commands() -> list[tuple[str, list[str]]]:
    """(where, argv) for every `aksen-bridge ...` command line of the docs: in code blocks (sh
    or indented), and in inline code spans."""
    found: list[tuple[str, list[str]]] = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        spans = re.findall(r"`((?:\.venv/bin/)?aksen-bridge [^`]+)`", text)
        lines = [line.strip() for line in text.splitlines() if "aksen-bridge " in line]
        blocks = [
            line for line in lines if not line.startswith(("|", "-", "#")) and "`" not in line
        ]
        for number, line in enumerate([*spans, *blocks]):
            words = shlex.split(line.split(" #")[0])
            while words and "=" in words[0]:
                words.pop(0)  # AKSEN_...=value before the command
            if not words or not words[0].endswith("aksen-bridge") or ":" in words[1]:
                continue  # prose, or an error message shown as output
            argv = [word for word in words[1:] if word != "&"]  # "serve &": in the background
            if any(_placeholder(word) for word in argv):
                continue
            found.append((f"{doc.name}#{number}: {line}", argv))
    return found


COMMANDS = _commands()


def test_the_docs_have_commands_to_check() -> None:
    names = {argv[0] for _, argv in COMMANDS}
    assert {"plan", "run", "emulate", "check", "serve", "bench", "courses", "replay"} <= names


@pytest.mark.parametrize(("where", "argv"), COMMANDS, ids=[w for w, _ in COMMANDS])
def test_every_documented_command_parses(where: str, argv: list[str]) -> None:
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse's way of refusing
        pytest.fail(f"{where}: refused by the parser (exit {exc.code})")


@pytest.mark.parametrize(
    ("where", "argv"),
    [(w, a) for w, a in COMMANDS if a[0] in CHEAP],
    ids=[w for w, a in COMMANDS if a[0] in CHEAP],
)
def test_the_cheap_documented_commands_run(
    where: str, argv: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 0, capsys.readouterr().err
    assert capsys.readouterr().out


def _flat(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def test_the_documented_configuration_loads_and_every_value_counts(tmp_path: Path) -> None:
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    (example,) = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    path = tmp_path / "robot.toml"
    path.write_text(example, encoding="utf-8")
    config = load_config(path).model_dump(mode="json")
    for key, value in _flat(tomllib.loads(example)).items():
        got: Any = config
        for part in key.split("."):
            got = got[part]
        assert got == value, key
    # A value for the profile the example does not drive would be read and then ignored.
    profile = config["pilot"]["profile"]
    seed_only = {"pilot.motor_speed", "pilot.support_motor_speed"}
    if profile == "smooth":
        assert not seed_only & set(_flat(tomllib.loads(example)))


@pytest.mark.parametrize(
    "table",
    ["[wiring]\nblak_threshold = 150", "[link]\nbaudrte = 9600", "[pilot]\nprofil = 'seed'",
     "[pilot.smooth]\ncruise = 8", "[costs]\nturn = 1.0", "report_period = 20"],
)  # fmt: skip
def test_every_config_section_refuses_an_unknown_key(
    table: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(table + "\n", encoding="utf-8")
    assert main(["plan", "--course", "seed", "--start", "A", "--config", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not permitted" in err[0], err


def _parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    out = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out += _parsers(sub)
    return out


def test_every_option_and_command_has_help() -> None:
    root = build_parser()
    missing = []
    for parser in _parsers(root):
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction | argparse._VersionAction):
                continue
            if isinstance(action, argparse._SubParsersAction):
                missing += [
                    f"{parser.prog} {c.dest}" for c in action._choices_actions if not c.help
                ]
                continue
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{parser.prog} {'/'.join(action.option_strings) or action.dest}")
    assert missing == []
    assert len(_parsers(root)) >= 9  # every command was walked
