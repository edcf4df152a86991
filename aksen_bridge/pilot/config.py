"""The pilot's settings: the seed's speeds and timings as defaults, plus the gains and bounds of
the ``smooth`` profile.

Plain pydantic models (no settings source of their own) so they nest under the robot
configuration as ``pilot:`` and load from a file or the environment there. Channels, the black
and lamp thresholds and the claw angles are the robot's wiring (``aksen_bridge.wiring.Wiring``),
shared with the emulator and given to the Pilot beside this.
"""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ._lossy import LossyConfig

__all__ = ["BRISK", "LossyConfig", "PilotConfig", "Profile", "SmoothConfig"]

_FROZEN = ConfigDict(frozen=True, extra="forbid")


class Profile(StrEnum):
    """``seed``: the seed's bang-bang control, faithfully. ``smooth``: proportional steering,
    slowing for crossings and turns, recovery when the line is lost. ``brisk``: the smooth
    profile's steering and recovery driven as close to the physical limit as the sensors allow
    (full speed throughout, pivot turns begun the moment the crossing is seen, claw stops as
    long as the servo needs)."""

    SEED = "seed"
    SMOOTH = "smooth"
    BRISK = "brisk"


class SmoothConfig(BaseModel):
    """Gains and bounds of the ``smooth`` profile. Speeds are motor units (0..10); times are
    board milliseconds. The timed values (advance, blind spins) are tuned for the emulator's
    default robot (sensor row 8 cm ahead of the axle, 12 cm track, 0.2 m/s at PWM 10, dead band
    2): a robot of other proportions needs them measured again (docs/pilot.md)."""

    model_config = _FROZEN

    # Below ``white`` a reading counts as floor; the darkness of a sensor is how far it is above.
    white: int = Field(default=60, ge=0, le=254)
    # The line counts as seen while the darkest of the three line sensors reads at least this.
    seen: int = Field(default=110, ge=1, le=255)
    cruise_speed: int = Field(default=10, ge=1, le=10)
    approach_speed: int = Field(default=8, ge=1, le=10)
    turn_speed: int = Field(default=8, ge=1, le=10)
    # Steering in motor units per unit of line position (-1 = under the left sensor, +1 right).
    kp: float = Field(default=7.0, ge=0)
    kd: float = Field(default=1.0, ge=0, description="motor units per unit position per 100 ms")
    # After a turn, follow at approach speed this long before cruising again.
    settle_ms: int = Field(default=250, ge=0)
    # Slow down once this fraction of the usual crossing-to-crossing time has passed when the
    # coming crossing ends in a turn, a turnaround or a claw action.
    approach_fraction: float = Field(default=0.7, ge=0, le=1)
    # Drive on past the crossing before spinning, so the axle, not the sensor row, is over it.
    turn_advance_ms: int = Field(default=560, ge=0)
    # Spin this long before watching for the new line, so the line being left is not taken.
    spin_blind_ms: int = Field(default=350, ge=0)
    turn_timeout_ms: int = Field(default=4000, ge=100)
    # A turnaround backs off first so the spin circle of the sensor row clears the crossing line
    # (or the station wall), then spins until the middle sensor meets the line behind.
    uturn_backoff_ms: int = Field(default=300, ge=0)
    uturn_blind_ms: int = Field(default=700, ge=0)
    # Line lost: keep going this long (noise, a gap), then spin toward the side the line was last
    # seen for search_ms, then sweep back the other way for twice that, then give up.
    lost_grace_ms: int = Field(default=80, ge=0)
    search_speed: int = Field(default=4, ge=1, le=10)
    search_ms: int = Field(default=1500, ge=100)
    # Reports that come further apart than this (board time, averaged) mean a lossy link: the
    # follow then slows in proportion, so the robot moves no further between two readings than
    # it would at cruise speed with this interval. Timed advances keep their speed (they
    # measure a distance by time).
    sensing_gap_ms: int = Field(default=30, ge=1)
    min_lossy_speed: int = Field(default=5, ge=1, le=10)
    # Quarter turns as arcs begun where the crossing is seen (outer wheel at ``turn_speed``,
    # inner at ``arc_inner_speed``; at or below the dead band a pivot on the standing wheel),
    # instead of an advance and a spin on the spot.
    arc_turns: bool = False
    arc_inner_speed: int = Field(default=0, ge=-10, le=10)
    # A turnaround that stands after a G (at a station wall, on the depot's crossing) before a
    # quarter turn: back straight out until the axle is over the crossing behind
    # (``reverse_after_edge_ms`` after the row crossed the crossing it stopped at or past, or
    # ``reverse_fallback_ms`` from the start without that edge) and spin the quarter turn the
    # other way there, blind ``reverse_spin_blind_ms``, instead of a half turn, a follow back
    # and the quarter turn.
    reverse_turnarounds: bool = False
    reverse_after_edge_ms: int = Field(default=1060, ge=0)
    reverse_fallback_ms: int = Field(default=1450, ge=0)
    reverse_spin_blind_ms: int = Field(default=350, ge=0)
    # Backing from the depot with the row still on its crossing: the wheels' lag from rest.
    reverse_lag_ms: int = Field(default=80, ge=0)
    # The timings of the reversed turnaround and the turnaround's blind spin hold for the
    # robot they were tuned on: ``cruise_segment_ms`` from crossing to crossing at cruise (the
    # emulated robot's 0.2 m/s) and ``reverse_edge_ms`` from the start of a back-up to the
    # row crossing the station's border line, of which ``reverse_edge_offset_ms`` is the
    # control loop's latency and the wheels' lag. A robot more than ``speed_tolerance`` faster
    # or slower (its learned segment time, or before it has one its first back-up's edge)
    # backs out and spins blind for that much less or more time, so it covers the same
    # distance and angle (docs/pilot.md, brisk).
    cruise_segment_ms: int | None = Field(default=None, gt=0)  # None: no such adaptation
    reverse_edge_ms: int = Field(default=400, gt=0)
    reverse_edge_offset_ms: int = Field(default=100, ge=0)
    speed_tolerance: float = Field(default=0.1, ge=0.0, le=0.5)
    # A back-up is driven blind, so the wheels' mismatch turns it: once ``trim_runs`` straight
    # runs have shown it, it is trimmed by what the follow's steering took off one wheel on
    # them, when that is more than ``trim_tolerance`` motor units. The emulated robot's 2 %
    # mismatch, which the timings were tuned with, is about 0.16 (learned as 0 to 0.30 from
    # three runs or more on the catalogue, up to 0.61 from one); 0.4 is about 5 %.
    trim_tolerance: float = Field(default=0.4, ge=0.0)
    trim_runs: int = Field(default=3, ge=1)
    # Before ``trim_runs`` straight runs: the mean over every forward follow's cycles at cruise
    # but its first ``early_trim_skip_ms`` (the heading a turn or the depot left is steered
    # out then, the same way on a course every time), once there are ``early_trim_cycles`` of
    # them, when it is more than ``early_trim_tolerance`` (about 12 % mismatch): the seed
    # course from A backs out of two stations before its first straight run, and a 20 %
    # weaker right wheel swung those back-ups off their line. The tuned robot learns -0.44 to
    # -0.85 there.
    early_trim_tolerance: float = Field(default=1.0, ge=0.0)
    early_trim_cycles: int = Field(default=25, ge=1)
    early_trim_skip_ms: int = Field(default=800, ge=0)
    # With ``cruise_segment_ms``: a follow on a clean link at cruise with the line in view that
    # has taken this many straight runs' time (``cruise_segment_ms`` as the robot's speed
    # adapts it) without its crossing, or into a station its wall, stops and fails: the robot
    # is blocked or lost. A cell takes at most 1.33 of it; the follow timeout stays for the
    # rest (a lossy link, a search for the line).
    blocked_after: float = Field(default=3.0, ge=1.5)
    # A turnaround's spin ends where the middle sensor meets the line behind, not once it is
    # under the row's middle: the wheels' reversal into the follow turns the robot on by
    # about 10 degrees, which brings it there by itself (as ``early`` for the quarter spin).
    uturn_early: bool = False
    # The early-ended spins (the quarter spin after a back-up, and with ``uturn_early`` the
    # turnaround) end where the line sensor leading the sweep meets the new line, not the
    # middle one: the wheels' lag carries the robot the rest of the way.
    spin_lead: bool = False
    # The G stop; None: the pilot's ``claw_stop_ms``.
    claw_stop_ms: int | None = Field(default=None, ge=0)


