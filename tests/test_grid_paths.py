"""The planner's shortest paths and its field against the plain formulas: networkx's own
shortest path, tie for tie, and the APF field of eq 1-3 bit for bit."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import ApfConfig, FuzzyConfig
from arp_agent.core.planner import UNREACHABLE, shortest
from arp_agent.core.world_arrays import world_arrays
from arp_agent.routes import apf_scores, plan_route


@st.composite
def maps(draw: st.DrawFn) -> tuple[int, frozenset, tuple, tuple]:
    size = draw(st.integers(2, 12))
    cells = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    blocked = draw(st.frozensets(cells, max_size=size * size // 2))
    start = draw(cells.filter(lambda c: c not in blocked))
    goal = draw(cells.filter(lambda c: c not in blocked))
    return size, blocked, start, goal


def networkx_route(size, blocked, start, goal):
    """networkx's shortest path on the free grid (start left out), or None."""
    view = nx.restricted_view(nx.grid_2d_graph(size, size), blocked, [])
    try:
        return nx.shortest_path(view, start, goal)[1:]
    except nx.NetworkXNoPath:
        return None


def core_shortest(size, blocked, start, goal):
    """:func:`arp_agent.core.planner.shortest` on cell numbers, back as cells."""
    cells = world_arrays(size, (), [(ApfConfig(), "shortest")], [FuzzyConfig()])[0]
    known = np.zeros(size * size, np.bool_)
    for x, y in blocked:
        known[x * size + y] = True
    out = np.empty(size * size, np.int64)
    length = shortest(start[0] * size + start[1], goal[0] * size + goal[1], known, cells, out)
    if length == UNREACHABLE:
        return None
    return [divmod(int(c), size) for c in out[:length]]


@settings(max_examples=400, deadline=None)
@given(maps())
def test_the_route_is_networkx_s(case: tuple[int, frozenset, tuple, tuple]):
    size, blocked, start, goal = case
    expected = networkx_route(size, blocked, start, goal)
    assert plan_route(size, blocked, start, goal, method="shortest") == expected
    assert core_shortest(size, blocked, start, goal) == expected


def test_a_walled_off_goal_has_no_route():
    wall = frozenset({(1, 0), (1, 1), (1, 2)})
    for route in (plan_route, lambda *a, **k: core_shortest(*a)):
        assert route(3, wall, (0, 0), (2, 2), method="shortest") is None
        assert route(3, wall, (0, 0), (0, 2), method="shortest") == [(0, 1), (0, 2)]
        assert route(3, wall, (0, 0), (0, 0), method="shortest") == []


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


@st.composite
def fields(draw: st.DrawFn) -> tuple[int, float, tuple[int, int], frozenset]:
    size = draw(st.integers(1, 14))
    rho0 = draw(st.sampled_from([0.5, 1.0, 2.0, 3.5, 9.0]))
    goal = (draw(st.integers(0, size - 1)), draw(st.integers(0, size - 1)))
    cells = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    return size, rho0, goal, draw(st.frozensets(cells, max_size=size * size))


@settings(max_examples=300, deadline=None)
@given(fields())
def test_a_long_reach_on_any_grid_is_the_formula_bit_for_bit(case) -> None:
    """Reaches past the grid's side (rho0 9 on a grid of 1 to 14), any share of obstacles,
    the goal itself among them: the repulsion meant for cells off the grid goes nowhere."""
    size, rho0, goal, blocked = case
    config = ApfConfig(rho0=rho0)
    expected = _field_by_the_formula(size, goal, blocked, config)
    np.testing.assert_array_equal(apf_scores(size, goal, blocked, config), expected)
