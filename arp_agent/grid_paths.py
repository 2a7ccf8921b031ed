"""The grid as numbered cells, and shortest paths on it minus a set of blocked cells.

Cell ``(x, y)`` is number ``x * size + y``. Planning runs on these numbers: a set of blocked
cells becomes a list indexed by number (:data:`FREE` or :data:`BLOCKED`), which the search
copies as its table of visited cells, so one list lookup answers "blocked?" and "seen?".

networkx's ``shortest_path`` on a ``restricted_view`` of the grid is what the planner used;
on a fleet's many map versions the view's filtering of every neighbour lookup was most of the
planning time. :class:`GridPaths` runs the same bidirectional breadth-first search as
networkx's ``bidirectional_shortest_path`` (same fronts, same order of neighbours, those of
``nx.grid_2d_graph``), so it returns the very same route, over plain adjacency lists with the
blocked cells skipped by the mask.
"""

from __future__ import annotations

from collections.abc import Iterable

import networkx as nx

from arp_agent.world import Cell, neighbours

FREE, BLOCKED = -1, -2
"""A cell's entry in a :data:`Mask`; a search's tables hold a cell number where one was seen."""

Mask = list[int]
"""One entry per numbered cell: :data:`FREE` or :data:`BLOCKED`."""


class GridPaths:
    """Shortest routes on a ``size`` x ``size`` 4-connected grid avoiding given cells."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.cells: tuple[Cell, ...] = tuple((x, y) for x in range(size) for y in range(size))
        """Cell of each number."""
        grid = nx.grid_2d_graph(size, size)
        # networkx's own neighbour order: ties between equal routes break as they did.
        self.adjacency: tuple[tuple[int, ...], ...] = tuple(
            tuple(self.number(w) for w in grid[cell]) for cell in self.cells
        )
        self.moves: tuple[tuple[int, ...], ...] = tuple(
            tuple(self.number(w) for w in neighbours(cell, size)) for cell in self.cells
        )
        """Each cell's in-grid neighbours in :data:`~arp_agent.world.MOVES` order (the APF
        walk's tie order, which is not networkx's)."""

    def number(self, cell: Cell) -> int:
        """The number of an in-grid cell."""
        return cell[0] * self.size + cell[1]

    def inside(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid."""
        return 0 <= cell[0] < self.size and 0 <= cell[1] < self.size

    def mask(self, blocked: Iterable[Cell]) -> Mask:
        """The mask of ``blocked`` (cells off the grid are ignored)."""
        mask = [FREE] * (self.size * self.size)
        size = self.size
        for x, y in blocked:
            if 0 <= x < size and 0 <= y < size:
                mask[x * size + y] = BLOCKED
        return mask

    def route(self, start: Cell, goal: Cell, blocked: Iterable[Cell]) -> list[Cell] | None:
        """A shortest route from ``start`` to ``goal`` (``start`` excluded, ``goal`` last) not
        entering ``blocked``; ``None`` if there is none. Both ends must be off ``blocked``."""
        if not (self.inside(start) and self.inside(goal)):
            return None
        found = self.route_numbers(self.number(start), self.number(goal), self.mask(blocked))
        return None if found is None else [self.cells[i] for i in found]

    def route_numbers(self, start: int, goal: int, blocked: Mask) -> list[int] | None:
        """:meth:`route` on cell numbers and a mask."""
        if start == goal:
            return []
        meeting = self._meet(start, goal, blocked)
        if meeting is None:
            return None
        pred, succ, cell = meeting
        root = len(pred)
        path = [cell]
        while (cell := pred[cell]) != root:
            path.append(cell)
        path.reverse()
        cell = path[-1]
        while (cell := succ[cell]) != root:
            path.append(cell)
        return path[1:]

    def _meet(self, source: int, target: int, blocked: Mask) -> tuple[Mask, Mask, int] | None:
        """networkx's ``_bidirectional_pred_succ`` over the grid minus ``blocked``: the
        predecessors from ``source``, the successors towards ``target`` (the ends marked with
        the number of cells) and the cell where the two searches met."""
        adjacency = self.adjacency
        root = len(blocked)
        pred, succ = blocked.copy(), blocked.copy()  # seen: a cell number; else FREE / BLOCKED
        pred[source] = succ[target] = root
        forward, reverse = [source], [target]
        # A cell is checked against the other side only when first seen: one seen before on
        # this side cannot be on the other, or the search would have ended when it got there.
        while forward and reverse:
            if len(forward) <= len(reverse):
                level, forward = forward, []
                for v in level:
                    for w in adjacency[v]:
                        if pred[w] == FREE:
                            pred[w] = v
                            if succ[w] >= 0:
                                return pred, succ, w
                            forward.append(w)
            else:
                level, reverse = reverse, []
                for v in level:
                    for w in adjacency[v]:
                        if succ[w] == FREE:
                            succ[w] = v
                            if pred[w] >= 0:
                                return pred, succ, w
                            reverse.append(w)
        return None
