"""The planner's APF walk on cell numbers, with its shortcut past rounding, gives the route of
Algorithm 2 written out plainly: on cells, the field by its formula, every neighbour's score
rounded, networkx's shortest path for the fallback, the cycles cut out."""

from __future__ import annotations

import math

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

# Eq 1 plus each obstacle's repulsion over the whole grid, obstacles in sorted order: the
# formula the field tests check the planner's field against.
from test_grid_paths import _field_by_the_formula as field_by_the_formula
from test_planner import plain_loop_erased

from arp_agent.config import ApfConfig
from arp_agent.routes import plan_route
from arp_agent.world import neighbours


def plain_apf_route(size, start, goal, obstacles, config, rounding=True):
    """Algorithm 2 as the planner once ran it, tuple by tuple (``rounding=False``: the raw
    scores compared, which float noise may tip)."""
    if start in obstacles or goal in obstacles:
        return None
    if start == goal:
        return []
    scores = field_by_the_formula(size, goal, obstacles, config)

    def score(cell):
        return round(float(scores[cell]), 9) if rounding else float(scores[cell])

    route, visited, here = [], {start}, start
    while here != goal:
        free = [c for c in neighbours(here, size) if c not in obstacles]
        best = max(free, key=score, default=None)
        if best is None or best in visited:
            view = nx.restricted_view(nx.grid_2d_graph(size, size), obstacles, [])
            try:
                rest = nx.shortest_path(view, here, goal)[1:]
            except nx.NetworkXNoPath:
                return None
            return plain_loop_erased(start, route + rest)
        route.append(best)
        visited.add(best)
        here = best
    return route


@st.composite
def plans(draw: st.DrawFn):
    size = draw(st.integers(2, 12))
    cells = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    obstacles = draw(st.frozensets(cells, max_size=size * size // 2))
    start = draw(cells.filter(lambda c: c not in obstacles))
    goal = draw(cells.filter(lambda c: c not in obstacles))
    # Symmetric maps and round settings make many exact and near ties between neighbours;
    # infinite ones make -inf and NaN scores.
    config = ApfConfig(
        xi=draw(st.sampled_from([0.0, 1.0, 2.3, math.inf])),
        eta=draw(st.sampled_from([0.0, 1.0, 61.5, math.inf])),
        rho0=draw(st.sampled_from([1.0, 1.5, 2.0, 3.0, 4.0, 6.0])),
    )
    return size, start, goal, obstacles, config


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # inf x 0 in a field: NaN
@settings(max_examples=500, deadline=None)
@given(plans())
def test_the_walk_is_algorithm_2_written_out(case):
    size, start, goal, obstacles, config = case
    expected = plain_apf_route(size, start, goal, obstacles, config)
    assert plan_route(size, obstacles, start, goal, config) == expected


def test_a_tie_goes_to_the_first_move():
    # From (1, 1) towards (2, 2) on an empty map, +x and +y score the same: +x comes first.
    assert plan_route(3, frozenset(), (1, 1), (2, 2), ApfConfig()) == [(2, 1), (2, 2)]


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


def test_a_near_tie_is_decided_by_the_rounded_scores():
    size, start, goal, obstacles, config = NEAR_TIE
    route = plan_route(size, obstacles, start, goal, config)
    assert route == plain_apf_route(size, start, goal, obstacles, config)
    # The raw scores (float noise and all) would have picked another cell.
    assert route != plain_apf_route(size, start, goal, obstacles, config, rounding=False)


def test_a_near_tie_between_two_walls():
    """(1, 0) towards (1, 2) between obstacles at (0, 1) and (2, 1), with a reach of 4: the
    walk's neighbours (2, 0) and (0, 0) score the same but for float noise (their repulsions
    are subtracted in other orders). Either way the walk comes back to the start, and the
    shortest path through (1, 1) finishes the route."""
    walls = frozenset({(0, 1), (2, 1)})
    route = plan_route(3, walls, (1, 0), (1, 2), ApfConfig(rho0=4.0))
    assert route == [(1, 1), (1, 2)]
    assert route == plain_apf_route(3, (1, 0), (1, 2), walls, ApfConfig(rho0=4.0))


def test_a_long_reach_over_many_obstacles():
    """A reach of 6 over 40 obstacles (every cell's score pushed by dozens of them): the
    route of the plain walk, and one the length of a shortest path or longer."""
    known = frozenset((x, y) for x in range(1, 11) for y in range(1, 11, 3))
    config = ApfConfig(rho0=6.0)
    route = plan_route(12, known, (0, 0), (11, 11), config)
    assert route == plain_apf_route(12, (0, 0), (11, 11), known, config)
    assert route[-1] == (11, 11) and not set(route) & known
    view = nx.restricted_view(nx.grid_2d_graph(12, 12), known, [])
    assert len(route) >= nx.shortest_path_length(view, (0, 0), (11, 11)) == 22
