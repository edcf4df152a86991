"""A user's mistakes, caught before anything starts and said in one line that names the option:
output files in a missing or unwritable directory, a pty link that would replace a file or
another emulator's link, a value out of range. The command line prints them (exit status 2)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

from pydantic import ValidationError

__all__ = ["UsageError", "check_output", "check_pty_link", "option_error"]


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


def _place(option: str, path: str | Path) -> Path:
    """The directory a new ``path`` goes into; refused when ``path`` is a directory or the
    directory is missing or no directory."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise UsageError(f"{option} {path}: is a directory")
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{option} {path}: {folder} is not a directory")
    if not folder.is_dir():
        raise UsageError(f"{option} {path}: the directory {folder} does not exist")
    return folder


def _takes_files(option: str, path: str | Path, folder: Path) -> None:
    """A file can really be made in ``folder`` (tried, then removed): permissions alone do
    not tell, as root or on a read-only or virtual file system."""
    try:
        handle, name = tempfile.mkstemp(dir=folder, prefix=".aksen-bridge-")
    except OSError as exc:
        raise UsageError(f"{option} {path}: not writable here ({exc.strerror or exc})") from None
    os.close(handle)
    os.unlink(name)


def check_output(option: str, path: str | Path) -> None:
    """``path`` can be written: its directory exists and takes a new file, and it is no
    directory; a file already there is writable."""
    folder = _place(option, path)
    target = Path(path)
    if target.exists() and not os.access(target, os.W_OK):
        raise UsageError(f"{option} {path}: not writable here")
    _takes_files(option, path, folder)


def check_pty_link(path: str | Path) -> None:
    """``emulate --pty-link``: the link may be made at ``path``. It never replaces a file or a
    directory, nor the link of an emulator still running (its pty still exists); a link left
    dangling by one that ended is replaced."""
    link = Path(path)
    _takes_files("--pty-link", path, _place("--pty-link", link))
    if link.is_symlink():
        target = os.readlink(link)
        if Path(target).exists():
            raise UsageError(
                f"--pty-link {path}: another emulator is on this link ({target}): end it or "
                "choose another path"
            )
    elif link.exists():
        raise UsageError(f"--pty-link {path}: a file is there and would be replaced")


def option_error(exc: ValidationError, options: Mapping[str, str]) -> UsageError:
    """The first error of a settings model, naming the option that set the field."""
    error = exc.errors()[0]
    field = str(error["loc"][0]) if error["loc"] else ""
    option = options.get(field)
    given = error.get("input")
    prefix = f"{option} {given}: " if option is not None else (f"{field}: " if field else "")
    return UsageError(prefix + error["msg"].lower())
