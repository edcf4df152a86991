"""The robot configuration: one pydantic-settings model, read from the environment or a file.

Every section is a plain pydantic model so that a file, the environment (prefix ``AKSEN_``,
nested with ``__``, e.g. ``AKSEN_COSTS__TURN_S=1.5``) and keyword arguments fill it alike. Only
the planner's cost model lives here so far; the pilot's sections (wiring, thresholds, speeds) are
meant to join as further fields of :class:`RobotConfig`.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["ConfigError", "CostModel", "RobotConfig", "load_config"]


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the file and the problem."""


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


class RobotConfig(BaseSettings):
    """Everything the host knows about one robot."""

    model_config = SettingsConfigDict(
        env_prefix="AKSEN_", env_nested_delimiter="__", extra="forbid", frozen=True
    )

    costs: CostModel = Field(default_factory=CostModel)


def _read(path: Path) -> dict[str, Any]:
    text = path.read_text(encoding="utf-8")
    data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a table of settings at the top level")
    return data


def load_config(path: str | Path | None = None) -> RobotConfig:
    """The configuration from ``path`` (TOML, or JSON by suffix), else from the environment.

    Values in the file win over the environment, as keyword arguments do in pydantic-settings.
    """
    try:
        if path is None:
            return RobotConfig()
        file = Path(path)
        return RobotConfig(**_read(file))
    except OSError as exc:
        raise ConfigError(f"cannot read config {path}: {exc.strerror or exc}") from exc
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"config {path} is not valid: {exc}") from exc
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"config {path or 'environment'}: {where}: {first['msg']}") from exc
