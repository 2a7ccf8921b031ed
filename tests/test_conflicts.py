"""Move conflicts: no shared plain cell, no swaps, chains move up, seeded order decides.

The tests state the conflicts as they read best (robot names, cells as (x, y), the cells
wanted, the shared cells) and :func:`grants` puts them in the arrays
:func:`fleet.env.kernel.conflicts.grant` runs on: a ``STEP`` row per robot, cell numbers, a
mask of the shared cells.
"""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from arp_agent.core.navigation import MOVE, STANDBY
from fleet.env.kernel.conflicts import STEP, grant

Cell = tuple[int, int]
SIDE = 6
"""The adapter's grid: cells (-1..4, -1..4), so the tests' 4x4 patch and one cell round it
(where a robot on the patch's edge may want to go) all have a number."""


def number(cell: Cell) -> int:
    x, y = cell
    assert -1 <= x < SIDE - 1 and -1 <= y < SIDE - 1, cell
    return (x + 1) * SIDE + (y + 1)


def grants(
    order: list[str], positions: dict[str, Cell], wanted: dict[str, Cell], shared: set[Cell]
) -> set[str]:
    """The robots granted their moves: ``positions`` by name (one step row each, in that
    order), ``wanted`` the next cell of those that move (the others stay), requests
    considered in ``order``, any number of robots allowed on the ``shared`` cells."""
    names = list(positions)
    step = np.zeros(len(names), STEP)
    step["robot"] = np.arange(len(names))
    step["order"] = [names.index(name) for name in order]
    step["kind"] = [MOVE if name in wanted else STANDBY for name in names]
    step["cell"] = [number(wanted[name]) if name in wanted else -1 for name in names]
    step["granted"] = True  # (grant must set every row, not only those it grants)
    cells = np.array([number(positions[name]) for name in names], np.int64)
    mask = np.zeros(SIDE * SIDE, np.bool_)
    mask[[number(c) for c in shared]] = True
    grant(step, cells, mask, MOVE)
    return {name for name, ok in zip(names, step["granted"].tolist(), strict=True) if ok}


def test_two_robots_for_one_cell_the_first_in_order_wins():
    positions = {"a": (0, 0), "b": (2, 0)}
    wanted = {"a": (1, 0), "b": (1, 0)}
    assert grants(["a", "b"], positions, wanted, set()) == {"a"}
    assert grants(["b", "a"], positions, wanted, set()) == {"b"}


def test_a_shared_cell_takes_everyone():
    positions = {"a": (0, 0), "b": (2, 0)}
    wanted = {"a": (1, 0), "b": (1, 0)}
    assert grants(["a", "b"], positions, wanted, {(1, 0)}) == {"a", "b"}


def test_no_swaps_and_no_cycles():
    here = {"a": (0, 0), "b": (1, 0)}
    assert grants(["a", "b"], here, {"a": (1, 0), "b": (0, 0)}, set()) == set()
    # Not even through a station cell, which may hold both.
    assert grants(["a", "b"], here, {"a": (1, 0), "b": (0, 0)}, {(1, 0)}) == {"a"}
    assert grants(["b", "a"], here, {"a": (1, 0), "b": (0, 0)}, {(1, 0)}) == {"a"}
    # Both cells shared: the first in order goes, the other may not come back along its edge.
    assert grants(["b", "a"], here, {"a": (1, 0), "b": (0, 0)}, {(0, 0), (1, 0)}) == {"b"}
    ring = {"a": (0, 0), "b": (1, 0), "c": (1, 1), "d": (0, 1)}
    turn = {"a": (1, 0), "b": (1, 1), "c": (0, 1), "d": (0, 0)}
    assert grants(list(ring), ring, turn, set()) == set()
    assert grants(["d", "c", "b", "a"], ring, turn, set()) == set()


def test_a_chain_moves_up_whatever_the_order():
    positions = {"a": (0, 0), "b": (1, 0), "c": (2, 0)}
    wanted = {"a": (1, 0), "b": (2, 0), "c": (3, 0)}
    for order in (["a", "b", "c"], ["c", "b", "a"], ["b", "a", "c"]):
        assert grants(order, positions, wanted, set()) == {"a", "b", "c"}, order


