"""Runs the benchmarks, as ``aksen-bridge bench`` does: ``python bench/run.py --out FILE``.

The benchmark code lives in aksen_bridge/benchmarks/ so that an installed package can run it;
this script is the entry point for a checkout.
"""

from __future__ import annotations

import sys

from aksen_bridge.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
