"""Sizes of an SDCC build from its .mem file: the figures the AkSen budget is checked against."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["CODE_BUDGET", "MIN_STACK", "XDATA_BUDGET", "BuildSizes", "read_sizes"]

CODE_BUDGET = 8192  # bytes of code memory
MIN_STACK = 64  # bytes of internal RAM left for the stack
XDATA_BUDGET = 512  # bytes of external RAM


@dataclass(frozen=True, slots=True)
class BuildSizes:
    code: int
    xdata: int
    stack_free: int  # internal RAM bytes from the stack start to the top
    iram_used: int  # internal RAM below the stack (registers, direct data, bits)

    def over_budget(self) -> list[str]:
        """What breaks the AkSen budget, in words; empty when the build fits."""
        problems = []
        if self.code > CODE_BUDGET:
            problems.append(f"code {self.code} > {CODE_BUDGET} bytes")
        if self.stack_free < MIN_STACK:
            problems.append(f"stack {self.stack_free} < {MIN_STACK} bytes")
        if self.xdata > XDATA_BUDGET:
            problems.append(f"xdata {self.xdata} > {XDATA_BUDGET} bytes")
        return problems


def read_sizes(mem_file: Path) -> BuildSizes:
    """Parse SDCC's ``<name>.mem`` (the linker's memory summary)."""
    text = mem_file.read_text(encoding="ascii", errors="replace")
    code = re.search(r"ROM/EPROM/FLASH\s+\S+\s+\S+\s+(\d+)", text)
    xdata = re.search(r"EXTERNAL RAM\s+\S+\s+\S+\s+(\d+)", text)
    stack = re.search(r"Stack starts at: 0x([0-9a-fA-F]+).*?with (\d+) bytes available", text)
    if code is None or stack is None:
        raise ValueError(f"{mem_file} does not look like an SDCC memory summary")
    return BuildSizes(
        code=int(code.group(1)),
        xdata=int(xdata.group(1)) if xdata else 0,
        stack_free=int(stack.group(2)),
        iram_used=int(stack.group(1), 16),
    )
