"""What can go wrong on the link, as exceptions that also are the builtin they resemble."""

from __future__ import annotations

from ..protocol import NakCode

__all__ = [
    "BoardNotResponding",
    "CommandRejected",
    "LinkClosed",
    "LinkError",
    "LinkLost",
    "VersionMismatch",
]


class LinkError(Exception):
    """Base of every link error."""


class BoardNotResponding(LinkError, TimeoutError):
    """No Identify arrived in answer to the handshake."""


class VersionMismatch(LinkError):
    """The board speaks a protocol version this host does not."""


class CommandRejected(LinkError, ValueError):
    """The board refused a command with a NAK; nothing was applied."""

    def __init__(self, command: object, code: int) -> None:
        try:
            name = NakCode(code).name
        except ValueError:
            name = f"code {code}"
        super().__init__(f"board refused {command!r}: {name}")
        self.command = command
        self.code = code


class LinkLost(LinkError, ConnectionError):
    """The connection went away before the command was acknowledged."""


class LinkClosed(LinkError):
    """The link was closed by its owner."""