# The brisk profile's tuning: gentler steering than smooth's (kp 5, kd 0.5: at full speed
# through every turn the follow weaves less on the way onto the new line, 0.1 to 1 s a course,
# the harsh seeds unchanged), no slowing down anywhere (the robot stops by the station wall or
# within 3 cm past the depot's crossing from full speed), quarter turns about a point 2 cm
# inside the axle (outer wheel at full speed, the inner one at -6, backward) begun where the
# crossing is seen, a turnaround before a quarter turn backed out onto the crossing behind and
# others at full spin speed ended where the middle sensor meets the line behind, and a G stop
# of the servo's 30 degrees at about 0.15 s per 60: counted from the report that confirms the
# claw command, sampled after the board set the servo, and the wheels get the next SetMotors
# later still.
BRISK = SmoothConfig(
    kp=5.0,
    kd=0.5,
    approach_speed=10,
    turn_speed=10,
    settle_ms=0,
    turn_advance_ms=0,
    arc_turns=True,
    arc_inner_speed=-6,
    spin_blind_ms=300,
    uturn_backoff_ms=150,
    uturn_blind_ms=550,
    claw_stop_ms=75,
    reverse_turnarounds=True,
    cruise_segment_ms=1545,
    uturn_early=True,
    spin_lead=True,
)


