"""Ordering the round trips on their 4 x 4 heading tables: exact when few, anytime when many.

A trip's table ``T[h0][ha]`` is the cost of the trip from heading h0 on the depot to heading ha
back on it; an order costs the (min, +) product of its tables, so for a fixed order the best
headings follow by a Viterbi pass (O(n x 16)).

- Up to ``EXACT_MAX`` trips the order is exact: a dynamic programme over (trips served, heading
  on the depot), O(2^n x n x 16).
- Beyond, local search: move one trip elsewhere, keep it if the total drops. With prefix and
  suffix Viterbi vectors every move of one trip to every other place costs O(n x 36), so a
  whole pass is O(n^2), not the O(n^3) of re-running Viterbi per move. It starts from the
  seed's ascending order and from a greedy order; the seed's order among the starts makes
  ``fast`` never worse than ``seed`` by the cost model.
- With a time budget the search is anytime: it stops at the deadline with the best order so
  far, and while time is left it perturbs the best order (a double bridge) and searches again,
  until 50 restarts (or two per trip) in a row have found nothing better.
"""

from __future__ import annotations

import random
import time
from collections.abc import Mapping, Sequence

from ._legs import INF

__all__ = ["EXACT_MAX", "best_order", "exact_order", "greedy_order", "order_cost", "search_order"]

Table = Sequence[Sequence[float]]
Flat = tuple[float, ...]  # a table row by row: T[h0][ha] at 4 * h0 + ha
Vec = list[float]

EXACT_MAX = 8
_EPS = 1e-9
_IDLE_RESTARTS = 50


def _flat(tables: Mapping[int, Table]) -> dict[int, Flat]:
    return {s: tuple(v for row in t for v in row) for s, t in tables.items()}


def _vm(v: Vec, t: Flat) -> Vec:
    """Row vector times table: the best cost per arrival heading after the trip."""
    a, b, c, d = v
    return [
        min(a + t[0], b + t[4], c + t[8], d + t[12]),
        min(a + t[1], b + t[5], c + t[9], d + t[13]),
        min(a + t[2], b + t[6], c + t[10], d + t[14]),
        min(a + t[3], b + t[7], c + t[11], d + t[15]),
    ]


def _mv(t: Flat, w: Vec) -> Vec:
    """Table times column vector: the best cost per start heading of the trip and what follows."""
    a, b, c, d = w
    return [
        min(t[0] + a, t[1] + b, t[2] + c, t[3] + d),
        min(t[4] + a, t[5] + b, t[6] + c, t[7] + d),
        min(t[8] + a, t[9] + b, t[10] + c, t[11] + d),
        min(t[12] + a, t[13] + b, t[14] + c, t[15] + d),
    ]


def _unit(start: int) -> Vec:
    v = [INF] * 4
    v[start] = 0.0
    return v


def order_cost(order: Sequence[int], tables: Mapping[int, Table], start: int) -> float:
    """The cost of driving the trips in ``order`` with the best headings."""
    flat = _flat({s: tables[s] for s in order})
    v = _unit(start)
    for s in order:
        v = _vm(v, flat[s])
    return min(v)


def _headings(
    order: Sequence[int], tables: Mapping[int, Table], start: int
) -> list[tuple[int, int]]:
    """The (start, arrival) heading of each trip on the best Viterbi path."""
    cur = _unit(start)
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


def greedy_order(stations: Sequence[int], tables: Mapping[int, Table], start: int) -> list[int]:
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


def exact_order(
    stations: Sequence[int], tables: Mapping[int, Table], start: int
) -> tuple[list[int], float]:
    """The cheapest order of all ``stations`` (every one must be feasible in some order)."""
    n = len(stations)
    flat = [tuple(v for row in tables[s] for v in row) for s in stations]
    full = (1 << n) - 1
    cost = [INF] * (4 << n)  # cost[4 * mask + h]: trips in mask done, heading h on the depot
    came = [-1] * (4 << n)  # 16 * trip + heading before it
    cost[start] = 0.0
    for mask in range(full):
        for h in range(4):
            here = cost[4 * mask + h]
            if here == INF:
                continue
            for i in range(n):
                if mask >> i & 1:
                    continue
                t, base = flat[i], 4 * (mask | 1 << i)
                for ha in range(4):
                    value = here + t[4 * h + ha]
                    if value < cost[base + ha]:
                        cost[base + ha], came[base + ha] = value, 16 * i + h
    h = min(range(4), key=lambda g: cost[4 * full + g])
    best, order, mask = cost[4 * full + h], [], full
    if best == INF:
        return list(stations), INF
    while mask:
        i, h = divmod(came[4 * mask + h], 16)
        order.append(stations[i])
        mask &= ~(1 << i)
    order.reverse()
    return order, best


