"""Who may move where in one tick: robots are obstacles to each other.

No two robots share a plain cell (station and destination cells may hold several), no two
swap cells, and a robot whose next cell is taken waits where it is. Requests are granted in a
seeded order, repeatedly, so a robot may enter a cell another robot leaves in the same tick
(a chain of robots moves up together) but never one that is left only by a swap or a cycle.
"""

from __future__ import annotations

import numpy as np

from arp_agent.core.jit import jit
from arp_agent.core.record import record

STEP = record(
    (np.int64, "robot action order kind cell slot bumps"),
    (np.bool_, "leaves chose granted"),
    (np.int64, "result ending"),
)
"""One live robot's part of a step, in the env's order of the live robots: its row, its
action, which request is considered ``order``-th; its intent (``kind``, the next ``cell``,
the route ``slot``, obstacles found); whether it leaves its station (if it moves: once the
moves are made, whether it does), whether it chose a station, whether its move was
``granted``; and what the step came to
(``result``, a step kind, and the move's ``ending`` bits)."""


@jit
def grant(step: np.ndarray, positions: np.ndarray, shared: np.ndarray, moving: int) -> None:
    """Set ``granted`` of the requests among ``step`` whose ``kind`` is ``moving``, considered
    in ``order``, repeatedly, until none more can be granted. ``positions`` holds where each
    robot of the step stands (by its row in ``step``), ``shared`` the cells any number of
    robots may hold."""
    m = step.size
    occupant = np.full(shared.size, -1, np.int64)
    for j in range(m):
        step[j]["granted"] = False
        if not shared[positions[j]]:
            occupant[positions[j]] = j
    waiting = np.empty(m, np.int64)
    count = 0
    for k in range(m):
        j = step[k]["order"]
        if step[j]["kind"] == moving:
            waiting[count] = j
            count += 1
    crossings = {(np.int64(-1), np.int64(-1))}  # (from, to) of the granted moves
    progress = True
    while progress and count:
        progress = False
        still = 0
        for k in range(count):
            j = waiting[k]
            cell, here = step[j]["cell"], positions[j]
            if shared[cell] or occupant[cell] < 0:
                # A swap: two robots along one edge, even at a station. Nobody has entered a
                # cell its robot still holds, so only a robot not holding its cell can be one.
                holds = occupant[here] == j
                if not holds and (cell, here) in crossings:
                    waiting[still] = j
                    still += 1
                    continue
                step[j]["granted"] = True
                crossings.add((here, cell))
                progress = True
                if holds:
                    occupant[here] = -1
                if not shared[cell]:
                    occupant[cell] = j
            else:
                waiting[still] = j
                still += 1
        count = still
