"""Nothing stale, twice or forged reaches the motors through a damaged line: thousands of
control cycles between HostEnd and BoardEnd with random byte damage both ways. Fake clock."""

from __future__ import annotations

import itertools

import pytest

from aksen_bridge.protocol import ConfigureReports, EmergencyStop, SetMotors
from aksen_bridge.protocol.host import HostSettings, LinkDown, NoAnswer, ReportArrived
from aksen_bridge.testing import FakeClockSim

pytestmark = pytest.mark.parallel_safe

# Every (left, right) but the stop, so each decision can be told apart from its neighbours.
PAIRS = [(a, b) for a, b in itertools.product(range(-10, 11), repeat=2) if (a, b) != (0, 0)]


def drive(damage: float, seconds: float, seed: int) -> dict[str, float]:
    settings = HostSettings(baudrate=9600)
    sim = FakeClockSim(settings, damage=damage, seed=seed)
    decisions: list[tuple[float, tuple[int, int]]] = []

    def on_event(sim: FakeClockSim, event: object) -> None:
        if isinstance(event, (LinkDown, NoAnswer)):
            sim.host.connect(sim.now, 9600)  # the driver reopens the transport
        elif isinstance(event, ReportArrived) and event.configured:
            pair = PAIRS[len(decisions) % len(PAIRS)]
            decisions.append((sim.now, pair))
            sim.host.submit(SetMotors(*pair, 0), sim.now)

    sim.on_event = on_event
    sim.connect()
    sim.host.submit(ConfigureReports(20, (0, 2, 4, 6, 8, 10)), sim.now)
    sim.run(seconds)
    by_pair: dict[tuple[int, int], list[int]] = {}
    for i, (_, pair) in enumerate(decisions):
        by_pair.setdefault(pair, []).append(i)
    seen: set[int] = set()
    worst_ms = 0.0
    for t, command in sim.applied(SetMotors):
        assert isinstance(command, SetMotors)
        pair = (command.left, command.right)
        if pair == (0, 0):
            continue
        # The latest decision of this pair made before it was applied is the one applied.
        candidates = [i for i in by_pair.get(pair, []) if decisions[i][0] <= t]
        assert candidates, f"forged SetMotors{pair} applied at {t:.3f} s"
        i = candidates[-1]
        assert i not in seen, f"decision {i} applied twice"
        seen.add(i)
        age_ms = (t - decisions[i][0]) * 1000
        worst_ms = max(worst_ms, age_ms)
        assert age_ms <= settings.max_command_age_ms + 1, f"applied {age_ms:.0f} ms old"
    assert not sim.applied(EmergencyStop)
    return {
        "decisions": len(decisions),
        "applied": len(seen),
        "worst_age_ms": worst_ms,
        "stale_reports": sim.host.counters["stale_reports"],
        "retransmits": sim.host.counters["retransmits"],
        "resets": sim.host.counters["resets"],
        "links_down": len(sim.of(LinkDown)),
        "phase": sim.host.phase,
    }


@pytest.mark.parametrize(("damage", "seed"), [(0.0, 1), (0.01, 2), (0.01, 3), (0.10, 4)])
def test_no_stale_duplicate_or_forged_motor_command_is_applied(damage: float, seed: int) -> None:
    figures = drive(damage, 60.0, seed)
    # Reports are lost too (a 17-byte report survives 1 % byte damage 84 % of the time), and a
    # decision whose frame is lost is superseded by the next one rather than resent late.
    assert figures["decisions"] >= (2400 if damage <= 0.01 else 300)
    if damage == 0.0:
        assert figures["applied"] >= figures["decisions"] - 1  # the last one may be on the wire
        assert figures["retransmits"] == 0
    elif damage <= 0.01:
        assert figures["applied"] >= 0.5 * figures["decisions"]
