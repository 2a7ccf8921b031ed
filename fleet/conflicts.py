"""Who may move where in one tick: robots are obstacles to each other.

No two robots share a plain cell (station and destination cells may hold several), no two
swap cells, and a robot whose next cell is taken waits where it is. Requests are granted in a
seeded order, repeatedly, so a robot may enter a cell another robot leaves in the same tick
(a chain of robots moves up together) but never one that is left only by a swap or a cycle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence, Set

from arp_agent.world import Cell


def grant_moves(
    order: Sequence[str],
    positions: Mapping[str, Cell],
    wanted: Mapping[str, Cell],
    shared: Set[Cell],
) -> set[str]:
    """The robots among ``wanted`` that may move this tick.

    ``order`` lists every robot on the grid, in the (seeded) order requests are considered;
    ``positions`` says where each is; ``wanted`` gives the next cell of those that want to
    move; ``shared`` are the cells any number of robots may hold.
    """
    occupant = {cell: robot for robot, cell in positions.items() if cell not in shared}
    waiting = [robot for robot in order if robot in wanted]
    granted: set[str] = set()
    crossings: set[tuple[Cell, Cell]] = set()  # (from, to) of granted moves
    progress = True
    while progress and waiting:
        progress = False
        still: list[str] = []
        for robot in waiting:
            cell, here = wanted[robot], positions[robot]
            into_shared = cell in shared
            if into_shared or cell not in occupant:
                # A swap: two robots along one edge, even at a station. Nobody has entered a
                # cell its robot still holds, so only a robot not holding its cell can be one.
                holds = occupant.get(here) == robot
                if not holds and (cell, here) in crossings:
                    still.append(robot)
                    continue
                granted.add(robot)
                crossings.add((here, cell))
                progress = True
                if holds:
                    del occupant[here]
                if not into_shared:
                    occupant[cell] = robot
            else:
                still.append(robot)
        waiting = still
    return granted
