"""Writing calibrated values into a configuration file that ``--config`` reads.

The file's other settings are kept (its comments are not: it is read as data and written
anew, with a header saying what was measured). TOML, or JSON when the name ends in .json,
as ``config.load_config`` reads them. The result is validated before it replaces the file,
and the file is replaced whole (written beside it, then renamed), so a failure leaves the old
one as it was.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..config import ConfigError, RobotConfig, load_config

__all__ = ["dump_toml", "write_wiring"]


def _existing(path: Path) -> dict[str, Any]:
    if not path.exists():
        return {}
    text = path.read_text(encoding="utf-8")
    data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a table of settings at the top level")
    return data


def write_wiring(
    path: str | Path, changes: Mapping[str, object], notes: Sequence[str]
) -> RobotConfig:
    """Set ``changes`` in the ``[wiring]`` section of ``path`` (made if missing) and return the
    configuration as ``load_config`` reads it back. ``notes`` become the header comment."""
    file = Path(path)
    try:
        data = _existing(file)
    except (OSError, tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"cannot read config {file}: {exc}") from exc
    wiring = data.get("wiring", {})
    if not isinstance(wiring, dict):
        raise ConfigError(f"config {file}: wiring: expected a table")
    data["wiring"] = {**wiring, **changes}
    text = json.dumps(data, indent=2) + "\n" if file.suffix == ".json" else dump_toml(data, notes)
    handle, temporary = tempfile.mkstemp(
        prefix=f".{file.stem}.", suffix=file.suffix, dir=file.parent
    )
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            out.write(text)
        try:  # read back by the loader every command uses, before it replaces anything
            config = load_config(temporary)
        except ConfigError as exc:
            raise ConfigError(str(exc).replace(temporary, str(file))) from None
        if file.exists():
            os.chmod(temporary, file.stat().st_mode & 0o777)
        os.replace(temporary, file)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return config


def _value(value: object, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(item, where) for item in value) + "]"
    raise ConfigError(f"{where}: cannot write {type(value).__name__} values as TOML")


def _string(text: str) -> str:
    # A JSON string is a TOML basic string, but for DEL, which TOML wants escaped too.
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007f")


def _key(name: str) -> str:
    bare = name and all(c.isascii() and (c.isalnum() or c in "-_") for c in name)
    return name if bare else _string(name)


def dump_toml(data: Mapping[str, Any], notes: Sequence[str] = (), prefix: str = "") -> str:
    """``data`` (tables of scalars and lists, as a configuration holds) as TOML text."""
    lines = [f"# {note}" if note else "#" for note in notes]
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    for key, value in data.items():
        if key not in tables:
            lines.append(f"{_key(key)} = {_value(value, prefix + key)}")
    for key, table in tables.items():
        name = f"{prefix}{_key(key)}"
        if lines:
            lines.append("")
        lines.append(f"[{name}]")
        lines.append(dump_toml(table, (), f"{name}.").rstrip("\n"))
    return "\n".join(line for line in lines) + "\n"
