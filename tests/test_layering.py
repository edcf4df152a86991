"""Data flows one way through the layers: a module never imports from a layer above it."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "aksen_bridge"

# layer -> project modules it must never import (directly).
FORBIDDEN: dict[str, set[str]] = {
    "protocol": {"*"},
    "transport": {"link", "board", "pilot", "planner", "emulator", "service", "cli"},
    "planner": {"link", "board", "pilot", "emulator", "service", "cli", "protocol", "transport"},
    "emulator": {"link", "board", "pilot", "planner", "service", "cli"},
    "link": {"board", "pilot", "planner", "emulator", "service", "cli", "courses"},
    "pilot": {"link", "board", "emulator", "service", "cli", "transport"},
    "courses": {"link", "board", "pilot", "emulator", "service", "cli", "protocol"},
}


def _imports(path: Path, package: str) -> set[str]:
    """Top-level project modules that ``path`` imports (absolute or relative)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel = path.relative_to(PACKAGE.parent).with_suffix("").parts
    found: set[str] = set()
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = rel[: len(rel) - node.level]
                names = [".".join((*base, node.module or ""))]
            else:
                names = [node.module or ""]
        for name in names:
            parts = name.strip(".").split(".")
            if parts[0] == "aksen_bridge" and len(parts) > 1 and parts[1] != package:
                found.add(parts[1])
    return found


def _modules(layer: str) -> list[Path]:
    single = PACKAGE / f"{layer}.py"
    return [single] if single.exists() else sorted((PACKAGE / layer).rglob("*.py"))


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_layer_imports_nothing_from_above(layer: str) -> None:
    files = _modules(layer)
    if not files:
        pytest.fail(f"layer {layer!r} has no modules")  # a rename must update this table
    for path in files:
        bad = _imports(path, layer)
        if "*" not in FORBIDDEN[layer]:
            bad &= FORBIDDEN[layer]
        bad.discard("__init__")
        assert not bad, f"{path.relative_to(PACKAGE.parent)} imports {sorted(bad)}"


def test_protocol_imports_only_the_standard_library() -> None:
    for path in _modules("protocol"):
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
