"""The compiled planner (:mod:`arp_agent.compiled_planner`) as a
:class:`~arp_agent.planner.Planner` uses it: its arrays, the known maps as masks, and numba
imported only when it is worth it.

A :class:`~arp_agent.planner.Planner` plans through :class:`CompiledRoutes` where numba is
installed and once it is worth loading (:data:`START_SECONDS`): the same routes, cell for
cell (``tests/test_compiled_planner.py``), at a fraction of the Python walk's cost. A walk
the compiled planner leaves to Python (two scores within float noise, which Python compares
rounded) and every plan without numba take the Python walk. This module imports no numba
itself.
"""

from __future__ import annotations

import importlib
import os
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from arp_agent.fields import FieldMaker
from arp_agent.grid_paths import GridPaths
from arp_agent.world import Cell

PURE_PYTHON = "ARP_FLEET_PURE_PYTHON"
"""Set (to anything but ``""`` or ``0``), this environment variable keeps numba out: the Python
loop and walk run, the same results, slower, and without numba's 100 MiB or so."""


def load_compiled() -> ModuleType | None:
    """:mod:`arp_agent.compiled_loop` (the compiled episode loop and planner), or ``None``
    without numba, with a numba that does not load (too old for the numpy installed), or with
    :data:`PURE_PYTHON` set. Imported when first asked for: numba takes about 0.2 s to import
    and 0.3 s more to load its first function, which commands that plan nothing need not
    pay."""
    if os.environ.get(PURE_PYTHON, "") not in ("", "0"):
        return None
    try:
        return importlib.import_module("arp_agent.compiled_loop")
    except ImportError:
        return None
    except Exception as error:  # numba found but failing (one with nowhere to cache raises)
        if not _FAILED:
            _FAILED.append(error)
            warnings.warn(
                f"numba did not load ({type(error).__name__}: {error}); the Python episode loop "
                f"and planner run instead, the same results, slower. {PURE_PYTHON}=1 says so "
                "without trying.",
                RuntimeWarning,
                stacklevel=2,
            )
        return None


_FAILED: list[Exception] = []
"""The error numba failed to load with, once it has (it is said once)."""

START_SECONDS = 0.5
"""About what numba's start costs a process (its import and loading the planner's machine
code from its cache). A process loads the compiled planner (and a fleet env its compiled
step) once its Python planning and fleet steps have taken this long, or at once if numba is
loaded already: a short command on a small map (where Python plans in microseconds) never
pays it, and a long run pays at most twice what loading it at the start would have cost."""

_PYTHON_PLANNING = [0.0]
"""Seconds this process has spent in Python plans and fleet steps since it began (while
undecided)."""


def worth_compiling() -> bool:
    """Whether a planner should plan through the compiled planner now (see
    :data:`START_SECONDS`)."""
    return _PYTHON_PLANNING[0] >= START_SECONDS or "arp_agent.compiled_loop" in sys.modules


def planned_in_python(seconds: float) -> None:
    """Count ``seconds`` of Python planning (or of a fleet's Python step) towards
    :data:`START_SECONDS`."""
    _PYTHON_PLANNING[0] += seconds


def enlarged(array: np.ndarray, shape: tuple[int, ...], used: int, fill: float = 0) -> np.ndarray:
    """A ``shape`` array of ``array``'s type, filled with ``fill``, with ``array``'s first
    ``used`` rows (all their columns) copied into its corner: a table grown."""
    grown = np.full(shape, fill, dtype=array.dtype)
    grown[(slice(0, used), *(slice(0, n) for n in array.shape[1:]))] = array[:used]
    return grown


FIELD_WORK = 16
"""Repulsions (obstacles x the cells each repels) a cell that the compiled planner works a
field out with; a field that takes more (a long reach over many obstacles) is the Python
planner's, which keeps its fields: worked out afresh for every plan, a 256x256 field with a
reach of 16 costs ten times the Python planner's plan."""

NO_FIELD = np.zeros(0)
"""An empty field: the compiled planner works it out."""


