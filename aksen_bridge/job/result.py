"""What a job reports at the end: one JSON object for ``run --json`` and the HTTP API."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["JobResult"]


@dataclass
class JobResult:
    """The outcome of one delivery job.

    ``delivered`` are station cells that got a pizza (the emulator's world says so; on the real
    robot, the stations whose drop ``G`` the pilot finished). ``missed`` are the reachable
    stations of the job that did not; ``unreachable`` the job's stations no plan can serve,
    apart, with the reason: ``success`` means every reachable one was delivered.

    On a real robot the host knows no world: ``sim_time_s`` and ``collisions`` are None there,
    and ``board_time_s`` (the board's clock over the drive) with ``wall_time_s`` are the times.
    """

    success: bool
    delivered: list[int]
    missed: list[int]
    unreachable: list[dict[str, Any]]
    collisions: list[dict[str, Any]] | None
    sim_time_s: float | None
    wall_time_s: float
    commands_done: int
    commands_total: int
    commands: str
    start: str | None
    profile: str
    strategy: str
    board: str  # "emulator (lockstep)", "emulator (real time, pty)", or the port
    board_time_s: float = 0.0
    failure: str | None = None
    events: list[dict[str, Any]] = field(default_factory=list)
    link: dict[str, Any] = field(default_factory=dict)
    cycle_cpu_us: dict[str, float] = field(default_factory=dict)
    # Control cycles whose report was too old to move the robot on (link max_report_age_ms):
    # the host fell behind, and the motors were stopped for that cycle.
    late_reports: int = 0
    # The emulated board's own account of the link (docs/reliability.md): frames it accepted
    # that the host never sent, frames applied twice, the oldest motor command it applied, the
    # e-stop latency and the faults injected. Empty on a real robot.
    audit: dict[str, Any] = field(default_factory=dict)
    # Board time from the start signal to the plan's end, the physical limit of the plan on
    # this robot (docs/pilot.md, "The physical limit": ``bound["total_s"]`` and where it comes
    # from) and the ratio of the two (>= 1: no pilot beats the bound). None without a bound
    # (a real robot, whose kinematics the host does not know) or without a mission.
    mission_time_s: float | None = None
    bound: dict[str, float | int] | None = None
    bound_s: float | None = None
    time_over_bound: float | None = None
    # Where the time over the bound went (job/limit.py, over_bound): per kind of command, or
    # of pair (a W with the command after it, a G with the one into it), how many, their
    # time, their share of the bound and the difference, the biggest first. None unless
    # the mission ran to the plan's end.
    over_bound: list[dict[str, Any]] | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def summary(self) -> str:
        """The human closing lines."""
        verdict = "success" if self.success else "FAILED"
        reachable = len(self.delivered) + len(self.missed)
        counted = "reachable stations" if self.unreachable else "stations"
        lines = [f"{verdict}: delivered {len(self.delivered)} of {reachable} {counted} "
                 f"{self.delivered}"]  # fmt: skip
        commands = f"commands {self.commands_done}/{self.commands_total}"
        if self.sim_time_s is None or self.collisions is None:
            lines.append(
                f"{commands}, board time {self.board_time_s:.1f} s, wall time "
                f"{self.wall_time_s:.1f} s (a real robot: delivered means the pilot finished "
                "the drop; collisions are not known)"
            )
        else:
            lines.append(
                f"{commands}, simulated time {self.sim_time_s:.1f} s, wall time "
                f"{self.wall_time_s:.1f} s, collisions {len(self.collisions)}"
            )
        if self.missed:
            lines.append(f"missed: {self.missed}")
        for item in self.unreachable:
            lines.append(f"unreachable (not counted): {item['station']}: {item['reason']}")
        if self.bound_s is not None and self.mission_time_s is not None:
            ratio = f", {self.time_over_bound:.2f} x" if self.time_over_bound else ""
            lines.append(
                f"mission time {self.mission_time_s:.1f} s, physical limit {self.bound_s:.1f} s"
                + ratio
            )
        if self.over_bound:
            most = ", ".join(
                f"{row['commands']} x{row['count']} {row['over_s']:+.2f} s"
                for row in self.over_bound[:3]
            )
            lines.append(f"most over the limit: {most}")
        if self.failure:
            lines.append(f"failure: {self.failure}")
        return "\n".join(lines)
