"""The cost model against the emulator: ``aksen-bridge calibrate-costs`` on the catalogue.

Lockstep runs of the default pilot profile, ``fast`` and ``seed`` from both starts; the figures
are how far the fitted and the default costs are from the measured driving time, and whether
``fast`` (planned with the fitted costs) ever drives slower than ``seed``. Goal (issue 14):
within 5 % on every course, and never slower.
"""

from __future__ import annotations

from typing import Any

from ..config import RobotConfig
from ..job.calibrate import calibrate_catalogue

__all__ = ["run"]


def run(quick: bool) -> dict[str, Any]:
    config = RobotConfig()
    names = ["single", "seed-job"] if quick else None
    result = calibrate_catalogue(config=config, profile=config.pilot.profile.value, names=names)
    data = result.to_dict()
    return {
        "profile": config.pilot.profile.value,
        "runs": len(result.runs),
        "commands_measured": data["commands_measured"],
        "fitted_costs": data["costs"],
        "worst_error_fitted_pct": data["worst_error_pct"],
        "worst_error_default_pct": max(abs(r["error_before_pct"]) for r in data["runs"]),
        "errors_pct": {r["source"]: r["error_before_pct"] for r in data["runs"]},
        "fast_never_slower": all(c["fast_not_slower"] for c in result.checks),
        "fast_vs_seed": result.checks,
        "limit_pct": 5.0,
    }
