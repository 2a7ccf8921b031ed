"""The planner's APF walk on cell numbers, with its shortcut past rounding, gives the route of
Algorithm 2 written out plainly: on cells, the field by its formula, every neighbour's score
rounded, networkx's shortest path for the fallback."""

from __future__ import annotations

import math

import arp_agent.planner as planner
import networkx as nx
import pytest
from arp_agent.planner import Planner, loop_erased
from hypothesis import given, settings
from hypothesis import strategies as st

# Eq 1 plus each obstacle's repulsion over the whole grid, obstacles (on the grid or just off
# it) in sorted order: the formula the field tests check the fast fields against.
from test_grid_paths import _field_by_the_formula as field_by_the_formula

from arp_agent.config import ApfConfig
from arp_agent.world import neighbours


def plain_apf_route(size, start, goal, obstacles, config):
    """Algorithm 2 as the planner once ran it, tuple by tuple."""
    if start in obstacles or goal in obstacles:
        return None
    if start == goal:
        return []
    scores = field_by_the_formula(size, goal, obstacles, config)
    route, visited, here = [], {start}, start
    while here != goal:
        free = [c for c in neighbours(here, size) if c not in obstacles]
        best = max(free, key=lambda c: round(float(scores[c]), 9), default=None)
        if best is None or best in visited:
            view = nx.restricted_view(nx.grid_2d_graph(size, size), obstacles, [])
            try:
                rest = nx.shortest_path(view, here, goal)[1:]
            except nx.NetworkXNoPath:
                return None
            return loop_erased(start, route + rest)
        route.append(best)
        visited.add(best)
        here = best
    return route


@st.composite
def plans(draw: st.DrawFn):
    size = draw(st.integers(2, 12))
    cells = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    # Some obstacles just off the grid: a bare Planner takes any cells (a World checks them).
    around = st.tuples(st.integers(-2, size + 1), st.integers(-2, size + 1))
    obstacles = draw(st.frozensets(st.one_of(cells, around), max_size=size * size // 2))
    start = draw(cells.filter(lambda c: c not in obstacles))
    goal = draw(cells.filter(lambda c: c not in obstacles))
    # Symmetric maps and round settings make many exact and near ties between neighbours;
    # infinite ones make -inf and NaN scores.
    config = ApfConfig(
        xi=draw(st.sampled_from([0.0, 1.0, 2.3, math.inf])),
        eta=draw(st.sampled_from([0.0, 1.0, 61.5, math.inf])),
        rho0=draw(st.sampled_from([1.0, 1.5, 2.0, 3.0])),
    )
    return size, start, goal, obstacles, config


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # inf x 0 in a field: NaN
@settings(max_examples=500, deadline=None)
@given(plans())
def test_the_walk_is_algorithm_2_written_out(case):
    size, start, goal, obstacles, config = case
    expected = plain_apf_route(size, start, goal, obstacles, config)
    # The Python walk, and the compiled planner where numba is installed.
    assert Planner(size, config, compiled=False).plan(start, goal, obstacles) == expected
    assert Planner(size, config).plan(start, goal, obstacles) == expected


def test_a_tie_goes_to_the_first_move():
    # From (1, 1) towards (2, 2) on an empty map, +x and +y score the same: +x comes first.
    assert Planner(3, ApfConfig()).plan((1, 1), (2, 2), frozenset()) == [(2, 1), (2, 2)]


NEAR_TIE = (
    10,
    (4, 9),
    (8, 6),
    frozenset(
        {
            *((0, 1), (0, 2), (0, 6), (1, 0), (1, 1), (1, 6), (1, 8), (2, 6), (3, 0), (3, 6)),
            *((3, 8), (3, 9), (4, 0), (4, 5), (5, 2), (7, 3), (8, 1), (8, 4), (8, 7), (8, 8)),
            *((8, 9), (9, 3), (9, 6), (9, 8)),
        }
    ),
    ApfConfig(xi=2.3, eta=61.5, rho0=3.0),
)
"""A map where two neighbours' scores differ by float noise only (found by review): which one
the walk takes is decided by the rounding."""


def test_a_near_tie_is_decided_by_the_rounded_scores(monkeypatch: pytest.MonkeyPatch):
    size, start, goal, obstacles, config = NEAR_TIE
    rounded = []
    real = planner._rounded_best
    monkeypatch.setattr(planner, "_rounded_best", lambda *a: rounded.append(a) or real(*a))
    route = Planner(size, config).plan(start, goal, obstacles)
    assert route == plain_apf_route(size, start, goal, obstacles, config)
    assert rounded  # the shortcut handed this one to the rounding
    monkeypatch.setattr(planner, "TIE", -1.0)  # never round: the raw scores pick another cell
    assert Planner(size, config).plan(start, goal, obstacles) != route


def test_cells_off_the_grid_are_not_planned_from_or_to():
    for method in ("apf", "shortest"):
        assert Planner(5, ApfConfig(), method).plan((0, 5), (4, 4), frozenset()) is None
        assert Planner(5, ApfConfig(), method).plan((0, 0), (-1, 0), frozenset()) is None
