"""aksen-bridge: host-side planner and pilot for the AkSen pizza robot, over a serial protocol."""

__version__ = "0.1.0"
