"""Link settings (pydantic): timing of handshake, retransmits, loss detection and reconnects."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["LinkSettings"]


class LinkSettings(BaseModel):
    model_config = ConfigDict(frozen=True)

    baudrate: int = Field(default=9600, gt=0)
    handshake_retry_s: float = Field(default=0.25, gt=0)
    handshake_timeout_s: float = Field(default=5.0, gt=0)
    rto_floor_s: float = Field(default=0.025, gt=0)
    rto_ceiling_s: float = Field(default=1.0, gt=0)
    lost_after_s: float = Field(default=1.0, gt=0, description="no frame while reports run")
    reconnect: bool = True
    reconnect_initial_s: float = Field(default=0.1, gt=0)
    reconnect_max_s: float = Field(default=2.0, gt=0)
    window_bytes: int = Field(default=32, gt=0, description="default until Identify says")
    stats_interval_s: float = Field(default=1.0, gt=0)
