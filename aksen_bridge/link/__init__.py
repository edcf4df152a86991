"""The serial link to the board: asyncio over a byte transport (pyserial ports, ptys, pipes)."""

from .errors import (
    BoardNotResponding,
    CommandExpired,
    CommandRejected,
    EStopActive,
    GaveUp,
    LinkClosed,
    LinkError,
    LinkLost,
    VersionMismatch,
)
from .link import ByteListener, Link, host_stats
from .report import Report, report_of
from .rtt import RttEstimator
from .settings import LinkSettings
from .stats import LinkStats

__all__ = [
    "BoardNotResponding",
    "ByteListener",
    "CommandExpired",
    "CommandRejected",
    "EStopActive",
    "GaveUp",
    "Link",
    "LinkClosed",
    "LinkError",
    "LinkLost",
    "LinkSettings",
    "LinkStats",
    "Report",
    "RttEstimator",
    "VersionMismatch",
    "host_stats",
    "report_of",
]
