"""What can go wrong on the link, as exceptions that also are the builtin they resemble."""

from __future__ import annotations

from ..protocol import NakCode

__all__ = [
    "BoardNotResponding",
    "CommandExpired",
    "CommandRejected",
    "EStopActive",
    "GaveUp",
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


class EStopActive(LinkError):
    """The e-stop is latched: the command was flushed or refused without reaching the board."""


class CommandExpired(LinkError, TimeoutError):
    """A SetMotors waited past its deadline (max_command_age_ms) and was never sent."""


class LinkLost(LinkError, ConnectionError):
    """The connection went away before the command was acknowledged."""


class GaveUp(LinkLost):
    """The board has been gone for give_up_s: the link has ended for good."""


class LinkClosed(LinkError):
    """The link was closed by its owner."""
