"""The AkSen build compiles with SDCC against the stand-in library's headers, links against its
empty calls (make aksen-standin), and fits its budget: code <= 8 KB, >= 64 bytes of stack,
xdata <= 512 bytes."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from aksen_bridge.firmware import (
    FIRMWARE_DIR,
    STANDIN_IMAGE,
    ToolMissingError,
    UcsimProcess,
    build,
    read_sizes,
    require_tool,
)
from aksen_bridge.firmware.sizes import CODE_BUDGET, MIN_STACK, XDATA_BUDGET

pytestmark = [pytest.mark.needs_sdcc, pytest.mark.parallel_safe]


def test_aksen_build_fits_the_budget() -> None:
    build("aksen-standin")
    sizes = read_sizes(STANDIN_IMAGE.with_suffix(".mem"))
    assert sizes.over_budget() == [], sizes
    assert 1000 < sizes.code <= CODE_BUDGET
    assert sizes.stack_free >= MIN_STACK
    assert 0 < sizes.xdata <= XDATA_BUDGET
    # It linked the stub's entry point and the library calls (stand-ins here).
    linked = STANDIN_IMAGE.with_suffix(".map").read_text(encoding="ascii", errors="replace")
    for symbol in ("_AksenMain", "_serial_isr", "_motor_pwm", "_akt_time", "_core_step"):
        assert symbol in linked


def test_core_is_c89_for_gcc_too() -> None:
    gcc = require_tool("gcc", "checking the core as C89")
    sources = sorted(str(p) for p in (FIRMWARE_DIR / "src").glob("*.c"))
    result = subprocess.run(
        [gcc, "-std=c89", "-pedantic", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", *sources],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr


def test_missing_tool_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    real_which = shutil.which

    def which(name: str) -> str | None:
        return None if name in ("sdcc", "s51") else real_which(name)

    monkeypatch.setattr(shutil, "which", which)
    with pytest.raises(ToolMissingError, match="'sdcc' not found") as info:
        build("aksen-standin")
    assert info.value.tool == "sdcc"
    with pytest.raises(ToolMissingError, match=r"'s51' not found.*sdcc-ucsim"):
        UcsimProcess().start()
