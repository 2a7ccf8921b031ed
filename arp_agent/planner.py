"""Route planning on the robot's known map: the APF of eq 1-3 / Algorithm 2, always ending.

The field's score of a free cell q is ``-xi * rho(q, g) - sum_j eta * (1/d_j - 1/rho0)`` over
the known obstacles j with ``d_j < rho0`` (eq 1 plus Khatib's repulsion, our reading of the
garbled eq 2). Algorithm 2 steps to the 4-neighbour with the highest score. A greedy field has
local minima and cycles on a grid, so the moment it would revisit a cell or has no free
neighbour, the rest of the route is a shortest path on the known map (networkx's search, as
:mod:`arp_agent.grid_paths` runs it), and the cycles
the walk made are cut out. Either way a plan ends, with a simple route or with ``None`` for
"unreachable", in at most ``size**2`` greedy steps. Plans run on cell numbers and fields come
from :mod:`arp_agent.fields`: routes are the same, cell for cell, only cheaper to find.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from types import ModuleType

import networkx as nx
import numpy as np

from arp_agent.compiled_routes import (
    ASK_PYTHON,
    CompiledRoutes,
    PlannerArrays,
    load_compiled,
    planned_in_python,
    worth_compiling,
)
from arp_agent.config import ApfConfig
from arp_agent.fields import FieldMaker, field_maker
from arp_agent.grid_paths import FREE, GridPaths, Mask
from arp_agent.world import Cell

Route = list[Cell]
"""The cells to move through, the goal last, the current cell not included."""


def apf_scores(size: int, goal: Cell, obstacles: Iterable[Cell], config: ApfConfig) -> np.ndarray:
    """The field's score of every cell, indexed ``[x, y]`` (obstacle cells included)."""
    maker = field_maker(size, config.xi, config.eta, config.rho0)
    xs, ys = np.array(sorted(obstacles), dtype=np.int64).reshape(-1, 2).T
    return maker.scores_at(goal, xs, ys)[:-1].reshape(size, size)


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

    FIELD_BYTES = 32 << 20
    """Memory for the fields kept (one float per cell each: 1,024 fields of 32 KiB on 64x64,
    64 on 256x256): the robots of a fleet on a large map would otherwise fill memory with
    fields for obstacle sets they never meet again."""
    ROUTE_LIMIT = 1 << 16
    """Routes kept: small, and each saves a plan."""
    REST_LIMIT = 1 << 14
    """Shortest paths out of local minima kept (see ``_rest``)."""
    MASK_BYTES = 2 << 20
    """Memory for the known maps kept as masks: one is 8 bytes a cell (32 KiB on 64x64) and
    quick to build again, so 64 are kept there, but 2,621 on 10x10, where robots learning
    obstacles in random orders make many maps."""

    def __init__(
        self, size: int, config: ApfConfig, method: str = "apf", compiled: bool = True
    ) -> None:
        if method not in ("apf", "shortest"):
            raise ValueError(f'"method" must be "apf" or "shortest", got {method!r}.')
        self.size = size
        self.config = config
        self.method = method
        self._paths = GridPaths(size)
        self._maker = field_maker(size, config.xi, config.eta, config.rho0)
        self.FIELD_LIMIT = max(16, self.FIELD_BYTES // (8 * (size * size + 1)))
        """Fields kept: what :attr:`FIELD_BYTES` holds on this grid (at least 16)."""
        self.MASK_LIMIT = max(16, self.MASK_BYTES // (8 * size * size))
        """Masks kept: what :attr:`MASK_BYTES` holds on this grid (at least 16)."""
        self._fields: dict[tuple[frozenset[Cell], Cell], memoryview] = {}
        self._masks: dict[frozenset[Cell], Mask] = {}
        self._rests: dict[tuple[frozenset[Cell], int, int], list[int] | None] = {}
        self._routes: dict[tuple[frozenset[Cell], Cell, Cell], Route | None] = {}
        self.use_compiled = compiled
        """Plan through the compiled planner where numba is installed (the same routes);
        ``False``: the Python walk only, the reference."""
        self._compiled: CompiledRoutes | bool | None = False
        """The compiled planner once looked for (``False``: not yet; ``None``: none)."""

    @property
    def paths(self) -> GridPaths:
        """The grid's cell numbers, neighbours and shortest paths."""
        return self._paths

    @property
    def fields(self) -> FieldMaker:
        """The maker of this planner's APF fields."""
        return self._maker

    @property
    def compiled(self) -> CompiledRoutes | None:
        """The compiled planner this planner plans through, or ``None``: no numba,
        ``use_compiled`` off, or not yet worth loading (asked again at the next plan: see
        :data:`~arp_agent.compiled_routes.START_SECONDS`)."""
        found = self.__dict__.get("_compiled", False)  # (a planner pickled before it had one)
        if found is not False:
            return found  # type: ignore[return-value]
        if not self.__dict__.get("use_compiled", True):
            self._compiled = None
            return None
        if not worth_compiling():
            return None  # undecided
        loop = load_compiled()
        found = self._compiled = (
            None if loop is None else CompiledRoutes(self.compiled_arrays(loop), self._cell_field)
        )
        return found

    def _cell_field(self, obstacles: frozenset[Cell], goal: int) -> memoryview:
        """The kept field towards cell number ``goal``: the compiled planner's dear ones."""
        return self._field(obstacles, self._paths.cells[goal])

    def compiled_arrays(self, loop: ModuleType) -> PlannerArrays:
        """This planner as the arrays of :mod:`arp_agent.compiled_planner`."""
        found = self.__dict__.get("_arrays")
        if found is None:
            found = self._arrays = PlannerArrays.of(self._paths, self._maker, self.method, loop)
        return found

    def __getstate__(self) -> dict[str, object]:
        # Memoryviews do not pickle (nor deep-copy), nor do modules: a copy makes fresh fields
        # and finds the compiled planner again when it needs them, as every cache here holds
        # pure results.
        state = {**self.__dict__, "_fields": {}, "_compiled": False}
        state.pop("_arrays", None)
        return state

    def plan(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        """The route from ``start`` to ``goal`` avoiding ``obstacles``, or ``None``."""
        key = (obstacles, start, goal)
        if key not in self._routes:
            _bounded(self._routes, self.ROUTE_LIMIT)
            self._routes[key] = self._plan(start, goal, obstacles)
        route = self._routes[key]
        return None if route is None else list(route)

    def _plan(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        paths = self._paths
        if goal in obstacles or start in obstacles:
            return None
        if not (paths.inside(start) and paths.inside(goal)):
            return None  # (a robot's cells are on its grid: a World checks that)
        if start == goal:
            return []
        compiled = self.compiled
        if compiled is not None:
            found = compiled.route(paths.number(start), paths.number(goal), obstacles)
            if found is not ASK_PYTHON:
                return None if found is None else [paths.cells[i] for i in found]  # type: ignore[union-attr]
        elif self.__dict__.get("_compiled", False) is False:  # undecided: Python's plans count
            began = time.perf_counter()
            route = self._python_plan(start, goal, obstacles)
            planned_in_python(time.perf_counter() - began)
            return route
        return self._python_plan(start, goal, obstacles)

    def _python_plan(self, start: Cell, goal: Cell, obstacles: frozenset[Cell]) -> Route | None:
        """:meth:`_plan` by the Python walk (or search), the reference."""
        paths = self._paths
        blocked = self._mask(obstacles)
        if self.method == "shortest":
            found = paths.route_numbers(paths.number(start), paths.number(goal), blocked)
        else:
            found = self._apf_route(paths.number(start), paths.number(goal), obstacles, blocked)
        return None if found is None else [paths.cells[i] for i in found]

    def _apf_route(
        self, start: int, goal: int, obstacles: frozenset[Cell], blocked: Mask
    ) -> list[int] | None:
        """Algorithm 2 on cell numbers: the greedy walk, finished by a shortest path."""
        scores = self._field(obstacles, self._paths.cells[goal])
        moves = self._paths.moves
        route: list[int] = []
        visited = {start}
        here = start
        while here != goal:
            # The free neighbour with the highest score rounded to 9 digits (scores equal but
            # for float noise tie), the first in MOVES order among equals. Rounding is slow and
            # monotone, so it can only change the pick when a later neighbour beat the best so
            # far by less than TIE (rounded, the earlier one may win the tie).
            best, top, near = -1, 0.0, False
            for cell in moves[here]:
                if blocked[cell] == FREE:
                    score = scores[cell]
                    if best < 0:
                        best, top = cell, score
                    elif score > top:
                        near = score - top <= TIE
                        best, top = cell, score
            if near:
                best = _rounded_best(moves[here], blocked, scores)
            if best < 0 or best in visited:
                # Dead end or a cycle of the greedy field: finish with a shortest path.
                rest = self._rest(obstacles, here, goal, blocked)
                return None if rest is None else loop_erased(start, route + rest)
            route.append(best)
            visited.add(best)
            here = best
        return route

    def _rest(
        self, obstacles: frozenset[Cell], here: int, goal: int, blocked: Mask
    ) -> list[int] | None:
        """The shortest path that finishes a walk stuck at ``here``: walks from other starts
        get stuck in the same local minima of a field, so it is remembered."""
        key = (obstacles, here, goal)
        if key not in self._rests:
            _bounded(self._rests, self.REST_LIMIT)
            self._rests[key] = self._paths.route_numbers(here, goal, blocked)
        return self._rests[key]

    def _field(self, obstacles: frozenset[Cell], goal: Cell) -> memoryview:
        """The field's scores by cell number; a memoryview, whose items read as Python floats
        (faster, one at a time, than an array's)."""
        key = (obstacles, goal)
        found = self._fields.get(key)
        if found is None:
            _bounded(self._fields, self.FIELD_LIMIT)
            paths = self._paths
            numbers = [paths.number(c) for c in obstacles if paths.inside(c)]
            if len(numbers) == len(obstacles):
                field = self._maker.scores(goal, np.array(sorted(numbers), dtype=np.int64))
            else:  # obstacles off the grid (not from a World) still repel the cells near them
                xs, ys = np.array(sorted(obstacles), dtype=np.int64).reshape(-1, 2).T
                field = self._maker.scores_at(goal, xs, ys)
            found = self._fields[key] = memoryview(field)
        return found

    def _mask(self, obstacles: frozenset[Cell]) -> Mask:
        found = self._masks.get(obstacles)
        if found is None:
            _bounded(self._masks, self.MASK_LIMIT)
            found = self._masks[obstacles] = self._paths.mask(obstacles)
        return found


TIE = 1e-8
"""Scores this close may round to the same 9 digits: then the walk compares rounded scores."""


def _rounded_best(cells: tuple[int, ...], blocked: Mask, scores: memoryview) -> int:
    """The first free cell of ``cells`` with the highest score rounded to 9 digits."""
    best, top = -1, 0.0
    for cell in cells:
        if blocked[cell] == FREE:
            score = round(scores[cell], 9)
            if best < 0 or score > top:
                best, top = cell, score
    return best


def _bounded(cache: dict, limit: int) -> None:
    """Make room in a cache of pure results: start afresh when full (answers stay the same)."""
    if len(cache) >= limit:
        cache.clear()
