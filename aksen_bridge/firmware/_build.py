"""Finding the tools and building firmware_stub/ with its Makefile."""

from __future__ import annotations

import fcntl
import shutil
import subprocess
from collections.abc import Mapping
from pathlib import Path

__all__ = ["FIRMWARE_DIR", "STANDIN_IMAGE", "ToolMissingError", "build", "require_tool"]

FIRMWARE_DIR = Path(__file__).resolve().parents[2] / "firmware_stub"
# The AkSen link check against the stand-in library: named so that nobody flashes it.
STANDIN_IMAGE = FIRMWARE_DIR / "build" / "aksen-standin" / "standin-linkcheck-do-not-flash.ihx"

# What each target needs beyond make; named in the error when absent. "aksen" is the image to
# flash and needs AKSEN_LIB (the real library); "aksen-standin" links the same code without it.
_TARGET_TOOLS = {
    "host": ("gcc",),
    "aksen": ("sdcc", "python3"),
    "aksen-standin": ("sdcc", "python3"),
    "ucsim": ("sdcc",),
}


class ToolMissingError(FileNotFoundError):
    """A program the firmware needs (``make``, ``gcc``, ``sdcc``, ``s51``) is not installed."""

    def __init__(self, tool: str, why: str) -> None:
        super().__init__(
            f"'{tool}' not found on PATH: {why} (Debian: apt-get install {_deb(tool)})"
        )
        self.tool = tool


def _deb(tool: str) -> str:
    return {"s51": "sdcc-ucsim", "make": "make", "gcc": "gcc"}.get(tool, tool)


def require_tool(tool: str, why: str) -> str:
    """The path of ``tool``, or ToolMissingError naming it."""
    path = shutil.which(tool)
    if path is None:
        raise ToolMissingError(tool, why)
    return path


def build(target: str, variables: Mapping[str, str] | None = None) -> Path:
    """Run ``make -C firmware_stub <target>`` (host, ucsim, aksen-standin, or aksen with
    ``variables={"AKSEN_LIB": ...}``); returns the build dir."""
    if target not in _TARGET_TOOLS:
        known = ", ".join(_TARGET_TOOLS)
        raise ValueError(f"unknown firmware target {target!r}; expected one of {known}")
    make = require_tool("make", f"building the {target} firmware")
    for tool in _TARGET_TOOLS[target]:
        require_tool(tool, f"building the {target} firmware")
    root = FIRMWARE_DIR / (variables or {}).get("BUILD", "build")
    root.mkdir(parents=True, exist_ok=True)
    # Two processes making one tree at once (two test workers, or a run beside a test) would
    # write the same objects together and link a torn image; the second waits, then finds the
    # targets up to date.
    with (root / ".make.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        result = subprocess.run(
            [make, "-C", str(FIRMWARE_DIR), "--no-print-directory", target]
            + [f"{name}={value}" for name, value in (variables or {}).items()],
            capture_output=True,
            text=True,
            check=False,
        )
    if result.returncode != 0:
        raise RuntimeError(f"make {target} failed:\n{result.stdout}\n{result.stderr}")
    return root / target
