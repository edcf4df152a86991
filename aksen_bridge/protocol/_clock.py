"""Board time: the 16-bit millisecond counter of the reports, unwrapped (docs/protocol.md 3.6)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["BoardClock"]

_MODULO = 1 << 16


@dataclass(slots=True)
class BoardClock:
    """Adds the step between two reports, taken modulo 65536, to a running count; exact while
    reports come more often than every 65.5 s (the longest period is 60 s)."""

    _last_raw: int | None = None
    _now: int = 0
    _rebase: bool = False

    def unwrap(self, raw_ms: int) -> int:
        if self._last_raw is None:
            self._now = raw_ms
        elif self._rebase:
            self._rebase = False  # the restarted counter carries on from where time was
        else:
            self._now += (raw_ms - self._last_raw) % _MODULO
        self._last_raw = raw_ms
        return self._now

    def rebase(self) -> None:
        """The board reset and its counter restarted at 0: the next report continues the count
        instead of jumping (a jump would fire every timer of the pilot at once)."""
        self._rebase = True
