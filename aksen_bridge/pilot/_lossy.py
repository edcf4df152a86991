"""Stop-and-go on a lossy link: when reports come far apart, the robot moves only in short
bursts that the latest report justifies and stands still until the next one arrives.

On a clean link a decision is corrected 20 ms later; at 3 % byte damage an 18-byte report
survives about one time in three, and a decision held until the next report that does arrive
drives the robot 60 ms on average, 200 ms and more now and then, on what it saw once: it
overshoots after turns and swings across the line. Scaling the speed down does not help a
pivot (other wheel ratios past the dead band, another path). A burst keeps the wheel
speeds, so the path is the one a clean link gives, only the pauses differ: every moving
decision carries ``burst_ms``, the drive stops the motors that long after it unless a newer
decision came first, and the pilot's clock does not count the time the robot stood (so a blind
time, a debounce or a search still means the same distance or angle).

Only when the report rate is low, measured on the reports' board times (never on a clean
wire): on above ``on_gap_ms`` of mean board time between reports, off again below
``off_gap_ms``.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["LossyConfig", "StopAndGo"]


class LossyConfig(BaseModel):
    """When stop-and-go switches on and how far a burst goes. Board milliseconds."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    enabled: bool = True
    # Mean board time between the reports that arrive: 20 ms on a clean link at the default
    # period, about 29 ms at 1 % drops + 1 % corruption each way, 60 ms at 3 %.
    on_gap_ms: float = Field(default=40.0, gt=0)
    off_gap_ms: float = Field(default=32.0, gt=0)
    # How long a moving decision drives before the motors stop, unless a newer one comes:
    # 8 mm at full speed (0.2 m/s), about what a clean link moves the robot between a
    # reading and the correction it causes.
    burst_ms: int = Field(default=40, ge=1)
    # A quarter turn on a lossy link (profiles whose turns are arcs on the move): drive on
    # this long (motion time, at the approach speed) so the axle, not the sensor row, is over
    # the crossing, then spin on the spot, which meets the new line from wherever the robot
    # stopped. An arc begun from a standstill reaches the new line only with the momentum a
    # clean link gives it.
    turn_advance_ms: int = Field(default=420, ge=0)
    # A turnaround's blind spin on a lossy link, at least (motion time): 700 ms at full spin
    # speed (191 degrees/s) is 134 degrees, halfway between the side line and the line behind.
    uturn_blind_ms: int = Field(default=700, ge=0)
    # A quarter turn's blind spin on a lossy link, at most: the first line the middle sensor
    # meets after leaving the old one is the new one, and a burst moves the wheels only about
    # as long as the pilot counts (a stop or a start lost on the wire): 150 ms at full spin
    # is 29 degrees, the new line 90 away.
    spin_blind_ms: int = Field(default=150, ge=0)

    @model_validator(mode="after")
    def _check(self) -> LossyConfig:
        if self.off_gap_ms > self.on_gap_ms:
            raise ValueError(
                f"lossy.off_gap_ms ({self.off_gap_ms}) must not be above "
                f"lossy.on_gap_ms ({self.on_gap_ms})"
            )
        return self


@dataclass(slots=True)
class StopAndGo:
    """Whether the robot drives in bursts, and how much of a report gap it stood still."""

    config: LossyConfig
    active: bool = False
    _burst_ms: int | None = None  # the last decision's burst; None: it held until the next
    switched: int = 0  # times it switched on, for the run's figures

    def observe(self, mean_gap_ms: float) -> None:
        """Take the mean board time between reports; switch on or off with hysteresis."""
        c = self.config
        if not c.enabled:
            return
        if not self.active and mean_gap_ms > c.on_gap_ms:
            self.active = True
            self.switched += 1
        elif self.active and mean_gap_ms < c.off_gap_ms:
            self.active = False

    def stood_ms(self, gap_ms: int) -> int:
        """Of the ``gap_ms`` since the last report, the time the robot stood after its burst
        (not counted on the pilot's clock)."""
        burst = self._burst_ms
        return 0 if burst is None else max(0, gap_ms - burst)

    def burst(self, moving: bool) -> int | None:
        """The burst for this cycle's decision: None unless active; 0 for a stop, which the
        drive repeats as it does a burst's end (a stop lost on the wire would leave the robot
        running on the last burst until the next report)."""
        self._burst_ms = self.config.burst_ms if self.active and moving else None
        if self.active and not moving:
            return 0
        return self._burst_ms
