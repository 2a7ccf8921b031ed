"""Drawing a scenario's random parts: obstacles, generated robots, lifelong tasks.

Every draw takes its own ``np.random.Generator`` (made from a seed of the file by the schema,
or by the env at reset), so the same file always gives the same world. Cells are drawn from a
sorted list, so the result does not depend on set order.

Connectivity is checked with one breadth-first search from a cell, stopping as soon as the
question is answered: a draw is re-made up to :data:`ATTEMPTS` times, and building a networkx
graph per attempt would be needlessly slow on a large grid.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Collection, Iterable, Sequence

import numpy as np

from arp_agent.world import Cell

ATTEMPTS = 1000
"""Random obstacle draws tried before the schema gives up with a problem."""


def all_cells(size: int) -> list[Cell]:
    """Every cell of a ``size`` x ``size`` grid, sorted."""
    return [(x, y) for x in range(size) for y in range(size)]


def _neighbours(cell: Cell, size: int) -> Iterable[Cell]:
    x, y = cell
    for nx_, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
        if 0 <= nx_ < size and 0 <= ny < size:
            yield nx_, ny


def area(
    size: int, blocked: Collection[Cell], source: Cell, enough: Callable[[set[Cell]], bool]
) -> set[Cell]:
    """The free cells 4-connected to ``source``, searched until ``enough(found)`` holds.

    ``enough`` is asked after each new cell; ``lambda found: False`` gives the whole area.
    """
    found = {source}
    queue = deque([source])
    while queue and not enough(found):
        for cell in _neighbours(queue.popleft(), size):
            if cell not in found and cell not in blocked:
                found.add(cell)
                queue.append(cell)
    return found


def connected(size: int, blocked: Collection[Cell], cells: Collection[Cell]) -> bool:
    """Whether all ``cells`` (free, at least one) lie in one area of the free grid."""
    wanted = set(cells)
    found = area(size, blocked, next(iter(wanted)), wanted.issubset)
    return wanted <= found


def room(size: int, blocked: Collection[Cell], stations: Sequence[Cell], cells: int) -> bool:
    """Whether the stations lie in one area with at least ``cells`` more free cells."""
    wanted = set(stations)
    found = area(
        size,
        blocked,
        stations[0],
        lambda found: wanted <= found and len(found) - len(wanted) >= cells,
    )
    return wanted <= found and len(found) - len(wanted) >= cells


def draw_obstacles(
    candidates: Sequence[Cell],
    count: int,
    rng: np.random.Generator,
    accept: Callable[[frozenset[Cell]], bool],
) -> frozenset[Cell] | None:
    """``count`` distinct cells of ``candidates`` that ``accept`` takes, else ``None``.

    Draws again from the same ``rng`` until ``accept`` holds, at most :data:`ATTEMPTS` times.
    """
    for _ in range(ATTEMPTS):
        picks = rng.choice(len(candidates), size=count, replace=False)
        drawn = frozenset(candidates[int(k)] for k in picks)
        if accept(drawn):
            return drawn
    return None


def draw_tasks(
    pool: Sequence[Cell], count: int, rng: np.random.Generator
) -> list[tuple[Cell, Cell]]:
    """``count`` (start, destination) pairs of ``2 * count`` distinct cells of ``pool``."""
    picks = [pool[int(k)] for k in rng.choice(len(pool), size=2 * count, replace=False)]
    return list(zip(picks[:count], picks[count:], strict=True))


def next_task(cells: Sequence[Cell], current: Cell, rng: np.random.Generator) -> Cell:
    """A new lifelong destination: one of ``cells`` (see ``Scenario.task_cells``), not
    ``current``, uniformly.

    Raises:
        ValueError: if ``cells`` holds no cell but ``current``.
    """
    choices = [cell for cell in cells if cell != current]
    if not choices:
        raise ValueError(f"no task cell besides {current}: the area has no other free cell")
    return choices[int(rng.integers(len(choices)))]