@dataclass(frozen=True)
class PlannerArrays:
    """What :func:`arp_agent.compiled_planner.plan` needs of a planner, as arrays."""

    method: int
    size: int
    moves: np.ndarray
    """Each cell's neighbours in MOVES order (the walk's), padded with -1."""
    adjacency: np.ndarray
    """Each cell's neighbours in networkx's order (the search's), padded with -1."""
    minus_xi: float
    distance: np.ndarray
    repulsion: np.ndarray
    """dx, dy and push of :attr:`FieldMaker.repulsion`, one row each."""
    loop: ModuleType
    """:mod:`arp_agent.compiled_loop`, whose ``plan`` these are for."""

    @classmethod
    def of(
        cls, paths: GridPaths, maker: FieldMaker, method: str, loop: ModuleType
    ) -> PlannerArrays:
        return cls(
            method=loop.SHORTEST if method == "shortest" else loop.APF,
            size=paths.size,
            moves=_padded(paths.moves),
            adjacency=_padded(paths.adjacency),
            minus_xi=-maker.xi,
            distance=np.ascontiguousarray(maker.distance_table, dtype=np.float64),
            repulsion=np.array(maker.repulsion, dtype=np.float64).reshape(3, -1),
            loop=loop,
        )

    def plan(
        self,
        start: int,
        goal: int,
        known: np.ndarray,
        out: np.ndarray,
        scores: np.ndarray = NO_FIELD,
    ) -> int:
        """:func:`arp_agent.compiled_planner.plan` with these arrays (the field worked out
        there unless ``scores`` is given, and unless dear: see :data:`FIELD_WORK`)."""
        return self.loop.plan(
            start,
            goal,
            self.method,
            self.size,
            known,
            self.moves,
            self.adjacency,
            self.minus_xi,
            self.distance,
            self.repulsion,
            scores,
            self.field_work,
            out,
        )

    @property
    def field_work(self) -> int:
        """Subtractions a field may take to be worked out afresh: :data:`FIELD_WORK` a cell."""
        return FIELD_WORK * self.size * self.size


def _padded(rows: tuple[tuple[int, ...], ...]) -> np.ndarray:
    table = np.full((len(rows), 4), -1, dtype=np.int64)
    for i, row in enumerate(rows):
        table[i, : len(row)] = row
    return table


ASK_PYTHON = object()
"""What :meth:`CompiledRoutes.route` gives for a route only the Python walk can settle."""


class CompiledRoutes:
    """Plans of one planner through the compiled planner. ``fields`` gives the Python
    planner's field (its scores by cell number) for the plans whose field is dear."""

    MASK_BYTES = 2 << 20
    """Memory for the known maps kept as masks (one byte a cell)."""

    def __init__(
        self, arrays: PlannerArrays, fields: Callable[[frozenset[Cell], int], Any]
    ) -> None:
        self.arrays = arrays
        self.fields = fields
        n_cells = arrays.size * arrays.size
        self._cells = n_cells
        self._masks: dict[frozenset[Cell], np.ndarray] = {}
        self._mask_limit = max(16, self.MASK_BYTES // n_cells)

    def route(self, start: int, goal: int, obstacles: frozenset[Cell]) -> list[int] | object | None:
        """The route from cell ``start`` to ``goal`` avoiding ``obstacles`` as cell numbers,
        ``None`` if there is none, or :data:`ASK_PYTHON`."""
        known = self._masks.get(obstacles)
        if known is None:
            if len(self._masks) >= self._mask_limit:
                self._masks.clear()
            known = self._masks[obstacles] = self._mask(obstacles)
        if not known.size:  # obstacles off the grid, which still repel: Python's field
            return ASK_PYTHON
        out = np.empty(self._cells, dtype=np.int64)  # (its own: planners may be shared)
        length = self.arrays.plan(start, goal, known, out)
        if length == self.arrays.loop.DEAR_FIELD:
            scores = np.asarray(self.fields(obstacles, goal))
            length = self.arrays.plan(start, goal, known, out, scores)
        if length >= 0:
            return out[:length].tolist()
        return None if length == self.arrays.loop.UNREACHABLE else ASK_PYTHON

    def _mask(self, obstacles: frozenset[Cell]) -> np.ndarray:
        """``obstacles`` as a mask; empty if one is off the grid (a bare planner takes any
        cells; a robot's are on its grid)."""
        size = self.arrays.size
        known = np.zeros(size * size, dtype=np.bool_)
        for x, y in obstacles:
            if not (0 <= x < size and 0 <= y < size):
                return known[:0]
            known[x * size + y] = True
        return known
