"""The retransmit timeout lives with the host end in protocol/ now; kept here for importers."""

from ..protocol.host import RttEstimator

__all__ = ["RttEstimator"]
