"""The planner's APF walk on cell numbers, with its shortcut past rounding, gives the route of
Algorithm 2 written out plainly: on cells, every neighbour's score rounded, networkx's
shortest path for the fallback."""

from __future__ import annotations

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import ApfConfig
from arp_agent.planner import Planner, apf_scores, loop_erased
from arp_agent.world import neighbours


def plain_apf_route(size, start, goal, obstacles, config):
    """Algorithm 2 as the planner once ran it, tuple by tuple."""
    if start in obstacles or goal in obstacles:
        return None
    scores = apf_scores(size, goal, obstacles, config)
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
    obstacles = draw(st.frozensets(cells, max_size=size * size // 2))
    start = draw(cells.filter(lambda c: c not in obstacles))
    goal = draw(cells.filter(lambda c: c not in obstacles))
    # Symmetric maps and round settings make many exact and near ties between neighbours.
    config = ApfConfig(
        xi=draw(st.sampled_from([0.0, 1.0, 2.3])),
        eta=draw(st.sampled_from([0.0, 1.0, 61.5])),
        rho0=draw(st.sampled_from([1.0, 1.5, 2.0, 3.0])),
    )
    return size, start, goal, obstacles, config


@settings(max_examples=500, deadline=None)
@given(plans())
def test_the_walk_is_algorithm_2_written_out(case):
    size, start, goal, obstacles, config = case
    expected = plain_apf_route(size, start, goal, obstacles, config) if start != goal else []
    assert Planner(size, config).plan(start, goal, obstacles) == expected


def test_a_tie_goes_to_the_first_move():
    # From (1, 1) towards (2, 2) on an empty map, +x and +y score the same: +x comes first.
    assert Planner(3, ApfConfig()).plan((1, 1), (2, 2), frozenset()) == [(2, 1), (2, 2)]
