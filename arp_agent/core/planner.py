"""Route planning on a robot's known map: the APF of eq 1-3 and Algorithm 2, always ending.

A free cell q scores ``-xi * rho(q, g) - sum_j eta * (1/d_j - 1/rho0)`` over the known
obstacles j with ``0 < d_j < rho0`` (Khatib's repulsion: our reading of eq 2). The walk steps
to the best 4-neighbour (the first in MOVES order among scores equal to 9 digits); on a
revisit or a dead end the rest is networkx's bidirectional shortest path on the known map and
the walk's cycles are cut out, so every plan ends. Cells are numbers, ``x * size + y``; the
``world`` is ``(cells, planners, repulsion, distance, sets)`` (:mod:`.world_arrays`).
"""

from __future__ import annotations

import math

import numpy as np

from arp_agent.core.jit import jit

UNREACHABLE = -1
"""What :func:`plan` returns instead of a route's length when there is no route."""
APF, SHORTEST = 0, 1
"""Planner methods: the paper's field (with the shortest-path finish), or shortest paths."""
FREE, BLOCKED = -1, -2
"""A cell's entry in a search's tables before it is seen (a seen cell holds a cell number)."""
TIE = 1e-8
"""Scores this close may round to the same 9 digits: then the walk compares rounded scores."""


@jit
def grid_size(world: tuple) -> int:
    """The side of the world's grid (its distance table spans ``2 size - 1`` offsets)."""
    distance = world[3]
    return (distance.shape[0] + 1) // 2


@jit
def field(goal: int, known: np.ndarray, world: tuple, planner: int) -> np.ndarray:
    """The field towards cell ``goal`` with the obstacles ``known`` (a mask): the attraction
    ``-xi * rho`` from the distance table, then each obstacle's repulsion, the obstacles in
    ascending order, so each cell's sum rounds the same however they were found. The last
    entry is scratch, where the repulsion meant for cells off the grid goes."""
    _, planners, repulsion, distance, _ = world
    size = grid_size(world)
    n_cells = size * size
    minus_xi = planners[planner]["minus_xi"]
    scores = np.empty(n_cells + 1)
    first_x, first_y = size - 1 - goal // size, size - 1 - goal % size
    for x in range(size):
        for y in range(size):
            scores[x * size + y] = minus_xi * distance[first_x + x, first_y + y]
    scores[n_cells] = 0.0
    offsets = repulsion[planner]
    for obstacle in range(n_cells):
        if known[obstacle]:
            ox, oy = obstacle // size, obstacle % size
            for j in range(planners[planner]["pushes"]):
                x, y = ox + int(offsets[j, 0]), oy + int(offsets[j, 1])
                cell = x * size + y if 0 <= x < size and 0 <= y < size else n_cells
                scores[cell] -= offsets[j, 2]
    return scores


@jit
def rounded(x: float) -> float:
    """``round(x, 9)`` as Python computes it: the exact value of ``x`` rounded half to even
    at the 9th decimal, then the nearest float. The product by 1e9 is made exact by Dekker's
    split (``x * 1e9 = p + e`` exactly), so the rounding sees the true decimal digits."""
    magnitude = abs(x)
    if not magnitude < 8388608.0:  # 2**23 (floats 2**-29 apart, over 1e-9), inf, nan: x itself
        return x
    p = magnitude * 1e9
    if p < 0.5:
        return math.copysign(0.0, x)
    c = 134217729.0 * magnitude  # Veltkamp's split of both factors, 2**27 + 1
    high = c - (c - magnitude)
    low = magnitude - high
    c = 134217729.0 * 1e9
    high_b = c - (c - 1e9)
    low_b = 1e9 - high_b
    e = ((high * high_b - p) + high * low_b + low * high_b) + low * low_b
    whole = math.floor(p)
    if p >= 4503599627370496.0:  # 2**52: p is whole, and only an error of exactly 1/2 ties
        if abs(e) == 0.5 and whole % 2.0 == 1.0:
            whole += 1.0 if e > 0.0 else -1.0
    else:
        half = (p - whole) - 0.5  # exact: both are multiples of p's ulp, at most 1/2
        if half > 0.0 or (half == 0.0 and e > 0.0):
            whole += 1.0
        elif half == 0.0 and e == 0.0 and whole % 2.0 == 1.0:
            whole += 1.0  # an exact half: to even
    value = whole / 1e9
    return -value if x < 0.0 else value


@jit
def _grow_front(
    front: np.ndarray,
    size: int,
    level: np.ndarray,
    mine: np.ndarray,
    other: np.ndarray,
    cells: np.ndarray,
) -> tuple[int, int]:
    """One level of one side of :func:`shortest` (``mine`` its predecessors, ``other`` the
    other side's): ``front`` becomes the next level; (its size, the cell where the two sides
    met or -1). The search stops at the first cell the other side has seen, as networkx's."""
    level[:size] = front[:size]
    grown = 0
    for i in range(size):
        v = level[i]
        for w in cells[v]["search"]:
            if w < 0:
                break
            if mine[w] == FREE:
                mine[w] = v
                if other[w] >= 0:
                    return grown, w
                front[grown] = w
                grown += 1
    return grown, -1


