"""Shortest paths on the grid minus a set of obstacle cells, without building a graph per set.

networkx's ``shortest_path`` on a ``restricted_view`` of the grid is what the planner used;
on a fleet's many map versions the view's filtering of every neighbour lookup was most of the
planning time. :class:`GridPaths` runs the same bidirectional breadth-first search as
networkx's ``bidirectional_shortest_path`` (same fronts, same order of neighbours, those of
``nx.grid_2d_graph``), so it returns the very same route, over plain adjacency lists with the
obstacles skipped by a set lookup.
"""

from __future__ import annotations

from collections.abc import Container

import networkx as nx

from arp_agent.world import Cell


class GridPaths:
    """Shortest routes on a ``size`` x ``size`` 4-connected grid avoiding given cells."""

    def __init__(self, size: int) -> None:
        grid = nx.grid_2d_graph(size, size)
        # networkx's own neighbour order: ties between equal routes break as they did.
        self.adjacency: dict[Cell, tuple[Cell, ...]] = {cell: tuple(grid[cell]) for cell in grid}

    def route(self, start: Cell, goal: Cell, blocked: Container[Cell]) -> list[Cell] | None:
        """A shortest route from ``start`` to ``goal`` (``start`` excluded, ``goal`` last) not
        entering ``blocked``; ``None`` if there is none. Both ends must be off ``blocked``."""
        if start not in self.adjacency or goal not in self.adjacency:
            return None
        if start == goal:
            return []
        meeting = self._meet(start, goal, blocked)
        if meeting is None:
            return None
        pred, succ, cell = meeting
        path: list[Cell] = []
        at: Cell | None = cell
        while at is not None:
            path.append(at)
            at = pred[at]
        path.reverse()
        at = succ[path[-1]]
        while at is not None:
            path.append(at)
            at = succ[at]
        return path[1:]

    def _meet(
        self, source: Cell, target: Cell, blocked: Container[Cell]
    ) -> tuple[dict, dict, Cell] | None:
        """networkx's ``_bidirectional_pred_succ`` over the grid minus ``blocked``."""
        adjacency = self.adjacency
        pred: dict[Cell, Cell | None] = {source: None}
        succ: dict[Cell, Cell | None] = {target: None}
        forward, reverse = [source], [target]
        while forward and reverse:
            if len(forward) <= len(reverse):
                level, forward = forward, []
                for v in level:
                    for w in adjacency[v]:
                        if w in blocked:
                            continue
                        if w not in pred:
                            forward.append(w)
                            pred[w] = v
                        if w in succ:
                            return pred, succ, w
            else:
                level, reverse = reverse, []
                for v in level:
                    for w in adjacency[v]:
                        if w in blocked:
                            continue
                        if w not in succ:
                            succ[w] = v
                            reverse.append(w)
                        if w in pred:
                            return pred, succ, w
        return None
