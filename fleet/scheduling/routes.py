"""Route lengths on the true map, as a fleet manager knows them: what the station choice and
the dispatchers measure by."""

from __future__ import annotations

import itertools
from collections.abc import Collection, Sequence

import numpy as np

from arp_agent.core.planner import hops
from arp_agent.world import Cell

FIELDS_KEPT = 1024
"""Distance fields kept at once (one per cell measured from, ``size**2`` floats each); past
this many the cache starts again, so memory stays bounded whatever the stream."""


class Routes:
    """Shortest 4-connected route lengths between free cells (``inf``: no route), and from
    any cell to the charging stations."""

    def __init__(self, size: int, obstacles: Collection[Cell], stations: Sequence[Cell]) -> None:
        self.size, self.stations = size, list(stations)
        self.blocked = np.zeros(size * size, np.bool_)
        for x, y in obstacles:
            self.blocked[x * size + y] = True
        self._fields: dict[Cell, np.ndarray] = {}
        self.to_stations = np.array([self.field(cell) for cell in self.stations])
        """Route length from each station (a row) to every cell number (a column)."""

    def field(self, cell: Cell) -> np.ndarray:
        """Route length from ``cell`` to every cell, by cell number ``x * size + y``."""
        found = self._fields.get(cell)
        if found is None:
            if len(self._fields) >= FIELDS_KEPT:
                self._fields.clear()
            number = cell[0] * self.size + cell[1]
            found = np.full(self.size * self.size, np.inf)  # (none from an obstacle)
            if not self.blocked[number]:
                moves = hops(number, self.blocked, self.size)
                found[moves >= 0] = moves[moves >= 0]
            found.flags.writeable = False
            self._fields[cell] = found
        return found

    def length(self, a: Cell, b: Cell) -> float:
        """Route length from ``a`` to ``b``."""
        return float(self.field(a)[b[0] * self.size + b[1]])

    def legs(self, cells: tuple[Cell, ...]) -> float:
        """Route length through ``cells`` in order (a task's legs after its first)."""
        return sum((self.length(a, b) for a, b in itertools.pairwise(cells)), 0.0)

    def nearest_station(self, cell: Cell) -> tuple[int, float]:
        """The station with the shortest route from ``cell`` (the first of equals), and its
        route length."""
        column = self.to_stations[:, cell[0] * self.size + cell[1]]
        k = int(np.argmin(column))
        return k, float(column[k])
