"""APF scores (eq 1-3), Algorithm 2's greedy steps, the traps where the field alone fails,
the loop erasure, the score rounding, and the bounded route cache."""

import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from arp_agent.config import ApfConfig, FuzzyConfig
from arp_agent.core.planner import loop_erased, rounded
from arp_agent.core.routes import ENTRY, GROWN, META, planned, valid
from arp_agent.core.world_arrays import world_arrays
from arp_agent.routes import apf_scores, plan_route
from arp_agent.world import Cell

CONFIG = ApfConfig()  # xi 2.3, eta 61.5, rho0 2


def known_graph(size: int, obstacles) -> nx.Graph:
    """The free grid a robot knowing ``obstacles`` plans on."""
    return nx.restricted_view(nx.grid_2d_graph(size, size), obstacles, [])


def test_scores_do_not_depend_on_the_order_obstacles_were_found():
    found = [(2, 2), (0, 3), (4, 1), (3, 3), (1, 0)]
    one = apf_scores(5, (4, 4), found, CONFIG)
    other = apf_scores(5, (4, 4), list(reversed(found)), CONFIG)
    assert (one == other).all()  # bit for bit


def test_scores_by_hand():
    scores = apf_scores(5, (4, 4), [(2, 2)], CONFIG)
    assert scores.shape == (5, 5)
    # (0, 0): obstacle at 2.83 > rho0, attraction only: -2.3 * sqrt(32)
    assert scores[0, 0] == pytest.approx(-2.3 * math.sqrt(32))
    # (2, 3): goal at sqrt(5), obstacle at 1: -2.3 sqrt(5) - 61.5 (1/1 - 1/2) = -35.89296
    assert scores[2, 3] == pytest.approx(-35.892956, abs=1e-6)
    # (3, 3): goal and obstacle at sqrt(2): -3.252691 - 61.5 (0.707107 - 0.5) = -15.989758
    assert scores[3, 3] == pytest.approx(-15.989758, abs=1e-6)
    # (2, 4): obstacle at exactly rho0 = 2 repels no more: -2.3 * 2
    assert scores[2, 4] == pytest.approx(-4.6)
    # eq 3: the resultant is the sum; with no obstacle only eq 1 remains
    assert apf_scores(5, (4, 4), [], CONFIG)[2, 3] == pytest.approx(-2.3 * math.sqrt(5))


def test_greedy_route_breaks_ties_in_move_order():
    # From (0, 0) both (1, 0) and (0, 1) are sqrt(5) from (2, 2): +x comes first.
    assert plan_route(3, frozenset(), (0, 0), (2, 2), CONFIG) == [(1, 0), (1, 1), (2, 1), (2, 2)]


def test_start_at_goal_is_an_empty_route():
    assert plan_route(4, frozenset(), (1, 1), (1, 1), CONFIG) == []


def u_trap() -> frozenset[Cell]:
    # A cup open to the bottom, its mouth facing the start: the field pulls the robot into it.
    #   y=4  . . . . . . .
    #   y=3  . # # # # # .
    #   y=2  . # . . . # .
    #   y=1  . # . . . # .
    #   y=0  . . . S . . .
    return frozenset({(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (4, 3), (5, 3), (5, 2), (5, 1)})


def test_u_trap_ends_with_a_route_around_the_cup():
    obstacles = u_trap()
    # The field pulls the robot up into the cup's closed end, where it would cycle; the
    # fallback finishes with a shortest path and the walk in and out is cut from the plan.
    route = plan_route(7, obstacles, (3, 1), (3, 5), CONFIG)
    assert route == [
        (3, 0), (2, 0), (1, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4), (2, 5),
        (3, 5),
    ]  # fmt: skip
    assert len(route) == nx.shortest_path_length(known_graph(7, obstacles), (3, 1), (3, 5))


def erased(start: Cell, walk: list[Cell], size: int = 8) -> list[Cell]:
    """:func:`loop_erased` on cells: numbers ``x * size + y`` in, cells out."""
    numbers = np.array([x * size + y for x, y in walk], dtype=np.int64)
    out = np.empty(size * size, np.int64)
    length = loop_erased(start[0] * size + start[1], numbers, len(walk), out)
    return [divmod(int(c), size) for c in out[:length]]


def test_loop_erasure_cuts_every_cycle():
    walk = [(1, 0), (1, 1), (1, 0), (0, 0), (0, 1), (1, 1), (2, 1)]
    assert erased((0, 0), walk) == [(0, 1), (1, 1), (2, 1)]
    assert erased((0, 0), [(1, 0), (2, 0)]) == [(1, 0), (2, 0)]
    assert erased((0, 0), [(1, 0), (0, 0)]) == []  # back at the start: nothing left
    assert erased((0, 0), []) == []


def plain_loop_erased(start: Cell, walk: list[Cell]) -> list[Cell]:
    """Loop erasure as one writes it: on a revisit, cut back to the first visit."""
    route: list[Cell] = []
    for cell in walk:
        if cell == start:
            route = []
        elif cell in route:
            del route[route.index(cell) + 1 :]
        else:
            route.append(cell)
    return route


grid_cells = st.tuples(st.integers(0, 7), st.integers(0, 7))


@settings(max_examples=300, deadline=None)
@given(grid_cells, st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), max_size=60))
def test_loop_erasure_is_the_plain_one(start, walk):
    route = erased(start, walk)
    assert route == plain_loop_erased(start, walk)
    assert len(set(route)) == len(route) and start not in route  # a simple path
    if route:
        assert route[-1] == walk[-1]


