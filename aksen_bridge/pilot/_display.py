"""The two 16-character LCD rows the pilot shows: the seed's start screen (figure 20: track,
start position, lamp, arm switch), the plan (DIP 1, the seed's printPlan) and progress."""

from __future__ import annotations

from ..protocol import LCD_COLUMNS

__all__ = ["Rows", "done_rows", "driving_rows", "failed_rows", "plan_rows", "start_rows"]

Rows = tuple[str, str]


def _row(text: str) -> str:
    # Padded to the full width so a shorter text overwrites what was there; anything the LCD
    # cannot show becomes '?'.
    clean = "".join(c if " " <= c <= "~" else "?" for c in text)
    return f"{clean:<{LCD_COLUMNS}.{LCD_COLUMNS}}"


def start_rows(track: str, start: str, lamp: bool, armed: bool) -> Rows:
    return (
        _row(f"{track[:8]:<8} Start {start}"),
        _row(f"Lamp:{'on' if lamp else 'off':<3} Arm:{'on' if armed else 'off'}"),
    )


def plan_rows(plan: str, index: int = 0) -> Rows:
    """The plan from ``index`` on, over both rows (the seed's printPlan(plan, i))."""
    rest = plan[index:] or "(empty plan)"
    return _row(rest[:LCD_COLUMNS]), _row(rest[LCD_COLUMNS : 2 * LCD_COLUMNS])


def driving_rows(index: int, total: int, letter: str, step: str) -> Rows:
    return _row(f"Cmd {index + 1}/{total} {letter}"), _row(step)


def done_rows(total: int) -> Rows:
    return _row("Plan done"), _row(f"{total} commands")


def failed_rows(reason: str) -> Rows:
    return _row("FAILED"), _row(reason)
