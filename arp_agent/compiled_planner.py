"""The planner of :mod:`arp_agent.planner`, compiled for the loop of
:mod:`arp_agent.compiled_loop`: the APF field of :mod:`arp_agent.fields`, Algorithm 2's greedy
walk, the shortest-path finish of :mod:`arp_agent.grid_paths` and the loop erasure, on cell
numbers, the same routes cell for cell.

The field is the Python one's floats: the same distance table and repulsion offsets (handed
over from the :class:`~arp_agent.fields.FieldMaker`), the obstacles subtracted in ascending
order as ``subtract.at`` does. A walk that meets two scores within ``TIE`` of each other (where
the Python walk compares them rounded to 9 digits, with Python's decimal rounding) gives up
with :data:`NEAR_TIE`, and the loop asks Python for that route.
"""

from __future__ import annotations

import numba
import numpy as np

from arp_agent.planner import TIE

UNREACHABLE, NEAR_TIE, DEAR_FIELD = -1, -2, -3
"""What :func:`plan` returns instead of a route's length: no route; ask Python (a near tie);
pass the field in (one too dear to work out afresh, see ``field_work``)."""
APF, SHORTEST = 0, 1
"""Planner methods (:class:`~arp_agent.planner.Planner`'s ``method``)."""
FREE, BLOCKED = -1, -2
"""As in :mod:`arp_agent.grid_paths`."""


@numba.njit(cache=True)
def field(
    goal: int,
    size: int,
    known: np.ndarray,
    minus_xi: float,
    distance: np.ndarray,
    repulsion: np.ndarray,
) -> np.ndarray:  # pragma: no cover - compiled; tests/test_compiled_planner.py checks it
    """:meth:`FieldMaker.scores` towards cell ``goal`` with the obstacles ``known``: the
    attraction ``-xi * rho`` from the distance table, then each obstacle's repulsion (rows
    dx, dy, push of ``repulsion``), the obstacles in ascending order."""
    n_cells = size * size
    scores = np.empty(n_cells + 1)
    first_x, first_y = size - 1 - goal // size, size - 1 - goal % size
    for x in range(size):
        for y in range(size):
            scores[x * size + y] = minus_xi * distance[first_x + x, first_y + y]
    scores[n_cells] = 0.0
    for obstacle in range(n_cells):
        if known[obstacle]:
            ox, oy = obstacle // size, obstacle % size
            for j in range(repulsion.shape[1]):
                x, y = ox + int(repulsion[0, j]), oy + int(repulsion[1, j])
                cell = x * size + y if 0 <= x < size and 0 <= y < size else n_cells
                scores[cell] -= repulsion[2, j]
    return scores


@numba.njit(cache=True)
def _grow_front(
    front: np.ndarray,
    n_front: int,
    level: np.ndarray,
    mine: np.ndarray,
    other: np.ndarray,
    adjacency: np.ndarray,
) -> tuple[int, int]:  # pragma: no cover - compiled
    """One level of one side of :func:`shortest` (``mine`` its predecessors, ``other`` the
    other side's): ``front`` becomes the next level; (its size, the cell where the two sides
    met or -1). The search stops at the first cell the other side has seen, as networkx's."""
    level[:n_front] = front[:n_front]
    grown = 0
    for i in range(n_front):
        v = level[i]
        for w in adjacency[v]:
            if w < 0:
                break
            if mine[w] == FREE:
                mine[w] = v
                if other[w] >= 0:
                    return grown, w
                front[grown] = w
                grown += 1
    return grown, -1


