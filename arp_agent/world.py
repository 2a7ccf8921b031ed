"""The static world one robot lives in: a square grid, obstacles, start, destination, station."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

Cell = tuple[int, int]
"""A grid cell ``(x, y)`` with ``0 <= x, y < size``."""

MOVES: tuple[Cell, ...] = ((1, 0), (-1, 0), (0, 1), (0, -1))
"""The four moves +x, -x, +y, -y; this order also breaks ties between equally good moves."""


def neighbours(cell: Cell, size: int) -> Iterator[Cell]:
    """Yield the in-grid 4-neighbours of ``cell`` in :data:`MOVES` order."""
    x, y = cell
    for dx, dy in MOVES:
        nx, ny = x + dx, y + dy
        if 0 <= nx < size and 0 <= ny < size:
            yield (nx, ny)


@dataclass(frozen=True)
class World:
    """The ground truth of one single-robot scenario; the robot discovers ``obstacles`` by
    bumping (Algorithm 1), unless its sensing is set to the full map."""

    size: int
    """Side of the square grid, in cells."""
    obstacles: frozenset[Cell]
    start: Cell
    """Where the robot starts every episode, with a full battery."""
    destination: Cell
    """D, the goal of the task."""
    station: Cell
    """BCS, the battery charging station."""

    def __post_init__(self) -> None:
        if self.size <= 0:
            raise ValueError(f'"size" must be > 0, got {self.size}.')
        if outside := sorted(cell for cell in self.obstacles if not self.inside(cell)):
            raise ValueError(
                f'"obstacles" {outside[0]} is outside the {self.size}x{self.size} grid.'
            )
        for name in ("start", "destination", "station"):
            cell = getattr(self, name)
            if not self.inside(cell):
                raise ValueError(f'"{name}" {cell} is outside the {self.size}x{self.size} grid.')
            if cell in self.obstacles:
                raise ValueError(f'"{name}" {cell} is on an obstacle.')
        if self.start == self.destination:
            raise ValueError(f'"destination" {self.destination} is the start: nothing to do.')

    def inside(self, cell: Cell) -> bool:
        """Whether ``cell`` lies on the grid."""
        return 0 <= cell[0] < self.size and 0 <= cell[1] < self.size

    @classmethod
    def build(
        cls, size: int, obstacles: Iterable[Cell], start: Cell, destination: Cell, station: Cell
    ) -> World:
        """Make a world from plain sequences (lists from YAML, say)."""
        return cls(
            size=size,
            obstacles=frozenset((int(x), int(y)) for x, y in obstacles),
            start=(int(start[0]), int(start[1])),
            destination=(int(destination[0]), int(destination[1])),
            station=(int(station[0]), int(station[1])),
        )
