"""The APF field of eq 1-3 over a whole grid, computed with a few array operations.

A field is built every time a robot learns an obstacle, so its cost is in the setup more than
in the arithmetic: the distances to every possible goal and each cell's repelled neighbours
are tables made once per grid, and a field is one slice of the first, scaled, minus one
``subtract.at`` over the rows of the second.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from arp_agent.world import Cell

TABLE_LIMIT = 1 << 22
"""Entries the table of repelled cells must stay under (32 MiB): past it (a large grid with a long
rho0) each field works out its obstacles' rows itself."""

ATTRACTION_BYTES = 8 << 20
"""Memory the attraction parts of every goal may take (a 10x10 grid's 100 take 80 KiB, a 32x32
grid's 1,024 take 8 MiB): on a grid that small a field starts as a copy of its goal's. On a
larger one each field works its attraction out: a cache holding only some goals would be
emptied again and again by a large fleet's many destinations."""


class FieldMaker:
    """Fields of one ``size`` x ``size`` grid and one (xi, eta, rho0), by cell number
    (``x * size + y``).

    A field has ``size**2 + 1`` entries: the last is scratch, where the repulsion meant for
    cells off the grid goes.
    """

    def __init__(self, size: int, xi: float, eta: float, rho0: float) -> None:
        self.size = size
        self.xi = xi
        span = np.arange(-(size - 1), size)
        # hypot(dx, dy) for every offset on the grid: the distance of [x, y] to goal g is the
        # window of this table at (size - 1 - gx, size - 1 - gy), the same float as computed
        # directly from x - gx and y - gy.
        self._distance = np.hypot(span[:, None], span[None, :])
        self._dx, self._dy, self._push = _repulsion(eta, rho0, math.copysign(1.0, eta))
        self._pushes = self._push[:0]
        """``_push`` repeated, as many times as the most obstacles a field has had: a field
        takes its first ``len(push) * obstacles`` entries."""
        every_goal = 8 * (size * size) * (size * size + 1)
        self._attractions: dict[Cell, np.ndarray] | None = (
            {} if every_goal <= ATTRACTION_BYTES else None
        )
        self._repelled: np.ndarray | None = None
        """Row c: the cells an obstacle at cell c repels, in offset order (off the grid: the
        scratch); made for every cell only where that table is small (:data:`TABLE_LIMIT`)."""
        if size * size * len(self._push) < TABLE_LIMIT:
            self._repelled = self._rows(*np.divmod(np.arange(size * size), size))

    @property
    def distance_table(self) -> np.ndarray:
        """hypot(dx, dy) at ``[dx + size - 1, dy + size - 1]`` for every offset on the grid."""
        return self._distance

    @property
    def repulsion(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The offsets (dx, dy) of the cells an obstacle repels and what it takes off each,
        in the order a field subtracts them."""
        return self._dx, self._dy, self._push

    def scores(self, goal: Cell, obstacles: np.ndarray) -> np.ndarray:
        """The field towards ``goal`` with the known obstacles ``obstacles`` (cell numbers on
        the grid, ascending): ``-xi * rho(q, goal)`` minus each obstacle's repulsion, the
        obstacles subtracted in ascending order, so each cell's sum rounds the same however
        they were found."""
        if self._repelled is not None:
            rows = self._repelled[obstacles]
        else:
            rows = self._rows(*np.divmod(obstacles, self.size))
        return self._repel(self._attraction(goal), rows)

    def _attraction(self, goal: Cell) -> np.ndarray:
        """:meth:`_attraction_of` ``goal``, as a fresh copy of the remembered one where every
        goal's fits in :data:`ATTRACTION_BYTES`."""
        if self._attractions is None or type(goal) is not tuple:  # (a list is no key)
            return self._attraction_of(goal)
        found = self._attractions.get(goal)
        if found is None:
            if len(self._attractions) > 2 * self.size * self.size:  # goals off the grid
                self._attractions.clear()
            found = self._attractions[goal] = self._attraction_of(goal)
        return found.copy()

    def scores_at(self, goal: Cell, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """:meth:`scores` for obstacles given as coordinates, in ``(x, y)`` order, on the grid
        or off it (an obstacle just off the grid still repels the cells near it)."""
        return self._repel(self._attraction(goal), self._rows(xs, ys))

    def _attraction_of(self, goal: Cell) -> np.ndarray:
        """``-xi * rho(q, goal)`` for every cell, and the scratch entry at 0."""
        size = self.size
        field = np.empty(size * size + 1)
        first_x, first_y = size - 1 - goal[0], size - 1 - goal[1]
        if 0 <= first_x < size and 0 <= first_y < size:
            distance = self._distance[first_x : first_x + size, first_y : first_y + size]
        else:  # a goal off the grid: beyond the table, the same hypot of the same integers
            xs, ys = np.divmod(np.arange(size * size), size)
            distance = np.hypot(xs - goal[0], ys - goal[1]).reshape(size, size)
        np.multiply(-self.xi, distance, out=field[:-1].reshape(size, size))
        field[-1] = 0.0
        return field

    def _repel(self, field: np.ndarray, rows: np.ndarray) -> np.ndarray:
        # Every (obstacle, offset) pair, obstacle by obstacle: subtract.at applies them one at
        # a time, in that order.
        wanted = len(self._push) * len(rows)
        if len(self._pushes) < wanted:
            self._pushes = np.tile(self._push, 2 * len(rows))
        np.subtract.at(field, rows.ravel(), self._pushes[:wanted])
        return field

    def _rows(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """The cells each obstacle at ``(xs[i], ys[i])`` repels, in offset order; those off
        the grid are the scratch entry."""
        size = self.size
        x, y = xs[:, None] + self._dx[None, :], ys[:, None] + self._dy[None, :]
        inside = (x >= 0) & (x < size) & (y >= 0) & (y < size)
        return np.where(inside, x * size + y, size * size)


def field_maker(size: int, xi: float, eta: float, rho0: float) -> FieldMaker:
    """The :class:`FieldMaker` of a grid size and APF settings, made once (0.0 and -0.0 apart:
    equal as keys, they can give zeros of another sign)."""
    signs = tuple(math.copysign(1.0, v) for v in (xi, eta, rho0))
    return _field_maker(size, xi, eta, rho0, signs)


@functools.lru_cache(maxsize=16)
def _field_maker(
    size: int, xi: float, eta: float, rho0: float, signs: tuple[float, ...]
) -> FieldMaker:
    return FieldMaker(size, xi, eta, rho0)


@functools.cache
def _repulsion(
    eta: float, rho0: float, eta_sign: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cells an obstacle repels, as offsets from it, and what it takes off each: eta
    (1/d - 1/rho0) for 0 < d < rho0 (only those: farther cells feel nothing). ``eta_sign``
    keeps eta = -0.0 apart from 0.0 in the cache."""
    reach = math.ceil(rho0)
    offsets = np.arange(-reach, reach + 1)
    dx, dy = (a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij"))
    d = np.hypot(dx, dy)
    near = (d > 0) & (d < rho0)
    push = eta * (1.0 / d[near] - 1.0 / rho0)
    for array in (dx, dy, push):
        array.flags.writeable = False
    return dx[near], dy[near], push
