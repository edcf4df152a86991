"""The host end's public names in one place: the machine, its settings, handles and events."""

from ._host import HostEnd, HostPhase, Outstanding
from ._host_types import (
    BoardReset,
    CommandAcked,
    CommandExpired,
    CommandFailed,
    CommandRefused,
    CommandSuperseded,
    Connected,
    EstopConfirmed,
    FailReason,
    FrameDropped,
    GaveUp,
    Handle,
    HostEvent,
    HostSettings,
    LinkDown,
    NoAnswer,
    ReportArrived,
    VersionRefused,
)
from ._pacing import WirePacer
from ._rtt import RttEstimator

__all__ = [
    "BoardReset",
    "CommandAcked",
    "CommandExpired",
    "CommandFailed",
    "CommandRefused",
    "CommandSuperseded",
    "Connected",
    "EstopConfirmed",
    "FailReason",
    "FrameDropped",
    "GaveUp",
    "Handle",
    "HostEnd",
    "HostEvent",
    "HostPhase",
    "HostSettings",
    "LinkDown",
    "NoAnswer",
    "Outstanding",
    "ReportArrived",
    "RttEstimator",
    "VersionRefused",
    "WirePacer",
]
