"""Routes on a grid from Python: the core's planner (:mod:`arp_agent.core.planner`) for one
question at a time, on cells ``(x, y)``, for scripts, notebooks and tests. A robot's own
routes are planned inside the core, by the same functions."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from arp_agent.config import ApfConfig, FuzzyConfig
from arp_agent.core.planner import UNREACHABLE, field, plan
from arp_agent.core.world_arrays import world_arrays
from arp_agent.world import Cell


def _world(size: int, obstacles: Iterable[Cell], apf: ApfConfig, method: str) -> tuple:
    """The world of one planner on a bare grid, and ``obstacles`` as a known-map mask."""
    mask = np.zeros(size * size, np.bool_)
    for x, y in obstacles:
        if not (0 <= x < size and 0 <= y < size):
            raise ValueError(f"obstacle {(x, y)} is outside the {size}x{size} grid.")
        mask[x * size + y] = True
    return world_arrays(size, (), [(apf, method)], [FuzzyConfig()]), mask


def plan_route(
    size: int,
    obstacles: Iterable[Cell],
    start: Cell,
    goal: Cell,
    apf: ApfConfig | None = None,
    method: str = "apf",
) -> list[Cell] | None:
    """The route a robot knowing ``obstacles`` plans from ``start`` to ``goal`` (``start`` left
    out, ``goal`` last): the APF walk of Algorithm 2 finished by a shortest path, or with
    ``method="shortest"`` a shortest path; None if there is none."""
    if method not in ("apf", "shortest"):
        raise ValueError(f'"method" must be "apf" or "shortest", got {method!r}.')
    for name, cell in (("start", start), ("goal", goal)):
        if not (0 <= cell[0] < size and 0 <= cell[1] < size):
            raise ValueError(f'"{name}" {cell} is outside the {size}x{size} grid.')
    world, known = _world(size, obstacles, apf or ApfConfig(), method)
    out = np.empty(size * size, np.int64)
    length = plan(start[0] * size + start[1], goal[0] * size + goal[1], known, world, 0, out)
    if length == UNREACHABLE:
        return None
    return [divmod(int(c), size) for c in out[:length]]


def apf_scores(size: int, goal: Cell, obstacles: Iterable[Cell], apf: ApfConfig) -> np.ndarray:
    """The field's score of every cell towards ``goal`` with the known ``obstacles`` (eq 1 and
    Khatib's repulsion), indexed ``[x, y]`` (obstacle cells included)."""
    world, known = _world(size, obstacles, apf, "apf")
    return field(goal[0] * size + goal[1], known, world, 0)[:-1].reshape(size, size)
