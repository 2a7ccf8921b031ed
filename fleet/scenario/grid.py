"""The grid of a scenario: its size and its obstacles, as coordinates, an ASCII map or a draw
(made when the scenario is validated, around its robots and stations: ``GridSpec.with_drawn``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Self

import networkx as nx
from pydantic import Field, PrivateAttr, StrictInt, StrictStr, model_validator

from arp_agent.world import Cell
from fleet.scenario.base import Frozen, GridCell, Problem, Seed, outside, raise_problems

MAX_SIZE = 256
"""Largest grid side accepted (the checks build a graph of every cell)."""

FREE = "."
OBSTACLE = "#"
OPEN = "o"
"""Open floor in an ASCII map: free, and wide enough that robots pass each other there (any
number of robots may share the cell, as at a station)."""

OBSTACLE_FORMS = ("obstacles", "ascii", "random")
"""The ways to give a grid's obstacles; a grid uses exactly one."""


class RandomObstacles(Frozen):
    """``random: {count: 12, seed: 3}``: obstacles drawn by ``np.random.default_rng(seed)`` off
    the written positions, again until all of them are connected (generated robots: the stations,
    with room for the robots), at most :data:`fleet.scenario.draw.ATTEMPTS` times."""

    count: StrictInt = Field(ge=0)
    seed: Seed


class GridSpec(Frozen):
    """A square grid and its static obstacles: coordinates, an ASCII map or a random draw."""

    size: StrictInt = Field(gt=0, le=MAX_SIZE)
    """Side of the square grid, in cells."""
    obstacles: tuple[GridCell, ...] | None = None
    """Obstacle cells ``[x, y]``; give this, :attr:`ascii` or :attr:`random`."""
    ascii: StrictStr | None = None
    """A map of ``size`` lines of ``size`` characters, ``.`` free, ``#`` obstacle and ``o`` open
    floor (free, robots pass each other); line 1 is y = 0 and the column is x. Blank lines and
    surrounding spaces are ignored."""
    random: RandomObstacles | None = None
    """Obstacles drawn at random when the scenario is validated (see :class:`RandomObstacles`)."""

    _drawn: frozenset[Cell] | None = PrivateAttr(None)
    """The random obstacles, once the scenario has drawn them."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        raise_problems(list(self._problems()))
        return self

    def _problems(self) -> Iterator[Problem]:
        given = [form for form in OBSTACLE_FORMS if getattr(self, form) is not None]
        if len(given) == 3:
            yield Problem(("random",), "give one of 'obstacles', 'ascii' and 'random', not all")
        elif len(given) == 2:
            yield Problem((given[1],), f"give either {given[0]!r} or {given[1]!r}, not both")
        elif not given:
            forms = "'obstacles: [[x, y], ...]', as 'ascii:' or as 'random: {count: N, seed: S}'"
            yield Problem((), f"give the obstacles, as {forms}")
        elif self.ascii is not None:
            yield from self._ascii_problems(self.ascii)
        elif self.obstacles is not None:
            yield from self._obstacle_problems(self.obstacles)

    def _ascii_problems(self, text: str) -> Iterator[Problem]:
        rows = _ascii_rows(text)
        if len(rows) != self.size:
            yield Problem(("ascii",), f"the map has {len(rows)} rows, expected {self.size}")
        for y, row in enumerate(rows):
            if len(row) != self.size:
                yield Problem(("ascii",), f"row {y} has {len(row)} columns, expected {self.size}")
            if bad := ", ".join(repr(ch) for ch in sorted(set(row) - {FREE, OBSTACLE, OPEN})):
                message = (
                    f"row {y} has {bad}: use {FREE!r} for free, {OBSTACLE!r} for obstacle "
                    f"and {OPEN!r} for open floor"
                )
                yield Problem(("ascii",), message)

    def _obstacle_problems(self, obstacles: tuple[Cell, ...]) -> Iterator[Problem]:
        first_at: dict[Cell, int] = {}
        for i, cell in enumerate(obstacles):
            if off := outside(cell, self.size):
                yield Problem(("obstacles", i), off)
            elif cell in first_at:
                message = f"{cell} is listed twice (also obstacles[{first_at[cell]}])"
                yield Problem(("obstacles", i), message)
            else:
                first_at[cell] = i

    def fixed_cells(self) -> frozenset[Cell]:
        """The obstacles written in the file (none for a random grid)."""
        if self.obstacles is not None:
            return frozenset(self.obstacles)
        rows = _ascii_rows(self.ascii or "")
        return frozenset(
            (x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch == OBSTACLE
        )

    def open_cells(self) -> frozenset[Cell]:
        """The open floor of an ASCII map (``o``): cells any number of robots may share."""
        rows = _ascii_rows(self.ascii or "")
        return frozenset(
            (x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch == OPEN
        )

    def cells(self) -> frozenset[Cell]:
        """The obstacle cells; ``ValueError`` for random ones no scenario drew (a bare grid)."""
        if self.random is None:
            return self.fixed_cells()
        if self._drawn is None:
            raise ValueError(
                "the random obstacles of a grid are drawn by its scenario: "
                "use Scenario.obstacle_cells() or the scenario's grid"
            )
        return self._drawn

    def with_drawn(self, cells: frozenset[Cell]) -> GridSpec:
        """A copy of this random grid holding its drawn obstacles ``cells``."""
        grid = self.model_copy()
        grid._drawn = cells
        return grid

    def free_graph(self) -> nx.Graph:
        """The 4-connected graph of the free cells, nodes ``(x, y)``."""
        graph = nx.grid_2d_graph(self.size, self.size)
        graph.remove_nodes_from(self.cells())
        return graph


def _ascii_rows(text: str) -> list[str]:
    """The non-blank lines of an ASCII map, stripped: YAML block scalars add a final newline."""
    return [line.strip() for line in text.splitlines() if line.strip()]
