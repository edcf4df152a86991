"""Link settings (pydantic): timing of handshake, retransmits, loss detection and reconnects."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from ..protocol.host import HostSettings

__all__ = ["LinkSettings"]


class LinkSettings(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")  # a typo is an error, not a default

    baudrate: int = Field(default=9600, gt=0)
    handshake_retry_s: float = Field(default=0.1, gt=0, description="first handshake retry")
    handshake_retry_max_s: float = Field(
        default=0.25, gt=0, description="handshake retries double up to this"
    )
    handshake_timeout_s: float = Field(default=5.0, gt=0)
    rto_floor_s: float = Field(default=0.025, gt=0)
    rto_ceiling_s: float = Field(default=1.0, gt=0)
    lost_after_s: float = Field(default=1.0, gt=0, description="no frame while reports run")
    window: int = Field(default=16, ge=1, lt=128, description="unacknowledged frames at most")
    max_command_age_ms: int = Field(
        default=100, ge=1, le=32767, description="a SetMotors older than this is not applied"
    )
    max_report_age_ms: int = Field(
        default=80,
        ge=1,
        le=32767,
        description="a report older than this when the control loop takes it stops the motors",
    )
    keepalive_s: float = Field(default=0.1, gt=0, description="Ping when idle, reports off")
    give_up_s: float = Field(default=10.0, gt=0, description="board gone this long: the end")
    estop_resend_s: float = Field(default=0.03, gt=0)
    setpoint_repeat_s: float = Field(
        default=0.03, ge=0, description="a setpoint with no newer one this long is sent again"
    )
    reconnect: bool = True
    reconnect_initial_s: float = Field(default=0.1, gt=0)
    reconnect_max_s: float = Field(default=2.0, gt=0)
    stats_interval_s: float = Field(default=1.0, gt=0)

    def host_settings(self) -> HostSettings:
        return HostSettings(
            baudrate=self.baudrate,
            window=self.window,
            max_command_age_ms=self.max_command_age_ms,
            handshake_retry_s=self.handshake_retry_s,
            handshake_retry_max_s=self.handshake_retry_max_s,
            handshake_timeout_s=self.handshake_timeout_s,
            rto_floor_s=self.rto_floor_s,
            rto_ceiling_s=self.rto_ceiling_s,
            lost_after_s=self.lost_after_s,
            keepalive_s=self.keepalive_s,
            give_up_s=self.give_up_s,
            estop_resend_s=self.estop_resend_s,
            setpoint_repeat_s=self.setpoint_repeat_s,
        )
