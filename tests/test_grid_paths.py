"""The planner's fast paths give what the plain formulas give: networkx's own shortest path,
tie for tie, and the APF field of eq 1-3 bit for bit."""

from __future__ import annotations

import networkx as nx
import numpy as np
from arp_agent.grid_paths import GridPaths
from arp_agent.planner import apf_scores
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import ApfConfig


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


def _field_by_the_formula(size, goal, obstacles, config):
    """Eq 1 plus the repulsion of every obstacle, written out over the whole grid."""
    xs, ys = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    scores = -config.xi * np.hypot(xs - goal[0], ys - goal[1])
    for ox, oy in sorted(obstacles):
        d = np.hypot(xs - ox, ys - oy)
        near = (d > 0) & (d < config.rho0)
        scores[near] -= config.eta * (1.0 / d[near] - 1.0 / config.rho0)
    return scores


@settings(max_examples=300, deadline=None)
@given(maps(), st.sampled_from([0.5, 1.0, 1.5, 2.0, 2.5, 3.0]))
def test_the_field_is_the_formula_bit_for_bit(case, rho0: float):
    size, blocked, _, goal = case
    config = ApfConfig(rho0=rho0)
    expected = _field_by_the_formula(size, goal, blocked, config)
    np.testing.assert_array_equal(apf_scores(size, goal, blocked, config), expected)
