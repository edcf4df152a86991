"""Data flows one way through the layers: a module imports only from layers below its own.

Every top-level module and package of aksen_bridge/ has a rank in RANKS; a module without one
fails, so a new room must be placed on purpose. An import is allowed only into a strictly lower
rank (peers of one rank stay independent of each other). Every import form is resolved:
``import aksen_bridge.x``, ``from aksen_bridge import x``, ``from aksen_bridge.x import y``,
relative ``from ..x import y`` and ``from .. import x``, at module level or inside a function.
docs/architecture.md draws the same table.
"""

from __future__ import annotations

import ast
import shutil
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel_safe

PACKAGE = Path(__file__).resolve().parent.parent / "aksen_bridge"

# rank -> the rooms on it. Lower ranks know nothing of higher ones.
LAYERS: dict[int, tuple[str, ...]] = {
    -1: ("_compiled",),  # the compiled build's loader: the package's __init__ runs it
    0: ("__init__", "protocol", "courses", "wiring"),  # pure data and rules, no I/O
    # bytes in and out; plans; building the C stub; the run record's format
    1: ("transport", "planner", "firmware", "record"),
    2: ("link", "pilot"),  # frames <-> reports and commands; reports -> decisions
    3: ("board", "config", "emulator"),  # the typed API; all settings; the emulated robot
    4: ("job", "testing", "table"),  # a whole delivery; the test doubles; the tools at the table
    5: ("service", "usage"),  # the HTTP and WebSocket service; a user's mistakes, caught early
    6: ("benchmarks",),  # the figures, the service's among them
    7: ("cli",),  # the one command line
}
RANKS = {room: rank for rank, rooms in LAYERS.items() for room in rooms}
# Rooms for tests only: no room of the product imports them, whatever its rank.
TEST_ONLY = frozenset({"testing"})


def _room(parts: tuple[str, ...]) -> str:
    """The top-level room of a module path inside the package (('job', 'drive') -> 'job')."""
    return parts[0].removesuffix(".py") if parts else "__init__"


def _targets(
    node: ast.Import | ast.ImportFrom, module: tuple[str, ...], is_package: bool
) -> set[str]:
    """The aksen_bridge rooms an import statement reaches, in every form."""
    if isinstance(node, ast.Import):
        dotted = [alias.name.split(".") for alias in node.names]
    else:
        if node.level:
            # The package the statement is in: the module's own for an __init__, else its parent.
            here = list(module if is_package else module[:-1])
            base = here[: len(here) - (node.level - 1)]
            head = base + (node.module.split(".") if node.module else [])
        else:
            head = (node.module or "").split(".")
        # "from aksen_bridge import board" names a room in its alias, not in its module.
        dotted = [head] + [[*head, alias.name] for alias in node.names]
    rooms = set()
    for parts in dotted:
        if len(parts) >= 2 and parts[0] == "aksen_bridge":
            rooms.add(parts[1])
    return rooms


def _private_of_another_room(
    node: ast.Import | ast.ImportFrom, module: tuple[str, ...], is_package: bool, room: str
) -> str | None:
    """A private ``_x`` module of another room that the statement imports, if any: rooms use
    each other's package exports only."""
    if isinstance(node, ast.Import):
        names = [alias.name.split(".") for alias in node.names]
    else:
        if node.level:
            here = list(module if is_package else module[:-1])
            head = here[: len(here) - (node.level - 1)] + (
                node.module.split(".") if node.module else []
            )
        else:
            head = (node.module or "").split(".")
        names = [head] + [[*head, alias.name] for alias in node.names]
    for parts in names:
        inner = parts[2:] if len(parts) > 2 and parts[0] == "aksen_bridge" else []
        if parts[1:2] != [room] and any(p.startswith("_") and p != "__init__" for p in inner):
            return ".".join(parts)
    return None


def violations(package: Path) -> list[str]:
    """Every backward or sideways import and every module without a rank, as messages."""
    found: list[str] = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package.parent).with_suffix("").parts  # ('aksen_bridge', ...)
        inside = rel[1:]
        room = _room(inside)
        if room not in RANKS:
            found.append(f"{path.relative_to(package.parent)}: room {room!r} has no rank")
            continue
        is_package = path.name == "__init__.py"
        module = rel[:-1] if is_package else rel
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            private = _private_of_another_room(node, module, is_package, room)
            if private:
                found.append(f"{path.relative_to(package.parent)}:{node.lineno}: imports {private}")
            for target in _targets(node, module, is_package):
                if target == room:
                    continue
                if target not in RANKS:
                    if (package / target).exists() or (package / f"{target}.py").exists():
                        found.append(
                            f"{path.relative_to(package.parent)}: imports unranked {target!r}"
                        )
                    continue
                if target in TEST_ONLY and room not in TEST_ONLY:
                    found.append(
                        f"{path.relative_to(package.parent)}:{node.lineno}: {room} imports the "
                        f"test-only {target}"
                    )
                elif RANKS[target] >= RANKS[room]:
                    found.append(
                        f"{path.relative_to(package.parent)}:{node.lineno}: {room} (rank "
                        f"{RANKS[room]}) imports {target} (rank {RANKS[target]})"
                    )
    return found


def test_every_import_goes_down_the_layers() -> None:
    assert violations(PACKAGE) == []


def test_every_room_of_the_package_has_a_rank() -> None:
    rooms = {p.name.removesuffix(".py") for p in PACKAGE.glob("*.py")}
    rooms |= {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert rooms - set(RANKS) == set()


PLANTED = [
    ("protocol/_board.py", "import aksen_bridge.board\n"),
    ("protocol/_board.py", "from aksen_bridge import board\n"),
    ("transport/base.py", "from aksen_bridge.link import Link\n"),
    ("link/link.py", "from ..job import run_on_board\n"),
    ("pilot/_pilot.py", "from .. import job\n"),
    ("board.py", "from . import cli\n"),
    ("wiring.py", "from .emulator import Scenario\n"),
    ("record/_writer.py", "from ..emulator import Scenario\n"),  # the format knows no world
    ("emulator/machine.py", "def late():\n    from ..board import Board\n    return Board\n"),
    ("link/link.py", "from ..pilot import Pilot\n"),  # a peer of the same rank
    ("job/drive.py", "from ..pilot._steps import Step\n"),  # a private module of another room
    ("cli.py", "from .testing import BoardDouble\n"),  # the product never uses a test double
    ("service/owner.py", "from ..benchmarks import run_benchmarks\n"),
]


@pytest.mark.parametrize(
    ("where", "line"), PLANTED, ids=[f"{w}: {text.strip()}" for w, text in PLANTED]
)
def test_a_planted_backward_import_is_caught(tmp_path: Path, where: str, line: str) -> None:
    copy = tmp_path / "aksen_bridge"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    target = copy / where
    target.write_text(target.read_text(encoding="utf-8") + "\n" + line, encoding="utf-8")
    found = violations(copy)
    assert len(found) == 1, found
    assert found[0].startswith(f"aksen_bridge/{where}")


def test_a_module_without_a_rank_is_caught(tmp_path: Path) -> None:
    copy = tmp_path / "aksen_bridge"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    (copy / "gadget.py").write_text('"""A new room nobody placed."""\n', encoding="utf-8")
    assert violations(copy) == ["aksen_bridge/gadget.py: room 'gadget' has no rank"]


def test_protocol_imports_only_the_standard_library() -> None:
    for path in sorted((PACKAGE / "protocol").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                roots = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                roots = [(node.module or "").split(".")[0]]
            else:
                continue
            for root in roots:
                assert root in sys.stdlib_module_names, f"{path.name} imports {root}"
