"""Fitting the cost model to measured per-command times: least squares on the charging rules.

Each measured command is one equation: its seconds = its row of :func:`command_terms` times the
costs. Terms no command exercises keep their old value; terms that must not be negative and
come out negative are held at zero and the rest fitted again (an active set, a handful of
rounds at most), so the result is always a valid :class:`CostModel`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._costs import COST_TERMS, CostModel, Terms

__all__ = ["fit_costs"]

# The one term that may be negative: the start on the depot is shorter than a segment.
_SIGNED = frozenset({"plan_s"})


def fit_costs(terms: Sequence[Terms], seconds: Sequence[float], base: CostModel) -> CostModel:
    """The costs that best explain ``seconds[i]`` as ``terms[i]`` times the costs."""
    if len(terms) != len(seconds):
        raise ValueError(f"{len(terms)} rows of terms for {len(seconds)} measured times")
    if not terms:
        raise ValueError("no measured commands to fit the costs to")
    x = np.asarray(terms, dtype=float)
    y = np.asarray(seconds, dtype=float)
    values: dict[str, float] = base.model_dump()
    free = [i for i, t in enumerate(COST_TERMS) if np.any(x[:, i])]
    while free:
        solution = np.linalg.lstsq(x[:, free], y, rcond=None)[0]
        negative = [
            i for i, v in zip(free, solution, strict=True) if v < 0 and COST_TERMS[i] not in _SIGNED
        ]
        if not negative:
            for i, v in zip(free, solution, strict=True):
                values[COST_TERMS[i]] = round(float(v), 3)
            break
        for i in negative:
            values[COST_TERMS[i]] = 0.0
        free = [i for i in free if i not in negative]
    values["plan_s"] = min(10.0, max(-10.0, values["plan_s"]))
    values["segment_s"] = max(values["segment_s"], 0.001)
    return CostModel(**values)
