"""aksen-bridge: host-side planner and pilot for the AkSen pizza robot, over a serial protocol."""

from ._compiled import install_from_env as _install

__version__ = "0.1.0"

# The mypyc build of the lockstep's hot modules, when the checkout has a fresh one (or what
# AKSEN_BRIDGE_COMPILED asks for): aksen_bridge/_compiled.py.
_install()
