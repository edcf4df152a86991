"""aksen-bridge: host-side planner and pilot for the AkSen pizza robot, over a serial protocol."""

import os as _os

__version__ = "0.1.0"

if _os.environ.get("AKSEN_BRIDGE_COMPILED", "") not in ("", "0"):
    # The opt-in mypyc build of the lockstep's hot modules (aksen_bridge/_compiled.py).
    from ._compiled import install_from_env as _install

    _install()
