"""The robot configuration: one pydantic-settings model, read from the environment or a file.

Every section is a plain pydantic model, defined by the layer that uses it, so that a file, the
environment (prefix ``AKSEN_``, nested with ``__``, e.g. ``AKSEN_COSTS__TURN_S=1.5`` or
``AKSEN_PILOT__PROFILE=seed``) and keyword arguments fill it alike. Sections: ``wiring`` (ports,
channels, thresholds), ``pilot`` (speeds, timings, profile), ``costs`` (the planner's cost
model), ``link`` (serial timing) and the report period.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError
from pydantic_settings import BaseSettings, SettingsConfigDict

from .link.settings import LinkSettings
from .pilot.config import PilotConfig
from .planner import CostModel
from .wiring import Wiring

__all__ = ["ConfigError", "CostModel", "RobotConfig", "load_config", "write_costs"]


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the file and the problem."""


class RobotConfig(BaseSettings):
    """Everything the host knows about one robot."""

    model_config = SettingsConfigDict(
        env_prefix="AKSEN_", env_nested_delimiter="__", extra="forbid", frozen=True
    )

    wiring: Wiring = Field(default_factory=Wiring)
    pilot: PilotConfig = Field(default_factory=PilotConfig)
    costs: CostModel = Field(default_factory=CostModel)
    link: LinkSettings = Field(default_factory=LinkSettings)
    report_period_ms: int = Field(
        default=20, ge=1, le=1000, description="sensor report period of the control loop"
    )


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


def write_costs(path: str | Path, costs: CostModel) -> None:
    """Put ``costs`` into the robot configuration at ``path`` (TOML, or JSON by suffix), which
    is created if missing; every other setting in it stays as it was."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8") if file.exists() else ""
        if file.suffix == ".json":
            data = json.loads(text) if text.strip() else {}
            data["costs"] = costs.model_dump()
            file.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        else:
            kept = _without_table(text, "costs")
            table = "".join(f"{k} = {v!r}\n" for k, v in costs.model_dump().items())
            gap = "\n" if kept else ""
            file.write_text(f"{kept}{gap}[costs]\n{table}", encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot write config {path}: {exc.strerror or exc}") from exc
    except json.JSONDecodeError as exc:
        raise ConfigError(f"config {path} is not valid: {exc}") from exc
    load_config(file)  # what was written must read back


def _without_table(text: str, name: str) -> str:
    """TOML text without the table ``[name]`` (its header and its lines up to the next one)."""
    out: list[str] = []
    inside = False
    for line in text.splitlines(keepends=True):
        header = line.strip()
        if header.startswith("["):
            inside = header == f"[{name}]" or header.startswith(f"[{name}.")
        if not inside:
            out.append(line)
    kept = "".join(out).rstrip("\n")
    return kept + "\n" if kept else ""
