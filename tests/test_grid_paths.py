"""The planner's grid search returns networkx's own shortest path, tie for tie."""

from __future__ import annotations

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.grid_paths import GridPaths


@st.composite
def maps(draw: st.DrawFn) -> tuple[int, frozenset, tuple, tuple]:
    size = draw(st.integers(2, 12))
    cells = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    blocked = draw(st.frozensets(cells, max_size=size * size // 2))
    start = draw(cells.filter(lambda c: c not in blocked))
    goal = draw(cells.filter(lambda c: c not in blocked))
    return size, blocked, start, goal


@settings(max_examples=400, deadline=None)
@given(maps())
def test_the_route_is_networkx_s(case: tuple[int, frozenset, tuple, tuple]):
    size, blocked, start, goal = case
    view = nx.restricted_view(nx.grid_2d_graph(size, size), blocked, [])
    try:
        expected = nx.shortest_path(view, start, goal)[1:]
    except nx.NetworkXNoPath:
        expected = None
    assert GridPaths(size).route(start, goal, blocked) == expected


def test_a_walled_off_goal_has_no_route():
    wall = frozenset({(1, 0), (1, 1), (1, 2)})
    assert GridPaths(3).route((0, 0), (2, 2), wall) is None
    assert GridPaths(3).route((0, 0), (0, 2), wall) == [(0, 1), (0, 2)]
    assert GridPaths(3).route((0, 0), (0, 0), wall) == []
