"""What a job reports at the end: one JSON object for ``run --json`` and the HTTP API."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["JobResult"]


@dataclass
class JobResult:
    """The outcome of one delivery job.

    ``delivered`` are station cells that got a pizza (the emulator's world says so; on the real
    robot, the stations whose drop ``G`` the pilot finished). ``missed`` are the job's stations
    that did not, the unreachable ones included.
    """

    success: bool
    delivered: list[int]
    missed: list[int]
    unreachable: list[dict[str, Any]]
    collisions: list[dict[str, Any]]
    sim_time_s: float
    wall_time_s: float
    commands_done: int
    commands_total: int
    commands: str
    start: str | None
    profile: str
    strategy: str
    board: str  # "emulator (lockstep)", "emulator (real time, pty)", or the port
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

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def summary(self) -> str:
        """The human closing lines."""
        verdict = "success" if self.success else "FAILED"
        lines = [
            f"{verdict}: delivered {len(self.delivered)} of "
            f"{len(self.delivered) + len(self.missed)} stations {self.delivered}",
            f"commands {self.commands_done}/{self.commands_total}, simulated time "
            f"{self.sim_time_s:.1f} s, wall time {self.wall_time_s:.1f} s, "
            f"collisions {len(self.collisions)}",
        ]
        if self.missed:
            lines.append(f"missed: {self.missed}")
        for item in self.unreachable:
            lines.append(f"unreachable {item['station']}: {item['reason']}")
        if self.failure:
            lines.append(f"failure: {self.failure}")
        return "\n".join(lines)
