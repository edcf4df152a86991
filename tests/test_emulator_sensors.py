"""Sensors read black over the tape and white beside it; the lamp and the room light."""

from __future__ import annotations

import pytest

from aksen_bridge.emulator import NoiseLevels, World
from aksen_bridge.testing import place, quiet
from aksen_bridge.wiring import Wiring

pytestmark = pytest.mark.parallel_safe

W = Wiring()


def test_start_position_middle_on_the_line_others_white() -> None:
    world = World(quiet())
    analog = world.inputs(0).analog
    assert analog[W.line_middle] > W.black_threshold
    for channel in (W.line_left, W.line_right, W.cross_left, W.cross_right, W.light):
        assert analog[channel] < W.black_threshold
    assert 35 <= analog[W.line_left] <= 45  # white floor ~40
    assert 200 <= analog[W.line_middle] <= 225  # tape ~220, the spot almost wholly on it


def test_side_sensors_see_the_crossing_line() -> None:
    world = World(quiet())
    x, y = world.geometry.crossing(57)
    place(world, x, y - world.scenario.robot.sensor_x, 90.0)  # the sensor row over crossing 57
    analog = world.inputs(0).analog
    for channel in (W.cross_left, W.line_left, W.line_middle, W.line_right, W.cross_right):
        assert analog[channel] > W.black_threshold


def test_beside_the_line_everything_reads_white() -> None:
    world = World(quiet())
    x, y = world.geometry.crossing(57)
    place(world, x + 0.15, y - 0.15, 90.0)  # between the lines
    analog = world.inputs(0).analog
    assert all(analog[c] < 60 for c in W.analog_channels)


def test_steering_sensor_sees_the_line_when_off_centre() -> None:
    world = World(quiet())
    world.robot.x += 0.015  # the robot right of the line: the left sensor moves over it
    analog = world.inputs(0).analog
    assert analog[W.line_left] > W.black_threshold
    assert analog[W.line_right] < W.black_threshold


def test_lamp_switches_on_at_its_time() -> None:
    world = World(quiet(lamp_on_ms=500))
    assert not W.lamp_seen(world.inputs(499).analog[W.light])
    assert W.lamp_seen(world.inputs(500).analog[W.light])


def test_lamp_direction_is_configurable() -> None:
    wiring = Wiring(lamp_reads_low=False, light_threshold=60)
    world = World(quiet(lamp_on_ms=0, wiring=wiring))
    assert wiring.lamp_seen(world.inputs(0).analog[wiring.light])


def test_ambient_light_and_noise() -> None:
    bright = World(quiet(noise=NoiseLevels(sensor_sd=0.0, wheel_sd=0.0, ambient=20)))
    assert bright.inputs(0).analog[W.line_left] == 20
    noisy = World(quiet(noise=NoiseLevels(sensor_sd=3.0, wheel_sd=0.0)))
    readings = [noisy.inputs(0).analog[W.line_left] for _ in range(400)]
    mean = sum(readings) / len(readings)
    sd = (sum((r - mean) ** 2 for r in readings) / len(readings)) ** 0.5
    assert abs(mean - 40) < 1.0
    assert 2.0 < sd < 4.0


def test_a_read_of_some_channels_reads_them_as_a_full_read_would() -> None:
    # An edge-counter sample reads only the counters' channels: those read as in a full read,
    # and the noise of the others is drawn all the same, so every later reading is unchanged.
    noise = NoiseLevels(sensor_sd=3.0, wheel_sd=0.0)
    full, some = World(quiet(noise=noise)), World(quiet(noise=noise))
    wanted = frozenset((W.cross_left, W.line_middle, W.cross_right))
    for world in (full, some):
        world.robot.x += 0.012  # a spot at a line's edge: its reading depends on the geometry
    for ms in range(0, 200, 20):
        everything, part = full.inputs(ms).analog, some.inputs(ms, wanted).analog
        assert [part[c] for c in wanted] == [everything[c] for c in wanted]
        assert all(part[c] == 0 for c in W.analog_channels if c not in wanted)
        assert some.inputs(ms + 2).analog == full.inputs(ms + 2).analog
