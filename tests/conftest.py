"""Shared helpers for the planner tests: the seed course string and random valid courses."""

from __future__ import annotations

from hypothesis import strategies as st

from aksen_bridge.courses import Course

SEED_CELLS = "xxFxFxxx..x..xF.x.x.Fx.x...xx.x..xxx..x..xx...x.xxx..x.xF..x..Fx..x..x"


@st.composite
def courses(draw: st.DrawFn, max_side: int = 7) -> Course:
    """A valid course of any size up to ``max_side``, with a start on a free crossing."""
    columns = draw(st.integers(2, max_side))
    rows = draw(st.integers(2, max_side))
    cells = draw(
        st.lists(st.sampled_from("x...FF"), min_size=columns * rows, max_size=columns * rows)
    )
    start = draw(st.integers(0, columns * rows - 1))
    cells[start] = "."
    return Course(cells="".join(cells), columns=columns, rows=rows, start=start)
