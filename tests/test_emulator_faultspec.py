"""``--faults SPEC``: good specs become the FaultPlan they say, bad ones name the bad part."""

from __future__ import annotations

import pytest

from aksen_bridge.cli import main
from aksen_bridge.emulator import BoardReset, ByteFaults, CablePull, FaultPlan
from aksen_bridge.emulator.faultspec import FaultSpecError, parse_faults

pytestmark = pytest.mark.parallel_safe


def test_a_full_spec() -> None:
    plan = parse_faults(
        "drop=0.01,corrupt=0.01,duplicate=0.001,delay=0.001,pull=30s:2s,reset=60s,"
        "pull=90s:500ms,reset=120000"
    )
    both = ByteFaults(drop=0.01, corrupt=0.01, duplicate=0.001, delay=0.001)
    assert plan == FaultPlan(
        to_board=both,
        to_host=both,
        cable_pulls=(
            CablePull(at_ms=30_000, duration_ms=2000),
            CablePull(at_ms=90_000, duration_ms=500),
        ),
        resets=(BoardReset(at_ms=60_000), BoardReset(at_ms=120_000)),
    )


def test_small_specs() -> None:
    assert parse_faults("") == FaultPlan()
    assert parse_faults(" corrupt = 0.05 ").to_host.corrupt == 0.05
    assert parse_faults("delay=0.01,delay_ms=20").to_board == ByteFaults(delay=0.01, delay_ms=20)
    assert parse_faults("reset=1.5s").resets == (BoardReset(at_ms=1500),)


@pytest.mark.parametrize(
    ("spec", "named"),
    [
        ("drop=2", "drop: 2 is not a probability"),
        ("corrupt=lots", "corrupt: 'lots' is not a number"),
        ("jitter=0.1", "unknown key 'jitter'"),
        ("pull=30s", "pull: '30s' is not AT:DURATION"),
        ("pull=30s:0s", "pull: the duration '0s' must be > 0"),
        ("reset=soon", "reset: 'soon' is not a duration"),
        ("pull=1m:2s", "pull: '1m' is not a duration"),
        ("drop", "'drop' is not KEY=VALUE"),
    ],
)
def test_bad_specs_name_the_bad_part(spec: str, named: str) -> None:
    with pytest.raises(FaultSpecError, match=named):
        parse_faults(spec)


def test_the_commands_refuse_a_bad_spec_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["emulate", "--start", "A", "--faults", "drop=x"]) == 2
    assert main(["run", "--start", "A", "--lockstep", "--faults", "pull=3s"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert "drop: 'x' is not a number" in err[0] and "pull: '3s'" in err[1]
