"""APF scores (eq 1-3), Algorithm 2's greedy steps, and the traps where the field alone fails."""

import copy
import math
import pickle

import networkx as nx
import pytest
from arp_agent.planner import Planner, apf_scores, known_graph, loop_erased
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import ApfConfig
from arp_agent.world import Cell

CONFIG = ApfConfig()  # xi 2.3, eta 61.5, rho0 2


def test_scores_do_not_depend_on_the_order_obstacles_were_found():
    found = [(2, 2), (0, 3), (4, 1), (3, 3), (1, 0)]
    one = apf_scores(5, (4, 4), found, CONFIG)
    other = apf_scores(5, (4, 4), list(reversed(found)), CONFIG)
    assert (one == other).all()  # bit for bit


def test_scores_by_hand():
    scores = apf_scores(5, (4, 4), [(2, 2)], CONFIG)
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
    planner = Planner(3, CONFIG)
    # From (0, 0) both (1, 0) and (0, 1) are sqrt(5) from (2, 2): +x comes first.
    assert planner.plan((0, 0), (2, 2), frozenset()) == [(1, 0), (1, 1), (2, 1), (2, 2)]


def test_start_at_goal_is_an_empty_route():
    assert Planner(4, CONFIG).plan((1, 1), (1, 1), frozenset()) == []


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
    route = Planner(7, CONFIG).plan((3, 1), (3, 5), obstacles)
    assert route == [
        (3, 0), (2, 0), (1, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 4), (2, 4), (2, 5),
        (3, 5),
    ]  # fmt: skip
    assert len(route) == nx.shortest_path_length(known_graph(7, obstacles), (3, 1), (3, 5))


def test_loop_erasure_cuts_every_cycle():
    walk = [(1, 0), (1, 1), (1, 0), (0, 0), (0, 1), (1, 1), (2, 1)]
    assert loop_erased((0, 0), walk) == [(0, 1), (1, 1), (2, 1)]
    assert loop_erased((0, 0), [(1, 0), (2, 0)]) == [(1, 0), (2, 0)]


def test_walled_off_goal_is_unreachable():
    walls = frozenset({(3, 4), (4, 3), (4, 5), (5, 4)})
    assert Planner(8, CONFIG).plan((0, 0), (4, 4), walls) is None
    assert Planner(8, CONFIG, "shortest").plan((0, 0), (4, 4), walls) is None


def test_goal_on_an_obstacle_is_unreachable():
    assert Planner(5, CONFIG).plan((0, 0), (2, 2), frozenset({(2, 2)})) is None


def test_shortest_method_gives_shortest_routes():
    obstacles = u_trap()
    route = Planner(7, CONFIG, "shortest").plan((3, 1), (3, 5), obstacles)
    graph = known_graph(7, obstacles)
    assert len(route) == nx.shortest_path_length(graph, (3, 1), (3, 5))


def test_bad_method_is_named():
    with pytest.raises(ValueError, match="dijkstra"):
        Planner(5, CONFIG, "dijkstra")


def assert_adjacent_steps(start: Cell, route: list[Cell]) -> None:
    here = start
    for cell in route:
        assert abs(cell[0] - here[0]) + abs(cell[1] - here[1]) == 1
        here = cell


maps = st.sets(st.tuples(st.integers(0, 7), st.integers(0, 7)), max_size=30)
cells = st.tuples(st.integers(0, 7), st.integers(0, 7))


@settings(max_examples=300, deadline=None)
@given(maps, cells, cells, st.sampled_from(["apf", "shortest"]))
def test_every_plan_ends_with_a_valid_route_exactly_when_one_exists(obstacles, start, goal, how):
    obstacles = frozenset(obstacles) - {start}
    route = Planner(8, CONFIG, how).plan(start, goal, obstacles)
    graph = known_graph(8, obstacles)
    reachable = goal in graph and nx.has_path(graph, start, goal)
    assert (route is not None) == reachable
    if route:
        assert route[-1] == goal
        assert not set(route) & obstacles
        assert_adjacent_steps(start, route)
        assert len(set(route)) == len(route) and start not in route  # a simple path


def test_bounded_caches_give_the_same_routes():
    small = Planner(8, CONFIG)
    small.FIELD_LIMIT = small.ROUTE_LIMIT = 2  # clears all the time
    big = Planner(8, CONFIG)
    walls = [frozenset(), frozenset({(3, 3)}), frozenset({(3, 3), (4, 4)}), u_trap()]
    for _ in range(3):
        for obstacles in walls:
            for goal in [(7, 7), (0, 7), (7, 0)]:
                assert small.plan((0, 0), goal, obstacles) == big.plan((0, 0), goal, obstacles)
    assert len(small._fields) <= 2 and len(small._routes) <= 2


@pytest.mark.parametrize("copy_of", [copy.deepcopy, lambda p: pickle.loads(pickle.dumps(p))])
def test_a_planner_that_planned_copies_and_plans_the_same(copy_of):
    planner = Planner(8, CONFIG)
    walls = [frozenset({(3, 3)}), u_trap()]
    before = [planner.plan((0, 0), (7, 7), obstacles) for obstacles in walls]
    copied = copy_of(planner)  # its fields are memoryviews, which do not copy
    assert [copied.plan((0, 0), (7, 7), obstacles) for obstacles in walls] == before
    fresh = Planner(8, CONFIG)
    assert copied.plan((0, 7), (7, 0), u_trap()) == fresh.plan((0, 7), (7, 0), u_trap())
