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
        dx, dy, self._push = _repulsion(eta, rho0)
        xs, ys = np.divmod(np.arange(size * size), size)
        x, y = xs[:, None] + dx[None, :], ys[:, None] + dy[None, :]
        inside = (x >= 0) & (x < size) & (y >= 0) & (y < size)
        self._repelled = np.where(inside, x * size + y, size * size)
        """Row c: the cells obstacle c repels, in offset order (off the grid: the scratch)."""

    def scores(self, goal: Cell, obstacles: np.ndarray) -> np.ndarray:
        """The field towards ``goal`` with the known obstacles ``obstacles`` (cell numbers,
        ascending): ``-xi * rho(q, goal)`` minus each obstacle's repulsion, the obstacles
        subtracted in ascending order, so each cell's sum rounds the same however they were
        found."""
        size = self.size
        first_x, first_y = size - 1 - goal[0], size - 1 - goal[1]
        window = self._distance[first_x : first_x + size, first_y : first_y + size]
        field = np.empty(size * size + 1)
        np.multiply(-self.xi, window, out=field[:-1].reshape(size, size))
        # Every (obstacle, offset) pair, obstacle by obstacle: subtract.at applies them one at
        # a time, in that order.
        cells = self._repelled[obstacles].ravel()
        np.subtract.at(field, cells, np.tile(self._push, len(obstacles)))
        return field


@functools.lru_cache(maxsize=16)
def field_maker(size: int, xi: float, eta: float, rho0: float) -> FieldMaker:
    """The :class:`FieldMaker` of a grid size and APF settings, made once."""
    return FieldMaker(size, xi, eta, rho0)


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