class _Search:
    """Relocate local search on flat tables, with prefix/suffix vectors, up to a deadline."""

    def __init__(self, tables: Mapping[int, Table], start: int, deadline: float) -> None:
        self.flat = _flat(tables)
        self.start = start
        self.deadline = deadline

    def cost(self, order: Sequence[int]) -> float:
        v = _unit(self.start)
        for s in order:
            v = _vm(v, self.flat[s])
        return min(v)

    def _improve_once(self, order: list[int]) -> bool:
        """One pass: each trip in turn goes to the cheapest other place, if that is cheaper."""
        flat, n = self.flat, len(order)
        improved, stale = False, True
        fwd: list[Vec] = []
        bwd: list[Vec] = []
        i = 0
        while i < n:
            if time.perf_counter() > self.deadline:
                return improved
            if stale:  # fwd[k]: order[:k] served; bwd[k]: order[k:] still to serve
                fwd = [_unit(self.start)]
                for s in order:
                    fwd.append(_vm(fwd[-1], flat[s]))
                bwd = [[0.0] * 4]
                for s in reversed(order):
                    bwd.append(_mv(flat[s], bwd[-1]))
                bwd.reverse()
                stale = False
            best, place = min(fwd[n]) - _EPS, -1
            t = flat[order[i]]
            v = bwd[i + 1]
            for j in range(i - 1, -1, -1):  # before order[j]
                v = _mv(flat[order[j]], v)
                w, f = _mv(t, v), fwd[j]
                value = min(f[0] + w[0], f[1] + w[1], f[2] + w[2], f[3] + w[3])
                if value < best:
                    best, place = value, j
            u = fwd[i]
            for j in range(i + 1, n):  # after order[j]
                u = _vm(u, flat[order[j]])
                x, b = _vm(u, t), bwd[j + 1]
                value = min(x[0] + b[0], x[1] + b[1], x[2] + b[2], x[3] + b[3])
                if value < best:
                    best, place = value, j
            if place >= 0:
                moved = order.pop(i)
                order.insert(place, moved)
                improved = stale = True
                if place > i:
                    continue  # the trip now at i is a new one
            i += 1
        return improved

    def descend(self, order: list[int]) -> tuple[list[int], float]:
        while self._improve_once(order) and time.perf_counter() <= self.deadline:
            pass
        return order, self.cost(order)


def _double_bridge(order: list[int], rng: random.Random) -> list[int]:
    a, b, c = sorted(rng.sample(range(1, len(order)), 3))
    return order[:a] + order[b:c] + order[a:b] + order[c:]


def search_order(
    seed: list[int],
    greedy: list[int],
    tables: Mapping[int, Table],
    start: int,
    time_budget_s: float | None,
    started: float | None = None,
) -> list[int]:
    """The heuristic: local search from the seed's and the greedy order, then, while the budget
    lasts, restarts from perturbations of the best order. ``started``: when the clock began."""
    began = time.perf_counter() if started is None else started
    deadline = INF if time_budget_s is None else began + time_budget_s
    search = _Search(tables, start, deadline)
    candidates = [greedy]
    if search.cost(seed) < INF:
        candidates.insert(0, seed)
    best_cost, best = INF, greedy
    for candidate in candidates:
        value = search.cost(candidate)
        if value < best_cost - _EPS:  # already a result, should the deadline come now
            best_cost, best = value, list(candidate)
        order, value = search.descend(list(candidate))
        if value < best_cost - _EPS:
            best_cost, best = value, order
    rng = random.Random(len(best))
    idle = 0  # restarts since the last gain: a search that has stopped finding gives the time back
    while time_budget_s is not None and time.perf_counter() < deadline and len(best) >= 4:
        order, value = search.descend(_double_bridge(best, rng))
        idle += 1
        if value < best_cost - _EPS:
            best_cost, best, idle = value, order, 0
        if idle >= max(_IDLE_RESTARTS, 2 * len(best)):
            break
    return best


def best_order(
    tables: Mapping[int, Table],
    *,
    start_heading: int,
    seed_order: Sequence[int],
    time_budget_s: float | None = None,
) -> tuple[list[int], list[tuple[int, int]], list[int]]:
    """The trip order, each trip's (start, arrival) headings, and the stations left out.

    A station is left out only when no order reaches it: it lies right behind the robot on the
    depot and the depot has no other crossing to turn on. ``time_budget_s`` bounds the search
    for more than ``EXACT_MAX`` trips (None: search until no single move helps, no restarts).
    """
    started = time.perf_counter()
    greedy = greedy_order(seed_order, tables, start_heading)
    served = set(greedy)
    left_out = [s for s in seed_order if s not in served]
    seed = [s for s in seed_order if s in served]
    if len(seed) <= EXACT_MAX:
        # On a tie the seed's order wins, then the greedy one: the plan changes only for a gain.
        exact, least = exact_order(seed, tables, start_heading)
        best = next(
            o for o in (seed, greedy, exact) if order_cost(o, tables, start_heading) <= least + _EPS
        )
        return best, _headings(best, tables, start_heading), left_out
    best = search_order(seed, greedy, tables, start_heading, time_budget_s, started)
    return best, _headings(best, tables, start_heading), left_out