def test_walled_off_goal_is_unreachable():
    walls = frozenset({(3, 4), (4, 3), (4, 5), (5, 4)})
    assert plan_route(8, walls, (0, 0), (4, 4), CONFIG) is None
    assert plan_route(8, walls, (0, 0), (4, 4), CONFIG, "shortest") is None


def test_an_end_on_an_obstacle_is_unreachable():
    for method in ("apf", "shortest"):
        assert plan_route(5, frozenset({(2, 2)}), (0, 0), (2, 2), CONFIG, method) is None
        assert plan_route(5, frozenset({(0, 0)}), (0, 0), (2, 2), CONFIG, method) is None


def test_shortest_method_gives_shortest_routes():
    obstacles = u_trap()
    route = plan_route(7, obstacles, (3, 1), (3, 5), CONFIG, "shortest")
    graph = known_graph(7, obstacles)
    assert len(route) == nx.shortest_path_length(graph, (3, 1), (3, 5)) == 12


def test_bad_method_is_named():
    with pytest.raises(ValueError, match="dijkstra"):
        plan_route(5, frozenset(), (0, 0), (4, 4), CONFIG, "dijkstra")


def test_cells_off_the_grid_are_refused():
    for method in ("apf", "shortest"):
        with pytest.raises(ValueError, match="start"):
            plan_route(5, frozenset(), (0, 5), (4, 4), CONFIG, method)
        with pytest.raises(ValueError, match="goal"):
            plan_route(5, frozenset(), (0, 0), (-1, 0), CONFIG, method)
        with pytest.raises(ValueError, match="outside"):
            plan_route(5, frozenset({(5, 0)}), (0, 0), (4, 4), CONFIG, method)
    with pytest.raises(ValueError, match="outside"):
        apf_scores(5, (4, 4), [(0, -1)], CONFIG)


def assert_adjacent_steps(start: Cell, route: list[Cell]) -> None:
    here = start
    for cell in route:
        assert abs(cell[0] - here[0]) + abs(cell[1] - here[1]) == 1
        here = cell


maps = st.sets(grid_cells, max_size=30)


@settings(max_examples=300, deadline=None)
@given(maps, grid_cells, grid_cells, st.sampled_from(["apf", "shortest"]))
def test_every_plan_ends_with_a_valid_route_exactly_when_one_exists(obstacles, start, goal, how):
    obstacles = frozenset(obstacles) - {start}
    route = plan_route(8, obstacles, start, goal, CONFIG, how)
    graph = known_graph(8, obstacles)
    reachable = goal in graph and nx.has_path(graph, start, goal)
    assert (route is not None) == reachable
    if route:
        assert route[-1] == goal
        assert not set(route) & obstacles
        assert_adjacent_steps(start, route)
        assert len(set(route)) == len(route) and start not in route  # a simple path


def tiny_cache(n_cells: int, slots: int = 8):
    """A route cache (see :func:`arp_agent.core.routes.new_cache`) far too small: tables of
    ``slots`` and a ring of one grid's cells, so plans are overwritten all the time."""
    entries = np.zeros(slots, ENTRY)
    entries["map"] = -1
    grown = np.zeros(slots, GROWN)
    grown["map"] = -1
    meta = np.zeros(1, META)
    meta[0]["maps"] = 2
    return entries, grown, np.zeros(n_cells, np.int32), meta


def test_a_bounded_cache_gives_the_same_routes():
    """Plans from a cache that forgets and overwrites its ring all the time are the plans
    made afresh, and the routes it hands out were still in the ring."""
    size = 8
    walls = [frozenset(), frozenset({(3, 3)}), frozenset({(3, 3), (4, 4)}), u_trap()]
    world = world_arrays(size, (), [(CONFIG, "apf")], [FuzzyConfig()])
    cache = tiny_cache(size * size)
    for _ in range(3):
        for number, obstacles in enumerate(walls):
            known = np.zeros(size * size, np.bool_)
            for x, y in obstacles:
                known[x * size + y] = True
            for goal in [(7, 7), (0, 7), (7, 0)]:
                target = goal[0] * size + goal[1]
                length, offset, wrap = planned(cache, world, known, (number, 0, 0, target), -1)
                assert valid(cache[3], offset, wrap, length)
                route = [divmod(int(c), size) for c in cache[2][offset : offset + length]]
                assert route == plan_route(size, obstacles, (0, 0), goal, CONFIG)
    assert cache[3][0]["wrap"] > 3  # the ring went round: replanning was needed


@settings(max_examples=1000, deadline=None)
@given(
    st.one_of(
        st.floats(allow_nan=False),
        st.floats(-1e4, 1e4),
        st.floats(-1e-6, 1e-6),
        st.integers(-(2**33), 2**33).map(lambda k: (2 * k + 1) / 1024),  # x 1e9 ends in .5
        st.integers(-(10**15), 10**15).map(lambda n: (n + 0.5) / 1e9),  # near ties
        st.floats(4.5e6, 2.0**23),  # x 1e9 is past 2**52: whole
        st.floats(2.0**23, 2.0**80),  # past 2**23: x itself
    )
)
@example(2.0**-10)
@example(-(2.0**-10))
@example(3 * 2.0**-10)
@example(2.0**23 - 2.0**-10)
@example(2.0**23 + 0.5)
@example(5e-10)
@example(1.5e-9)
@example(math.inf)
@example(-math.inf)
def test_rounded_is_python_s_round_to_9_digits(x: float):
    assert rounded(x) == round(x, 9)
