"""Thresholds from sampled readings: where to put the black threshold, the counters'
hysteresis and the lamp threshold so that every sample is read right, and by how much.

Pure: readings in, proposals out. The margin is how many counts the worst sample may drift
toward the threshold and still be read right (0: one count more and it is misread; negative:
the samples overlap and no threshold separates them).
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = [
    "LampProposal",
    "LineProposal",
    "NoThreshold",
    "Spread",
    "propose_lamp",
    "propose_line",
]

# Below this margin the proposal stands, but the user is told the sensors are marginal.
SMALL_MARGIN = 15


class NoThreshold(Exception):
    """The two sets of samples overlap: no threshold reads both right. Says by how much."""


@dataclass(frozen=True, slots=True)
class Spread:
    """One sensor's readings in one step."""

    name: str
    low: int
    high: int
    mean: float

    @classmethod
    def of(cls, name: str, values: Sequence[int]) -> Spread:
        if not values:
            raise ValueError(f"no readings of {name}")
        return cls(name, min(values), max(values), statistics.fmean(values))

    def __str__(self) -> str:
        return f"{self.name} {self.low}..{self.high}"


@dataclass(frozen=True, slots=True)
class _Split:
    threshold: int  # readings <= threshold are the low class, > threshold the high class
    margin: int


def _split(low_max: int, high_min: int) -> _Split:
    threshold = (low_max + high_min) // 2
    return _Split(threshold, min(threshold - low_max, high_min - threshold - 1))


@dataclass(frozen=True, slots=True)
class LineProposal:
    """``Wiring.black_threshold`` and ``counter_hysteresis`` for the line and crossing sensors
    (they share one threshold, as in the seed)."""

    black_threshold: int
    counter_hysteresis: int
    margin: int
    white: tuple[Spread, ...]
    black: tuple[Spread, ...]

    @property
    def small(self) -> bool:
        return self.margin < SMALL_MARGIN


def propose_line(
    white: Mapping[str, Sequence[int]], black: Mapping[str, Sequence[int]]
) -> LineProposal:
    """The threshold midway between the brightest black and the darkest white sample of all
    sensors (a reading above it is black); NoThreshold when they overlap."""
    whites = tuple(Spread.of(name, values) for name, values in white.items())
    blacks = tuple(Spread.of(name, values) for name, values in black.items())
    darkest_white = max(whites, key=lambda s: s.high)
    brightest_black = min(blacks, key=lambda s: s.low)
    if brightest_black.low <= darkest_white.high:
        overlap = darkest_white.high - brightest_black.low
        raise NoThreshold(
            f"no black threshold separates white and black: white reads up to "
            f"{darkest_white.high} ({darkest_white.name}), black down to {brightest_black.low} "
            f"({brightest_black.name}), an overlap of {overlap} counts (margin "
            f"{(brightest_black.low - darkest_white.high - 1) // 2}): check that the sensors "
            "sat flat over the tape and the floor, and their height"
        )
    split = _split(darkest_white.high, brightest_black.low)
    # The counters re-arm once a reading falls hysteresis below the threshold: halfway down to
    # the darkest white, so a white floor always re-arms them and edge noise does not.
    hysteresis = (split.threshold - darkest_white.high) // 2
    return LineProposal(split.threshold, hysteresis, split.margin, whites, blacks)


@dataclass(frozen=True, slots=True)
class LampProposal:
    """``Wiring.light_threshold`` and ``lamp_reads_low`` for the light sensor."""

    light_threshold: int
    lamp_reads_low: bool
    margin: int
    off: Spread
    on: Spread

    @property
    def small(self) -> bool:
        return self.margin < SMALL_MARGIN


def propose_lamp(off: Sequence[int], on: Sequence[int]) -> LampProposal:
    """The threshold midway between the lamp-off and the lamp-on samples, and which way the
    lit lamp moves the reading (``Wiring.lamp_seen``); NoThreshold when they overlap."""
    dark, lit = Spread.of("lamp off", off), Spread.of("lamp on", on)
    reads_low = lit.mean < dark.mean
    low, high = (lit, dark) if reads_low else (dark, lit)
    if high.low <= low.high:
        raise NoThreshold(
            f"no light threshold tells the lamp apart: lamp off reads {dark.low}..{dark.high}, "
            f"lamp on {lit.low}..{lit.high}, an overlap of {low.high - high.low} counts "
            f"(margin {(high.low - low.high - 1) // 2}): is the lamp in front of the light "
            "sensor, and the sensor shaded from the room?"
        )
    split = _split(low.high, high.low)
    # lamp_seen is "reading < threshold" when the lamp reads low: one up, so the lit samples
    # (<= split.threshold) are below it and the dark ones (> split.threshold) are not.
    threshold = split.threshold + 1 if reads_low else split.threshold
    return LampProposal(threshold, reads_low, split.margin, dark, lit)
