"""The planner's cost model: seconds per manoeuvre, part of the robot configuration."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["CostModel"]


class CostModel(BaseModel):
    """Seconds the robot needs per manoeuvre; the planner's ``fast`` strategy minimises their sum.

    The defaults are estimates for the seed's robot, to be replaced by measured figures. How each
    command is charged (the ``W`` combinations in particular) is spelled out in docs/planner.md.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    segment_s: float = Field(default=2.0, gt=0, description="follow the line to the next crossing")
    turn_s: float = Field(default=1.0, ge=0, description="a quarter turn on a crossing")
    turnaround_s: float = Field(
        default=2.5, ge=0, description="W: drive backward onto the crossing just left"
    )
    claw_s: float = Field(default=1.0, ge=0, description="G: stop and open or close the claw")
