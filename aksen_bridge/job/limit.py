"""The physical limit of a job on the emulator: the pilot's bound (pilot.mission_bound) with
the kinematics of the emulated robot and course, beside the mission time it bounds."""

from __future__ import annotations

from ..emulator import Scenario
from ..pilot import SERVO_DEG_PER_S, Kinematics, mission_bound

__all__ = ["kinematics", "limit_fields"]


def kinematics(scenario: Scenario) -> Kinematics:
    """What the bound needs, read off the scenario's robot, layout and wiring."""
    robot, layout, wiring = scenario.robot, scenario.layout, scenario.wiring
    line_sensor_span = max(abs(robot.sensor_y[1]), abs(robot.sensor_y[3]))
    reach = layout.line_width / 2 + robot.sensor_radius
    return Kinematics(
        max_speed=robot.max_speed,
        track=robot.track,
        lag_s=robot.motor_tau_ms / 1000,
        spacing=layout.spacing,
        lead=robot.sensor_x + reach,
        band=line_sensor_span + reach,
        wall_offset=layout.station_stub - robot.claw_reach,
        claw_s=abs(wiring.claw_open_deg - wiring.claw_closed_deg) / SERVO_DEG_PER_S,
    )


def limit_fields(commands: str, scenario: Scenario, mission_ms: int | None) -> dict[str, object]:
    """The JobResult fields of the limit: the bound, its parts and the ratio."""
    bound = mission_bound(commands, kinematics(scenario))
    mission_s = None if mission_ms is None else mission_ms / 1000
    ratio = round(mission_s / bound.total_s, 3) if mission_s is not None and bound.total_s else None
    return {
        "mission_time_s": mission_s,
        "bound": bound.to_dict(),
        "bound_s": round(bound.total_s, 3),
        "time_over_bound": ratio,
    }