@numba.njit(cache=True)
def shortest(
    start: int, goal: int, known: np.ndarray, adjacency: np.ndarray, out: np.ndarray
) -> int:  # pragma: no cover - compiled
    """:meth:`GridPaths.route_numbers`: networkx's bidirectional breadth-first search, its
    fronts and neighbour order, over the cells not in ``known``. The route (``start`` left
    out) goes into ``out``; returns its length, or :data:`UNREACHABLE`."""
    if start == goal:
        return 0
    n = known.size
    root = n
    pred = np.empty(n + 1, dtype=np.int64)
    for cell in range(n):
        pred[cell] = BLOCKED if known[cell] else FREE
    succ = pred.copy()
    pred[start] = succ[goal] = root
    forward, reverse = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    level = np.empty(n, dtype=np.int64)
    forward[0], reverse[0] = start, goal
    n_forward = n_reverse = 1
    meeting = -1
    while n_forward and n_reverse and meeting < 0:
        if n_forward <= n_reverse:
            n_forward, meeting = _grow_front(forward, n_forward, level, pred, succ, adjacency)
        else:
            n_reverse, meeting = _grow_front(reverse, n_reverse, level, succ, pred, adjacency)
    if meeting < 0:
        return UNREACHABLE
    # From the meeting cell back to the start, then on to the goal.
    back = 0
    cell = meeting
    while cell != root:
        level[back] = cell
        back += 1
        cell = pred[cell]
    length = 0
    for i in range(back - 2, -1, -1):  # the start (level[back - 1]) left out
        out[length] = level[i]
        length += 1
    cell = succ[meeting]
    while cell != root:
        out[length] = cell
        length += 1
        cell = succ[cell]
    return length


@numba.njit(cache=True)
def loop_erased(start: int, walk: np.ndarray, n_walk: int, n_cells: int, out: np.ndarray) -> int:
    """:func:`arp_agent.planner.loop_erased`: ``walk[:n_walk]`` (cells below ``n_cells``) with
    its cycles cut out, into ``out``; returns the length."""
    index = np.full(n_cells, -2, dtype=np.int64)  # -2: not on the route; the start: -1
    index[start] = -1
    length = 0
    for i in range(n_walk):
        cell = walk[i]
        if index[cell] != -2:
            cut = index[cell] + 1
            for j in range(cut, length):
                index[out[j]] = -2
            length = cut
        else:
            index[cell] = length
            out[length] = cell
            length += 1
    return length


@numba.njit(cache=True)
def plan(
    start: int,
    goal: int,
    method: int,
    size: int,
    known: np.ndarray,
    moves: np.ndarray,
    adjacency: np.ndarray,
    minus_xi: float,
    distance: np.ndarray,
    repulsion: np.ndarray,
    scores: np.ndarray,
    field_work: int,
    out: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:meth:`Planner.plan` from ``start`` to ``goal`` avoiding ``known``: the route's
    length, written into ``out`` (at least ``size**2`` long), or :data:`UNREACHABLE`,
    :data:`NEAR_TIE` or :data:`DEAR_FIELD`. ``scores``: the field towards ``goal`` (the
    Python planner keeps its fields), or empty to work it out here, unless that takes more
    than ``field_work`` subtractions (obstacles x the cells each repels): then
    :data:`DEAR_FIELD`, and the caller passes the field in."""
    if known[goal] or known[start]:
        return UNREACHABLE
    if start == goal:
        return 0
    if method == SHORTEST:
        return shortest(start, goal, known, adjacency, out)
    n = known.size
    if scores.size == 0:
        if np.count_nonzero(known) * repulsion.shape[1] > field_work:
            return DEAR_FIELD
        scores = field(goal, size, known, minus_xi, distance, repulsion)
    walk = np.empty(2 * n, dtype=np.int64)
    visited = np.zeros(n, dtype=np.bool_)
    visited[start] = True
    n_walk = 0
    here = start
    while here != goal:
        best, top, near = -1, 0.0, False
        for cell in moves[here]:
            if cell < 0:
                break
            if not known[cell]:
                score = scores[cell]
                if best < 0:
                    best, top = cell, score
                elif score > top:
                    near = score - top <= TIE
                    best, top = cell, score
        if near:
            return NEAR_TIE
        if best < 0 or visited[best]:
            # A dead end or a cycle of the field: finish with a shortest path.
            rest = shortest(here, goal, known, adjacency, walk[n_walk:])
            if rest == UNREACHABLE:
                return UNREACHABLE
            return loop_erased(start, walk, n_walk + rest, n, out)
        walk[n_walk] = best
        n_walk += 1
        visited[best] = True
        here = best
    out[:n_walk] = walk[:n_walk]
    return n_walk
