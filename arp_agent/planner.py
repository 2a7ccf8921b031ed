"""Route planning on the robot's known map: the APF of eq 1-3 / Algorithm 2, always ending.

The field's score of a free cell q is ``-xi * rho(q, g) - sum_j eta * (1/d_j - 1/rho0)`` over
the known obstacles j with ``d_j < rho0`` (eq 1 plus Khatib's repulsion, our reading of the
garbled eq 2). Algorithm 2 steps to the 4-neighbour with the highest score. A greedy field has
local minima and cycles on a grid, so the moment it would revisit a cell or has no free
neighbour, the rest of the route is a shortest path on the known map (networkx's search, as
:mod:`arp_agent.grid_paths` runs it), and the cycles
the walk made are cut out. Either way a plan ends, with a simple route or with ``None`` for
"unreachable", in at most ``size**2`` greedy steps.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable

import networkx as nx
import numpy as np

from arp_agent.config import ApfConfig
from arp_agent.grid_paths import GridPaths
from arp_agent.world import Cell, neighbours

Route = list[Cell]
"""The cells to move through, the goal last, the current cell not included."""


def apf_scores(size: int, goal: Cell, obstacles: Iterable[Cell], config: ApfConfig) -> np.ndarray:
    """The field's score of every cell, indexed ``[x, y]`` (obstacle cells included)."""
    xs, ys = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    scores = -config.xi * np.hypot(xs - goal[0], ys - goal[1])
    ox, oy = np.array(sorted(obstacles), dtype=np.int64).reshape(-1, 2).T
    dx, dy, push = _repulsion(config.eta, config.rho0)
    # Every (obstacle, offset) pair, obstacle by obstacle in sorted order: subtract.at applies
    # them one at a time in that order, so each cell sums its terms in the order the obstacles
    # sort in, and the float rounding does not depend on the order they were found in.
    x = (ox[:, None] + dx[None, :]).ravel()
    y = (oy[:, None] + dy[None, :]).ravel()
    terms = np.broadcast_to(push, (len(ox), len(push))).ravel()
    inside = (x >= 0) & (x < size) & (y >= 0) & (y < size)
    np.subtract.at(scores, (x[inside], y[inside]), terms[inside])
    return scores


@functools.cache
def _repulsion(eta: float, rho0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells an obstacle repels, as offsets from it, and what it takes off each: eta
    (1/d - 1/rho0) for 0 < d < rho0 (only those: farther cells feel nothing)."""
    reach = math.ceil(rho0)
    offsets = np.arange(-reach, reach + 1)
    dx, dy = (a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij"))
    d = np.hypot(dx, dy)
    near = (d > 0) & (d < rho0)
    push = eta * (1.0 / d[near] - 1.0 / rho0)
    for array in (dx, dy, push):
        array.flags.writeable = False
    return dx[near], dy[near], push


def loop_erased(start: Cell, walk: Route) -> Route:
    """``walk`` with its cycles cut out: a simple route from ``start`` to the same end.

    A greedy walk that runs into a dead end and a shortest path back out of it revisit cells;
    a plan has no reason to send the robot in and out again.
    """
    route: Route = []
    index = {start: -1}
    for cell in walk:
        if cell in index:
            cut = index[cell] + 1
            for dropped in route[cut:]:
                del index[dropped]
            del route[cut:]
        else:
            index[cell] = len(route)
            route.append(cell)
    return route


def known_graph(size: int, obstacles: Iterable[Cell]) -> nx.Graph:
    """The 4-connected grid graph without the given obstacle cells."""
    graph = nx.grid_2d_graph(size, size)
    graph.remove_nodes_from(list(obstacles))
    return graph


class Planner:
    """Plans routes for one known map; remembers what it planned, since plans are pure.

    ``method`` is ``"apf"`` (the paper's field with the fallback) or ``"shortest"`` (shortest
    paths only, for the oracle). Results are cached per (obstacle set, start, goal): a robot
    rediscovers the same obstacles episode after episode and asks the same questions again.
    """

    FIELD_LIMIT = 1024
    """Fields kept (one float per cell each: 32 KiB on 64x64): the robots of a fleet on a large
    map would otherwise fill memory with fields for obstacle sets they never meet again."""
    ROUTE_LIMIT = 1 << 16
    """Routes kept: small, and each saves a plan."""

    def __init__(self, size: int, config: ApfConfig, method: str = "apf") -> None:
        if method not in ("apf", "shortest"):
            raise ValueError(f'"method" must be "apf" or "shortest", got {method!r}.')
        self.size = size
        self.config = config
        self.method = method
        self._paths = GridPaths(size)
        self._fields: dict[tuple[frozenset[Cell], Cell], np.ndarray] = {}
        self._routes: dict[tuple[frozenset[Cell], Cell, Cell], Route | None] = {}

    def plan(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        """The route from ``start`` to ``goal`` avoiding ``obstacles``, or ``None``."""
        key = (obstacles, start, goal)
        if key not in self._routes:
            _bounded(self._routes, self.ROUTE_LIMIT)
            self._routes[key] = self._plan(start, goal, obstacles)
        route = self._routes[key]
        return None if route is None else list(route)

    def _plan(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        if goal in obstacles or start in obstacles:
            return None
        if start == goal:
            return []
        if self.method == "shortest":
            return self._paths.route(start, goal, obstacles)
        return self._apf_route(start, goal, obstacles)

    def _apf_route(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        scores = self._field(obstacles, goal)
        route: Route = []
        visited = {start}
        here = start
        while here != goal:
            free = [c for c in neighbours(here, self.size) if c not in obstacles]
            # Rounded, so scores equal but for float noise tie, and the first in MOVES order wins.
            best = max(free, key=lambda c: round(float(scores[c]), 9), default=None)
            if best is None or best in visited:
                # Dead end or a cycle of the greedy field: finish with a shortest path.
                rest = self._paths.route(here, goal, obstacles)
                return None if rest is None else loop_erased(start, route + rest)
            route.append(best)
            visited.add(best)
            here = best
        return route

    def _field(self, obstacles: frozenset[Cell], goal: Cell) -> np.ndarray:
        key = (obstacles, goal)
        if key not in self._fields:
            _bounded(self._fields, self.FIELD_LIMIT)
            self._fields[key] = apf_scores(self.size, goal, obstacles, self.config)
        return self._fields[key]


def _bounded(cache: dict, limit: int) -> None:
    """Make room in a cache of pure results: start afresh when full (answers stay the same)."""
    if len(cache) >= limit:
        cache.clear()
