"""The pure parts of ``calibrate`` and ``drive``, without a board: the thresholds proposed from
samples (judged by the wiring's own predicates), the keys read from terminal bytes, the hold
that lets go after its TTL, and the configuration file written and read back."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from aksen_bridge.config import ConfigError, load_config
from aksen_bridge.table._config_file import dump_toml, write_wiring
from aksen_bridge.table._keys import Hold, Key, KeyReader, wheels_for
from aksen_bridge.table._thresholds import NoThreshold, propose_lamp, propose_line
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

readings = st.lists(st.integers(0, 255), min_size=1, max_size=30)


@st.composite
def apart(draw: st.DrawFn) -> tuple[list[int], list[int]]:
    """Two sets of readings, every one of the first below every one of the second."""
    cut = draw(st.integers(1, 255))
    low = draw(st.lists(st.integers(0, cut - 1), min_size=1, max_size=30))
    high = draw(st.lists(st.integers(cut, 255), min_size=1, max_size=30))
    return low, high


@settings(max_examples=40, deadline=None)
@given(apart(), st.integers(1, 4))
def test_the_black_threshold_reads_every_sample_right_with_the_margin_it_says(
    samples: tuple[list[int], list[int]], sensors: int
) -> None:
    white, black = samples
    names = [f"s{i}" for i in range(sensors)]
    line = propose_line({n: white for n in names}, {n: black for n in names})
    wiring = Wiring(black_threshold=line.black_threshold)
    assert not any(wiring.is_black(v) for v in white) and all(wiring.is_black(v) for v in black)
    # The margin is exact: the worst sample may drift that far, one count more is misread.
    worst = min(line.black_threshold - max(white), min(black) - line.black_threshold - 1)
    assert line.margin == worst >= 0
    # The counters re-arm between the darkest white and the threshold.
    assert max(white) <= line.black_threshold - line.counter_hysteresis <= line.black_threshold


@settings(max_examples=40, deadline=None)
@given(apart(), st.booleans())
def test_the_lamp_threshold_sees_every_lit_sample_and_no_dark_one(
    samples: tuple[list[int], list[int]], lamp_reads_low: bool
) -> None:
    low, high = samples
    off, on = (high, low) if lamp_reads_low else (low, high)
    lamp = propose_lamp(off, on)
    assert lamp.lamp_reads_low == lamp_reads_low
    wiring = Wiring(light_threshold=lamp.light_threshold, lamp_reads_low=lamp.lamp_reads_low)
    assert all(wiring.lamp_seen(v) for v in on) and not any(wiring.lamp_seen(v) for v in off)
    assert lamp.margin >= 0


@settings(max_examples=40, deadline=None)
@given(readings, readings)
def test_overlapping_samples_are_refused_naming_the_overlap(white: list[int], black: list[int]):
    assume(min(black) <= max(white))
    with pytest.raises(NoThreshold, match=r"overlap of \d+ counts \(margin -\d+\)"):
        propose_line({"line middle": white}, {"line middle": black})
    if max(black) < min(white):
        return  # apart the other way round: a lamp that reads low
    with pytest.raises(NoThreshold, match=r"overlap of \d+ counts \(margin -\d+\)"):
        propose_lamp(off=black, on=white)


def test_the_seed_robots_readings_get_a_threshold_in_the_middle_and_say_so() -> None:
    line = propose_line(
        {"line left": [38, 44, 41], "cross left": [35, 52]},
        {"line left": [210, 222], "cross left": [198, 230]},
    )
    assert (line.black_threshold, line.margin) == (125, 72)
    assert line.counter_hysteresis == 36 and not line.small
    with pytest.raises(NoThreshold, match=r"white reads up to 150 \(line left\), black down to "
                       r"140 \(cross right\), an overlap of 10 counts"):  # fmt: skip
        propose_line({"line left": [150]}, {"cross right": [140, 200]})
    lamp = propose_lamp(off=[40, 45, 38], on=[9, 12, 14])
    assert (lamp.light_threshold, lamp.lamp_reads_low, lamp.margin) == (27, True, 11)
    assert lamp.small


def test_keys_from_terminal_bytes_even_when_a_read_cuts_an_arrow() -> None:
    reader = KeyReader()
    assert reader.feed(b"\x1b[A\x1bOB w") == [Key.UP, Key.DOWN, Key.STOP, Key.UP]
    assert reader.feed(b"\x1b") == []
    assert reader.feed(b"[") == []
    assert reader.feed(b"Dq") == [Key.LEFT, Key.QUIT]
    assert reader.feed(b"\x1b[5~k+-\x03") == [Key.FASTER, Key.SLOWER, Key.INTERRUPT]
    assert reader.feed(b"xrXR") == [Key.ESTOP, Key.RELEASE, Key.ESTOP, Key.RELEASE]


def test_keys_map_to_wheels_and_the_wiring_maps_wheels_to_ports() -> None:
    assert wheels_for(Key.UP, 5) == (5, 5)
    assert wheels_for(Key.DOWN, 4) == (-4, -4)
    assert wheels_for(Key.LEFT, 6) == (-6, 6)
    assert wheels_for(Key.RIGHT, 6) == (6, -6)
    assert wheels_for(Key.STOP, 6) == (0, 0)
    assert wheels_for(Key.QUIT, 6) is None
    assert Wiring().motor_ports(3, -4) == (3, -4)
    assert Wiring(motor_left=1, motor_right=0).motor_ports(3, -4) == (-4, 3)


def test_a_press_holds_for_its_ttl_and_each_press_extends_it() -> None:
    hold = Hold(ttl_s=0.3)
    assert hold.now(0.0) == (0, 0)
    hold.press((5, 5), now=1.0)
    assert hold.now(1.29) == (5, 5)
    hold.press((5, 5), now=1.2)  # the key's auto-repeat
    assert hold.now(1.49) == (5, 5)
    assert hold.now(1.5) == (0, 0)  # let go: stopped one TTL after the last press
    assert hold.now(1.2) == (0, 0)  # and stays stopped until the next press
    hold.press((-5, 5), now=2.0)
    hold.press((0, 0), now=2.1)  # space
    assert hold.now(2.1) == (0, 0)


scalars = st.one_of(
    st.booleans(),
    st.integers(-(2**63), 2**63 - 1),
    st.floats(allow_nan=False),
    st.text(max_size=20),
)
tables = st.dictionaries(
    st.text(min_size=1, max_size=10),
    st.one_of(scalars, st.lists(st.integers(), max_size=3)),
    max_size=5,
)


@settings(max_examples=40, deadline=None)
@given(st.dictionaries(st.text(min_size=1, max_size=10), st.one_of(scalars, tables), max_size=5))
def test_the_toml_written_reads_back_as_the_same_data(data: dict[str, object]) -> None:
    assert tomllib.loads(dump_toml(data, ["a note", ""])) == data


def test_calibrated_values_go_into_wiring_and_the_rest_of_the_file_stays(tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(
        'report_period_ms = 30\n[pilot]\nprofile = "seed"\n[wiring]\nlight = 11\n'
        "black_threshold = 140\n"
    )
    config = write_wiring(path, {"black_threshold": 131, "lamp_reads_low": False}, ["measured"])
    assert config == load_config(path)
    assert config.report_period_ms == 30 and config.pilot.profile.value == "seed"
    assert config.wiring.light == 11 and config.wiring.black_threshold == 131
    assert not config.wiring.lamp_reads_low
    assert path.read_text().startswith("# measured\n")
    json_path = tmp_path / "robot.json"
    assert write_wiring(json_path, {"light_threshold": 25}, []).wiring.light_threshold == 25


def test_a_value_the_configuration_refuses_leaves_the_old_file_alone(tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text("[wiring]\nblack_threshold = 140\n")
    with pytest.raises(ConfigError, match=rf"config {path}: wiring.black_threshold"):
        write_wiring(path, {"black_threshold": 300}, [])
    assert path.read_text() == "[wiring]\nblack_threshold = 140\n"
    assert [p.name for p in tmp_path.iterdir()] == ["robot.toml"]
