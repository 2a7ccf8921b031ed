"""Drawing a scenario's random parts: obstacles, generated robots, lifelong tasks. Each draw
takes its own ``np.random.Generator`` and sorted lists, so a file always gives the same world."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Collection, Sequence

import numpy as np

from arp_agent.world import Cell, neighbours

ATTEMPTS = 1000
"""Random obstacle draws tried before the schema gives up with a problem."""


def all_cells(size: int) -> list[Cell]:
    """Every cell of a ``size`` x ``size`` grid, sorted."""
    return [(x, y) for x in range(size) for y in range(size)]


def area(
    size: int, blocked: Collection[Cell], source: Cell, enough: Callable[[set[Cell]], bool]
) -> set[Cell]:
    """The free cells 4-connected to ``source``, searched until ``enough(found)`` holds
    (``lambda found: False``: the whole area)."""
    found = {source}
    queue = deque([source])
    while queue and not enough(found):
        for cell in neighbours(queue.popleft(), size):
            if cell not in found and cell not in blocked:
                found.add(cell)
                queue.append(cell)
    return found


def connected(size: int, blocked: Collection[Cell], cells: Collection[Cell], room: int = 0) -> bool:
    """Whether all ``cells`` (free, at least one) lie in one free area with ``room`` more cells."""
    wanted = set(cells)

    def enough(found: set[Cell]) -> bool:
        return wanted <= found and len(found) - len(wanted) >= room

    return enough(area(size, blocked, next(iter(cells)), enough))


def draw_obstacles(
    candidates: Sequence[Cell],
    count: int,
    rng: np.random.Generator,
    accept: Callable[[frozenset[Cell]], bool],
) -> frozenset[Cell] | None:
    """``count`` distinct cells of ``candidates`` that ``accept`` takes, drawn again from ``rng``
    until it does (at most :data:`ATTEMPTS` times), else ``None``."""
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
    ``current``, uniformly; ``ValueError`` if ``cells`` holds no cell but ``current``."""
    choices = [cell for cell in cells if cell != current]
    if not choices:
        raise ValueError(f"no task cell besides {current}: the area has no other free cell")
    return choices[int(rng.integers(len(choices)))]
