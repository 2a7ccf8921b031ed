"""Move conflicts: no shared plain cell, no swaps, chains move up, seeded order decides."""

from fleet.conflicts import grant_moves
from hypothesis import given, settings
from hypothesis import strategies as st


def test_two_robots_for_one_cell_the_first_in_order_wins():
    positions = {"a": (0, 0), "b": (2, 0)}
    wanted = {"a": (1, 0), "b": (1, 0)}
    assert grant_moves(["a", "b"], positions, wanted, set()) == {"a"}
    assert grant_moves(["b", "a"], positions, wanted, set()) == {"b"}


def test_a_shared_cell_takes_everyone():
    positions = {"a": (0, 0), "b": (2, 0)}
    wanted = {"a": (1, 0), "b": (1, 0)}
    assert grant_moves(["a", "b"], positions, wanted, {(1, 0)}) == {"a", "b"}


def test_no_swaps_and_no_cycles():
    here = {"a": (0, 0), "b": (1, 0)}
    assert grant_moves(["a", "b"], here, {"a": (1, 0), "b": (0, 0)}, set()) == set()
    # Not even through a station cell, which may hold both.
    assert grant_moves(["a", "b"], here, {"a": (1, 0), "b": (0, 0)}, {(1, 0)}) == {"a"}
    ring = {"a": (0, 0), "b": (1, 0), "c": (1, 1), "d": (0, 1)}
    turn = {"a": (1, 0), "b": (1, 1), "c": (0, 1), "d": (0, 0)}
    assert grant_moves(list(ring), ring, turn, set()) == set()


def test_a_chain_moves_up_whatever_the_order():
    positions = {"a": (0, 0), "b": (1, 0), "c": (2, 0)}
    wanted = {"a": (1, 0), "b": (2, 0), "c": (3, 0)}
    assert grant_moves(["a", "b", "c"], positions, wanted, set()) == {"a", "b", "c"}


def test_a_robot_that_stays_blocks_its_cell():
    positions = {"a": (0, 0), "b": (1, 0)}
    assert grant_moves(["a", "b"], positions, {"a": (1, 0)}, set()) == set()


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
    granted = grant_moves(order, positions, wanted, shared)
    after = {r: wanted[r] if r in granted else positions[r] for r in names}
    plain = [c for c in after.values() if c not in shared]
    assert len(plain) == len(set(plain))
    for a in granted:
        for b in granted:
            assert not (after[a] == positions[b] and after[b] == positions[a] and a != b)
