from __future__ import annotations

from pathlib import Path

import pytest

from aksen_bridge.config import ConfigError, CostModel, RobotConfig, load_config

pytestmark = pytest.mark.parallel_safe


def test_defaults() -> None:
    assert load_config().costs == CostModel()


def test_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AKSEN_COSTS__TURN_S", "1.75")
    assert RobotConfig().costs.turn_s == 1.75


def test_file_wins_over_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("AKSEN_COSTS__TURN_S", "1.75")
    path = tmp_path / "robot.toml"
    path.write_text("[costs]\nturn_s = 0.5\n")
    costs = load_config(path).costs
    assert costs.turn_s == 0.5 and costs.segment_s == CostModel().segment_s


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[costs]\nwarp_s = 1\n", "costs.warp_s: Extra inputs are not permitted"),
        ("[costs]\nsegment_s = 0\n", "costs.segment_s: Input should be greater than 0"),
        ("[costs\n", "is not valid"),
    ],
)
def test_bad_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_config(path)