@jit
def hops(source: int, blocked: np.ndarray, size: int) -> np.ndarray:
    """Moves from cell ``source`` to every cell of a ``size`` x ``size`` grid over the cells
    not ``blocked`` (a mask), by breadth-first search; :data:`UNREACHABLE` where none lead."""
    moves = np.full(size * size, UNREACHABLE, np.int64)
    queue = np.empty(size * size, np.int64)
    moves[source], queue[0] = 0, source
    head, tail = 0, 1
    while head < tail:
        cell = queue[head]
        head += 1
        x, y = cell // size, cell % size
        for near, inside in (
            (cell - size, x > 0),
            (cell + size, x < size - 1),
            (cell - 1, y > 0),
            (cell + 1, y < size - 1),
        ):
            if inside and moves[near] == UNREACHABLE and not blocked[near]:
                moves[near] = moves[cell] + 1
                queue[tail] = near
                tail += 1
    return moves


@jit
def shortest(start: int, goal: int, known: np.ndarray, cells: np.ndarray, out: np.ndarray) -> int:
    """networkx's bidirectional breadth-first search from ``start`` to ``goal`` over the cells
    not in ``known``. The route (``start`` left out) goes into ``out``; returns its length, or
    :data:`UNREACHABLE`."""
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
            n_forward, meeting = _grow_front(forward, n_forward, level, pred, succ, cells)
        else:
            n_reverse, meeting = _grow_front(reverse, n_reverse, level, succ, pred, cells)
    if meeting < 0:
        return UNREACHABLE
    back = 0  # from the meeting cell back to the start, then on to the goal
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


@jit
def loop_erased(start: int, walk: np.ndarray, n_walk: int, out: np.ndarray) -> int:
    """``walk[:n_walk]`` with its cycles cut out, into ``out``: a simple route from ``start``
    to the same end (a greedy walk into a dead end and a shortest path back out of it revisit
    cells; a plan has no reason to send the robot in and out again). Returns its length."""
    index = np.full(out.size + 1, -2, dtype=np.int64)  # -2: not on the route; the start: -1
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


@jit
def _best_step(here: int, known: np.ndarray, scores: np.ndarray, cells: np.ndarray) -> int:
    """Algorithm 2's next cell from ``here``: the free neighbour with the highest score
    rounded to 9 digits, the first in MOVES order among equals; -1 for none. Rounding is
    monotone, so it can only change the pick where a later neighbour beat the best so far by
    less than :data:`TIE`: only then are the scores rounded."""
    best, top, near = -1, 0.0, False
    for cell in cells[here]["walk"]:
        if cell < 0:
            break
        if not known[cell]:
            score = scores[cell]
            if best < 0:
                best, top = cell, score
            elif score > top:
                near = score - top <= TIE
                best, top = cell, score
    if not near:
        return best
    best, top = -1, 0.0
    for cell in cells[here]["walk"]:
        if cell < 0:
            break
        if not known[cell]:
            score = rounded(scores[cell])
            if best < 0 or score > top:
                best, top = cell, score
    return best


@jit
def plan(
    start: int, goal: int, known: np.ndarray, world: tuple, planner: int, out: np.ndarray
) -> int:
    """The route from ``start`` to ``goal`` avoiding the obstacles ``known`` with planner
    ``planner`` of ``world``, written into ``out`` (at least ``size**2`` long): its length, or
    :data:`UNREACHABLE` (an end on an obstacle, or no way through)."""
    if known[goal] or known[start]:
        return UNREACHABLE
    if start == goal:
        return 0
    cells, planners, _, _, _ = world
    if planners[planner]["method"] == SHORTEST:
        return shortest(start, goal, known, cells, out)
    scores = field(goal, known, world, planner)
    n = known.size
    walk = np.empty(2 * n, dtype=np.int64)
    visited = np.zeros(n, dtype=np.bool_)
    visited[start] = True
    n_walk = 0
    here = start
    while here != goal:
        best = _best_step(here, known, scores, cells)
        if best < 0 or visited[best]:  # a dead end or a cycle of the field: finish shortest
            rest = shortest(here, goal, known, cells, walk[n_walk:])
            if rest == UNREACHABLE:
                return UNREACHABLE
            return loop_erased(start, walk, n_walk + rest, out)
        walk[n_walk] = best
        n_walk += 1
        visited[best] = True
        here = best
    out[:n_walk] = walk[:n_walk]
    return n_walk