class PilotConfig(BaseModel):
    """Everything the pilot needs besides the plan and the wiring. Defaults are the seed's."""

    model_config = _FROZEN

    profile: Profile = Profile.BRISK
    motor_speed: int = Field(default=10, ge=1, le=10, description="the seed's motorSpeed")
    crossing_debounce_ms: int = Field(default=500, ge=0)
    # Besides the time rule, a crossing counts only after both side sensors were seen on white
    # since the command's follow began: the same crossing never counts twice, however slow.
    crossing_edge: bool = True
    # The station's border crossing is taped (as in the emulator: every row and column line runs
    # border to border, the station's stub goes on to its wall). Driving in, the robot passes
    # it to reach the wall; backing out of a W, it passes it to reach the crossing behind.
    station_crossing: bool = True
    turn_blind_ms: int = Field(default=500, ge=0, description="turnCrossing's sleep(500)")
    claw_stop_ms: int = Field(default=1000, ge=0)
    # The host's control latency, a sensor reading to the motors it decides (at 9600 baud: the
    # report's 21 ms on the wire, the SetMotors' 10 ms back, the report period's sampling and
    # the wheels' answer). The seed profile, whose board reacted at once, takes it into
    # account where the seed's geometry needs it (docs/pilot.md); 0 is the seed verbatim.
    latency_ms: int = Field(default=70, ge=0, le=1000)
    # Safety net for both profiles: a command that runs longer than this fails the plan.
    command_timeout_ms: int = Field(default=30_000, ge=1000)
    # A follow that finds no crossing (nor the wall it drives to) within this long stops the
    # robot and fails: a segment takes about 1.5 s, the longest moving command of a delivered
    # run (3 % byte noise, the harsh setting, every profile) 5.8 s, and a robot that pushes
    # against a barrier, or follows the wrong line to one, finds none. Counted on the pilot's
    # clock, which stands with the robot (a hold, stop-and-go's stops): time with the motors on.
    follow_timeout_ms: int = Field(default=10_000, ge=1000)
    smooth: SmoothConfig = SmoothConfig()
    brisk: SmoothConfig = BRISK
    # Stop-and-go when reports come far apart (smooth and brisk; pilot/_lossy.py).
    lossy: LossyConfig = LossyConfig()

    @model_validator(mode="after")
    def _check(self) -> PilotConfig:
        for name in ("smooth", "brisk"):
            tuning: SmoothConfig = getattr(self, name)
            if tuning.seen <= tuning.white:
                raise ValueError(
                    f"{name}.seen ({tuning.seen}) must be above {name}.white ({tuning.white})"
                )
        return self

    @property
    def tuning(self) -> SmoothConfig:
        """The gains and bounds of the profile in use (the smooth ones for ``seed``, whose
        follow does not use them, but whose view of the line does)."""
        return self.brisk if self.profile is Profile.BRISK else self.smooth

    @property
    def stop_ms(self) -> int:
        """How long a G holds the motors stopped in this profile."""
        own = self.tuning.claw_stop_ms if self.profile is not Profile.SEED else None
        return self.claw_stop_ms if own is None else own
