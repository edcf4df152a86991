"""How the robot is wired to the board: which channel is which sensor, actuator and switch.

Shared by the host pilot (which reads the reports) and the emulator (which fills them), so both
sides agree on the wiring by construction. Defaults are the seed robot's (docs: notes/domain.md).
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = ["Wiring"]


class Wiring(BaseModel):
    """Channels, ports and thresholds of one robot. All values are the seed's by default."""

    model_config = ConfigDict(frozen=True, extra="forbid")  # a typo is an error, not a default

    # Analog channels of the sensor row (left to right: cross_left, left, middle, right, light,
    # cross_right).
    line_left: int = Field(default=0, ge=0, le=15)
    line_middle: int = Field(default=2, ge=0, le=15)
    line_right: int = Field(default=4, ge=0, le=15)
    cross_left: int = Field(default=6, ge=0, le=15)
    cross_right: int = Field(default=8, ge=0, le=15)
    light: int = Field(default=10, ge=0, le=15)
    # A reading above this is black (the sensors read dark high).
    black_threshold: int = Field(default=140, ge=0, le=255)
    # The board's edge counters count a reading rising above black_threshold once, and again
    # only after every reading fell this far below it (noise at a line's edge is no new edge).
    counter_hysteresis: int = Field(default=40, ge=0, le=255)
    # The start lamp is seen when the light sensor crosses this threshold; with
    # ``lamp_reads_low`` (the seed's sensors) a reading *below* it means the lamp is on.
    light_threshold: int = Field(default=30, ge=0, le=255)
    lamp_reads_low: bool = True

    claw_button: int = Field(default=0, ge=0, le=7)  # digital input; 1 = pressed
    claw_servo: int = Field(default=0, ge=0, le=7)
    claw_open_deg: int = Field(default=40, ge=0, le=180)
    claw_closed_deg: int = Field(default=10, ge=0, le=180)

    motor_left: int = Field(default=0, ge=0, le=1)
    motor_right: int = Field(default=1, ge=0, le=1)

    dip_start_b: int = Field(default=0, ge=0, le=3)  # off = start A, on = start B
    dip_show_plan: int = Field(default=1, ge=0, le=3)
    dip_no_lamp: int = Field(default=2, ge=0, le=3)  # start without waiting for the lamp
    dip_arm: int = Field(default=3, ge=0, le=3)

    @model_validator(mode="after")
    def _two_motor_ports(self) -> Wiring:
        if self.motor_left == self.motor_right:
            raise ValueError(f"motor_left and motor_right are both port {self.motor_left}")
        return self

    @property
    def analog_channels(self) -> tuple[int, ...]:
        """The channels to ask the board to report, ascending (ConfigureReports wants that)."""
        return tuple(
            sorted(
                {
                    self.line_left,
                    self.line_middle,
                    self.line_right,
                    self.cross_left,
                    self.cross_right,
                    self.light,
                }
            )
        )

    def motor_ports(self, left: int, right: int) -> tuple[int, int]:
        """Wheel speeds as SetMotors wants them, (motor 0, motor 1): the wiring says which
        port drives which wheel, as the board (and the emulator) apply them by port."""
        ports = [0, 0]
        ports[self.motor_left] = left
        ports[self.motor_right] = right
        return ports[0], ports[1]

    def is_black(self, reading: int) -> bool:
        return reading > self.black_threshold

    def lamp_seen(self, reading: int) -> bool:
        if self.lamp_reads_low:
            return reading < self.light_threshold
        return reading > self.light_threshold

    def claw_is_open(self, angle: int) -> bool:
        """True when the servo is nearer the open angle than the closed one."""
        return abs(angle - self.claw_open_deg) < abs(angle - self.claw_closed_deg)
