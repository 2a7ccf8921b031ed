"""The static world the core's rules read, as arrays: the grid, its planners and rule bases.

:func:`world_arrays` builds the tuple every rule takes as ``world``:
``(cells, planners, repulsion, distance, sets)`` (:data:`World`), which the rules unpack by
these names. Cells are numbered ``x * size + y``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence

import networkx as nx
import numpy as np

from arp_agent.config import ApfConfig, FuzzyConfig
from arp_agent.core.fuzzy import BATTERY_SETS, DISTANCE_SETS
from arp_agent.core.planner import APF, SHORTEST
from arp_agent.core.record import record
from arp_agent.world import MOVES, Cell

CELL = record((np.bool_, "obstacle shared"), (np.int64, "walk search", (4,)))
"""One cell: whether it holds an obstacle; whether robots may share it (a station or a
destination: the fleet's); its in-grid neighbours in :data:`~arp_agent.world.MOVES` order
(Algorithm 2's tie order) and in networkx's order (the shortest-path search's), padded
with -1."""

PLANNER = record((np.int64, "method"), (np.float64, "minus_xi"), (np.int64, "pushes"))
"""One planner: :data:`~arp_agent.core.planner.APF` or ``SHORTEST``, ``-xi``, and how many
of its row of ``repulsion`` an obstacle pushes."""

World = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``(cells, planners, repulsion, distance, sets)``: :data:`CELL` by cell number, :data:`PLANNER` by
planner, each planner's repulsion offsets ``(dx, dy, push)`` (padded), ``hypot(dx, dy)`` at ``[dx +
size - 1, dy + size - 1]`` for every offset on the grid (so the grid's side is ``(len(distance) + 1)
// 2``), and the fuzzy sets of each rule base (``[base, 0]``: BL's VLB, LB, FB; ``[base, 1]``: the
distances' C, N, F; each a trapezoid)."""


def repulsion(apf: ApfConfig) -> np.ndarray:
    """The cells an obstacle repels, as offsets from it, and what it takes off each (eq 2):
    Khatib's ``eta (1/d - 1/rho0)`` for ``0 < d < rho0``, or as printed ``eta (1/d - 1/rho0)
    d`` there and ``-eta / rho0`` at ``d = rho0``; rows ``(dx, dy, push)`` in the order a field
    subtracts them (dx major)."""
    reach = math.ceil(apf.rho0)
    offsets = np.arange(-reach, reach + 1)
    dx, dy = (a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij"))
    d = np.hypot(dx, dy)
    if apf.repulsion == "printed":
        near = (d > 0) & (d <= apf.rho0)
        inside = d[near] < apf.rho0
        pushed = apf.eta * (1.0 / d[near] - 1.0 / apf.rho0) * d[near]
        push = np.where(inside, pushed, -apf.eta / apf.rho0)
    else:
        near = (d > 0) & (d < apf.rho0)
        push = apf.eta * (1.0 / d[near] - 1.0 / apf.rho0)
    return np.column_stack((dx[near], dy[near], push)).astype(np.float64)


@functools.lru_cache(maxsize=8)
def _grid_tables(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each cell's neighbours in MOVES order and in networkx's, and the distance table."""
    walk = np.full((size * size, 4), -1, np.int64)
    search = np.full((size * size, 4), -1, np.int64)
    graph = nx.grid_2d_graph(size, size)  # networkx's own neighbour order: its ties
    for x in range(size):
        for y in range(size):
            around = [(x + dx, y + dy) for dx, dy in MOVES]
            inside = [a * size + b for a, b in around if 0 <= a < size and 0 <= b < size]
            walk[x * size + y, : len(inside)] = inside
            order = [a * size + b for a, b in graph[(x, y)]]
            search[x * size + y, : len(order)] = order
    span = np.arange(-(size - 1), size)
    distance = np.hypot(span[:, None], span[None, :])
    for table in (walk, search, distance):
        table.flags.writeable = False
    return walk, search, distance


def rule_sets(fuzzy: FuzzyConfig) -> np.ndarray:
    """A rule base's fuzzy sets: ``[0]`` BL's, ``[1]`` the distances', each 3 x 4."""
    return np.array(
        [
            [fuzzy.battery[name] for name in BATTERY_SETS],
            [fuzzy.distance[name] for name in DISTANCE_SETS],
        ],
        dtype=np.float64,
    )


def world_arrays(
    size: int,
    obstacles: Iterable[Cell],
    planners: Sequence[tuple[ApfConfig, str]],
    fuzzy: Sequence[FuzzyConfig],
    shared: Iterable[Cell] = (),
) -> World:
    """The world tuple of a ``size`` grid with ``obstacles``, the planners ``(apf, method)``
    and the rule bases ``fuzzy`` the robots refer to by row, and the cells robots may share."""
    walk, search, distance = _grid_tables(size)
    cells = np.zeros(size * size, CELL)
    cells["walk"], cells["search"] = walk, search
    for x, y in obstacles:
        cells[x * size + y]["obstacle"] = True
    for x, y in shared:
        cells[x * size + y]["shared"] = True
    tables = [repulsion(apf) for apf, _ in planners]
    widest = max(len(t) for t in tables)
    pushes = np.zeros((len(planners), max(widest, 1), 3), np.float64)
    rows = np.zeros(len(planners), PLANNER)
    for k, ((apf, method), table) in enumerate(zip(planners, tables, strict=True)):
        pushes[k, : len(table)] = table
        rows[k] = (SHORTEST if method == "shortest" else APF, -apf.xi, len(table))
    sets = np.array([rule_sets(f) for f in fuzzy], dtype=np.float64)
    return cells, rows, pushes, distance, sets