def test_a_robot_that_stays_blocks_its_cell():
    positions = {"a": (0, 0), "b": (1, 0)}
    assert grants(["a", "b"], positions, {"a": (1, 0)}, set()) == set()
    assert grants(["b", "a"], positions, {"a": (1, 0)}, set()) == set()


def test_a_robot_may_enter_the_cell_one_leaves_off_the_edge_of_the_patch():
    positions = {"a": (3, 0), "b": (2, 0)}
    wanted = {"a": (4, 0), "b": (3, 0)}
    assert grants(["b", "a"], positions, wanted, set()) == {"a", "b"}


cells = st.tuples(st.integers(0, 3), st.integers(0, 3))


@settings(max_examples=400, deadline=None)
@given(st.data())
def test_after_the_moves_no_plain_cell_holds_two_and_nobody_swapped(data):
    n = data.draw(st.integers(1, 8))
    start_cells = data.draw(st.lists(cells, min_size=n, max_size=n, unique=True))
    names = [f"r{i}" for i in range(n)]
    positions = dict(zip(names, start_cells, strict=True))
    shared = data.draw(st.sets(cells, max_size=2))
    wanted = {}
    for name in names:
        if data.draw(st.booleans()):
            x, y = positions[name]
            dx, dy = data.draw(st.sampled_from([(1, 0), (-1, 0), (0, 1), (0, -1)]))
            wanted[name] = (x + dx, y + dy)
    order = data.draw(st.permutations(names))
    granted = grants(order, positions, wanted, shared)
    assert granted <= set(wanted)  # only robots that asked move
    after = {r: wanted[r] if r in granted else positions[r] for r in names}
    plain = [c for c in after.values() if c not in shared]
    assert len(plain) == len(set(plain))
    for a in granted:
        for b in granted:
            assert not (after[a] == positions[b] and after[b] == positions[a] and a != b)
    # Nobody waits for nothing: a refused robot wanted a plain cell held after the moves,
    # or the way back along a move granted (a swap).
    for r in set(wanted) - granted:
        cell = wanted[r]
        taken = cell not in shared and cell in after.values()
        swap = any(positions[g] == cell and after[g] == positions[r] for g in granted)
        assert taken or swap, r


def reference_grants(order, positions, wanted, shared):
    """The conflict pass as first written, in Python: every crossing checked, every grant
    noted. What the step's ``grant`` must give, whatever it skips."""
    occupant = {cell: robot for robot, cell in positions.items() if cell not in shared}
    waiting = [robot for robot in order if robot in wanted]
    granted, crossings, progress = set(), set(), True
    while progress and waiting:
        progress, still = False, []
        for robot in waiting:
            cell, here = wanted[robot], positions[robot]
            swap = (cell, here) in crossings
            if not swap and (cell in shared or cell not in occupant):
                granted.add(robot)
                crossings.add((here, cell))
                progress = True
                if occupant.get(here) == robot:
                    del occupant[here]
                if cell not in shared:
                    occupant[cell] = robot
            else:
                still.append(robot)
        waiting = still
    return granted


STEPS = [(1, 0), (-1, 0), (0, 1), (0, -1)]


@st.composite
def crowded_moves(draw):
    """``grants``'s arguments for up to 8 robots on a 4x4 patch, two or more of them possibly
    on one plain cell: the env never does that, but ``grant`` must not lean on it."""
    robots = draw(
        st.lists(
            st.tuples(cells, st.one_of(st.none(), st.sampled_from(STEPS))),
            min_size=1,
            max_size=8,
        )
    )
    positions = {f"r{i}": cell for i, (cell, _) in enumerate(robots)}
    wanted = {
        f"r{i}": (x + step[0], y + step[1])
        for i, ((x, y), step) in enumerate(robots)
        if step is not None
    }
    shared = draw(st.sets(cells, max_size=3))
    return draw(st.permutations(list(positions))), positions, wanted, shared


@settings(max_examples=500, deadline=None)
@given(crowded_moves())
# a and b share a plain cell; b leaves it, c enters it, and a must not swap with c.
@example(
    (
        ["b", "c", "a"],
        {"a": (1, 0), "b": (1, 0), "c": (0, 0)},
        {"a": (0, 0), "b": (2, 0), "c": (1, 0)},
        set(),
    )
)
def test_grants_are_the_plain_pass_s_even_with_robots_sharing_a_plain_cell(moves):
    assert grants(*moves) == reference_grants(*moves)
