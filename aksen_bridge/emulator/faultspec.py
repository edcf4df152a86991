"""A FaultPlan from one command-line string, the same for ``emulate --faults`` and ``run
--faults``::

    drop=0.01,corrupt=0.01,duplicate=0.001,delay=0.001,delay_ms=50,pull=30s:2s,reset=60s

Byte faults apply to both directions; ``pull=AT:FOR`` and ``reset=AT`` may repeat; durations
take ``s`` or ``ms`` (a bare number is milliseconds). A bad key or value is one FaultSpecError
whose message names it.
"""

from __future__ import annotations

import re

from pydantic import ValidationError

from .scenario import BoardReset, ByteFaults, CablePull, FaultPlan

__all__ = ["FaultSpecError", "parse_faults"]

_PROBABILITIES = ("drop", "corrupt", "duplicate", "delay")
_DURATION = re.compile(r"^(\d+(?:\.\d+)?)(ms|s)?$")


class FaultSpecError(ValueError):
    """A fault specification that does not parse; the message is one line."""


def _ms(text: str, key: str) -> int:
    m = _DURATION.match(text.strip())
    if m is None:
        raise FaultSpecError(f"--faults: {key}: {text!r} is not a duration (e.g. 30s, 500ms)")
    value = float(m.group(1)) * (1000.0 if m.group(2) == "s" else 1.0)
    return round(value)


def _probability(text: str, key: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaultSpecError(f"--faults: {key}: {text!r} is not a number") from None
    if not 0.0 <= value <= 1.0:
        raise FaultSpecError(f"--faults: {key}: {text} is not a probability in 0..1")
    return value


def parse_faults(spec: str) -> FaultPlan:
    """The FaultPlan that ``spec`` describes (empty string: no faults)."""
    byte: dict[str, float | int] = {}
    pulls: list[CablePull] = []
    resets: list[BoardReset] = []
    for item in (part.strip() for part in spec.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not value.strip():
            raise FaultSpecError(f"--faults: {item!r} is not KEY=VALUE")
        if key in _PROBABILITIES:
            byte[key] = _probability(value, key)
        elif key == "delay_ms":
            byte[key] = _ms(value, key)
        elif key == "pull":
            at, colon, length = value.partition(":")
            if not colon:
                raise FaultSpecError(f"--faults: pull: {value!r} is not AT:DURATION (e.g. 30s:2s)")
            duration = _ms(length, key)
            if duration <= 0:
                raise FaultSpecError(f"--faults: pull: the duration {length!r} must be > 0")
            pulls.append(CablePull(at_ms=_ms(at, key), duration_ms=duration))
        elif key == "reset":
            resets.append(BoardReset(at_ms=_ms(value, key)))
        else:
            known = ", ".join((*_PROBABILITIES, "delay_ms", "pull", "reset"))
            raise FaultSpecError(f"--faults: unknown key {key!r} (known: {known})")
    try:
        faults = ByteFaults(**byte)  # type: ignore[arg-type]
    except ValidationError as exc:  # pragma: no cover - the checks above come first
        raise FaultSpecError(f"--faults: {exc.errors()[0]['msg']}") from None
    return FaultPlan(
        to_board=faults, to_host=faults, cable_pulls=tuple(pulls), resets=tuple(resets)
    )
