"""Ordering the round trips: a heuristic on the 4 x 4 heading tables, never brute force.

For a fixed order the best headings follow by a Viterbi pass over the four headings
(O(n * 16)). The order itself is searched by local search (move one trip elsewhere, keep it if
the Viterbi cost drops) from two starts: the seed's ascending order and a greedy order. Starting
from the seed's order makes ``fast`` never worse than ``seed`` by the cost model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ._legs import INF

__all__ = ["best_order"]

Table = Sequence[Sequence[float]]

# Each pass tries every move of one trip to another place; improvements stop long before this.
_MAX_PASSES = 8


def _viterbi(order: Sequence[int], tables: Mapping[int, Table], start: int) -> float:
    cur = [INF] * 4
    cur[start] = 0.0
    for station in order:
        tab = tables[station]
        nxt = [INF] * 4
        for h0 in range(4):
            here = cur[h0]
            if here == INF:
                continue
            row = tab[h0]
            for ha in range(4):
                value = here + row[ha]
                if value < nxt[ha]:
                    nxt[ha] = value
        cur = nxt
    return min(cur)


def _headings(
    order: Sequence[int], tables: Mapping[int, Table], start: int
) -> list[tuple[int, int]]:
    """The (start, arrival) heading of each trip on the best Viterbi path."""
    cur = [INF] * 4
    cur[start] = 0.0
    came: list[list[int]] = []
    for station in order:
        tab = tables[station]
        nxt, prev = [INF] * 4, [-1] * 4
        for h0 in range(4):
            for ha in range(4):
                value = cur[h0] + tab[h0][ha]
                if value < nxt[ha]:
                    nxt[ha], prev[ha] = value, h0
        came.append(prev)
        cur = nxt
    ha = min(range(4), key=lambda h: cur[h])
    out: list[tuple[int, int]] = []
    for prev in reversed(came):
        out.append((prev[ha], ha))
        ha = prev[ha]
    out.reverse()
    return out


def _greedy(stations: Sequence[int], tables: Mapping[int, Table], start: int) -> list[int]:
    """Always the cheapest next trip from the current heading; infeasible trips are left out."""
    left = list(stations)
    order: list[int] = []
    heading = start
    while left:
        best, pick, arrive = INF, -1, -1
        for station in left:
            row = tables[station][heading]
            for ha in range(4):
                if row[ha] < best:
                    best, pick, arrive = row[ha], station, ha
        if pick < 0:
            break
        order.append(pick)
        left.remove(pick)
        heading = arrive
    return order


def _improve(order: list[int], tables: Mapping[int, Table], start: int) -> tuple[list[int], float]:
    best = _viterbi(order, tables, start)
    for _ in range(_MAX_PASSES):
        improved = False
        for i in range(len(order)):
            for j in range(len(order)):
                if i == j:
                    continue
                trial = order[:i] + order[i + 1 :]
                trial.insert(j, order[i])
                value = _viterbi(trial, tables, start)
                if value < best - 1e-9:
                    order, best, improved = trial, value, True
        if not improved:
            break
    return order, best


def best_order(
    tables: Mapping[int, Table], *, start_heading: int, seed_order: Sequence[int]
) -> tuple[list[int], list[tuple[int, int]], list[int]]:
    """The trip order, each trip's (start, arrival) headings, and the stations left out.

    A station is left out only when no order reaches it: it lies right behind the robot on the
    depot and the depot has no other crossing to turn on.
    """
    greedy = _greedy(seed_order, tables, start_heading)
    served = set(greedy)
    left_out = [s for s in seed_order if s not in served]
    candidates = [greedy]
    seed = [s for s in seed_order if s in served]
    if _viterbi(seed, tables, start_heading) < INF:
        candidates.insert(0, seed)
    best_cost, best = INF, greedy
    for candidate in candidates:
        order, value = _improve(list(candidate), tables, start_heading)
        if value < best_cost - 1e-9:
            best_cost, best = value, order
    return best, _headings(best, tables, start_heading), left_out
