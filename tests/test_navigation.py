"""Algorithm 1 for one robot: moves, bumps, standby, recharge, depletion, eq 10-11."""

import math

import pytest

from arp_agent.config import AgentConfig, BatteryConfig
from arp_agent.core.navigation import A1, A2
from arp_agent.core.robots import HELD_ROUTE, NOT_HELD, distance_ratio
from arp_agent.policies.base import RouteLengths
from arp_agent.routes import plan_route
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World

SHORTEST_FULL = AgentConfig(sensing="full", planner="shortest")


def world(**changes) -> World:
    spec = {"size": 5, "obstacles": [], "start": (0, 0), "destination": (4, 0), "station": (0, 4)}
    spec.update(changes)
    return World.build(**spec)


def walk(robot: SingleRobot, action: int, steps: int = 100) -> list:
    """The cells the robot moves through on ``action`` until the episode ends (or ``steps``)."""
    cells = []
    for _ in range(steps):
        result = robot.step(action)
        cells.append(robot.position)
        if result.terminated:
            break
    return cells


@pytest.mark.parametrize(
    ("current", "initial", "expected"),
    [(5.0, 10.0, 50.0), (20.0, 10.0, 100.0), (0.0, 10.0, 0.0), (3.0, 0.0, 0.0)],
)
def test_distance_ratio_eq_10_11(current, initial, expected):
    assert distance_ratio(current, initial) == expected


def test_inputs_after_one_move():
    robot = SingleRobot(world(destination=(3, 4), station=(4, 0)), AgentConfig())
    assert robot.inputs() == (100.0, 100.0, 100.0)
    robot.step(A2)  # towards the station at (4, 0): one move along +x
    assert robot.position == (1, 0)
    bl, drd, drc = robot.inputs()
    assert bl == pytest.approx(98.1755)
    assert drd == pytest.approx(100 * math.sqrt(20) / 5)  # 89.4427
    assert drc == pytest.approx(75.0)  # 3 of 4
    assert robot.percept() == (bl, drd, drc, False, 1.8245, None)


def test_a_bump_records_the_obstacle_and_is_not_a_step():
    robot = SingleRobot(world(obstacles=[(2, 0)]), AgentConfig())
    robot.step(A1)
    assert robot.position == (1, 0)
    result = robot.step(A1)  # the next cell (2, 0) holds an obstacle the robot did not know
    assert result.bumps == 1 and result.kind == "move"
    assert robot.known == frozenset({(2, 0)})
    # Replanned from (1, 0) knowing (2, 0): the repulsion of the obstacle now known (30.75 at
    # distance 1, 12.7 at sqrt 2) outweighs the pull, so the field steps back to (0, 0) and
    # goes round through y = 1: one move this step, the rest of the route kept.
    assert robot.position == (0, 0)
    assert robot.level == pytest.approx(100 - 2 * 1.8245)  # two moves drained, no bump
    rest = [(0, 1), (1, 1), (2, 1), (3, 1), (3, 0), (4, 0)]
    assert plan_route(5, robot.known, (1, 0), (4, 0)) == [(0, 0), *rest]
    assert walk(robot, A1) == rest  # the route kept is the one followed, to D
    assert robot.position == (4, 0) and robot.known == frozenset({(2, 0)})


def test_full_sensing_knows_the_map_and_never_bumps():
    robot = SingleRobot(world(obstacles=[(2, 0)]), AgentConfig(sensing="full"))
    assert robot.known == frozenset({(2, 0)})
    assert all(robot.step(A1).bumps == 0 for _ in range(2))


def test_arrival_at_the_station_recharges_and_a2_there_is_standby():
    robot = SingleRobot(world(station=(0, 2)), AgentConfig())
    assert not robot.step(A2).charged
    assert robot.level < 100
    result = robot.step(A2)
    assert robot.position == (0, 2)
    assert result.charged
    assert robot.level == 100.0
    standby = robot.step(A2)
    assert standby.kind == "standby" and not standby.charged
    assert robot.position == (0, 2)
    assert robot.level == 100.0
    assert robot.percept().at_station


def test_reaching_the_destination_is_a_success():
    robot = SingleRobot(world(destination=(2, 0)), AgentConfig())
    assert not robot.step(A1).terminated
    result = robot.step(A1)
    assert result.reached and result.terminated and not result.depleted


def test_running_out_on_the_way_is_a_failure_even_on_arrival():
    config = AgentConfig(battery=BatteryConfig(drain_per_step=50.0))
    robot = SingleRobot(world(destination=(2, 0)), config)
    assert not robot.step(A1).depleted  # 50 left
    result = robot.step(A1)  # arrives with 0: it ran out on the way
    assert result.depleted and not result.reached and result.terminated
    assert robot.level == 0.0


def test_no_known_route_is_stuck_and_costs_nothing():
    walled = world(obstacles=[(3, 0), (4, 1)], destination=(4, 0))
    robot = SingleRobot(walled, AgentConfig(sensing="full"))
    result = robot.step(A1)
    assert result.kind == "stuck" and not result.terminated
    assert robot.position == (0, 0) and robot.level == 100.0
    assert robot.route_lengths().to_destination is None


def test_percept_route_lengths():
    robot = SingleRobot(world(), SHORTEST_FULL)
    assert robot.percept().routes is None  # not planned unless asked for
    percept = robot.percept(routes=True)
    assert percept.routes.to_destination == 4
    assert percept.routes.to_station == 4
    assert percept.routes.destination_to_station == 8
    assert not percept.at_station


def test_bad_action_is_named():
    with pytest.raises(ValueError, match="action"):
        SingleRobot(world(), AgentConfig()).step(2)


def test_reset_forgets_obstacles_and_refills():
    robot = SingleRobot(world(obstacles=[(2, 0)]), AgentConfig())
    robot.step(A1)
    robot.step(A1)
    assert robot.known
    robot.reset()
    assert robot.position == (0, 0)
    assert robot.known == frozenset()
    assert robot.level == 100.0


def test_a_new_task_measures_from_where_the_robot_stands():
    robot = SingleRobot(world(destination=(4, 0)), SHORTEST_FULL)
    for _ in range(4):
        robot.step(A1)
    assert robot.position == (4, 0)
    robot.assign((4, 4))
    assert robot.destination == (4, 4)
    assert robot.robots[0]["start"] == 4 * 5 + 0  # the task starts where the robot stands
    assert robot.inputs()[1] == 100.0  # DRD: the whole new trip ahead
    assert robot.level == pytest.approx(100 - 4 * 1.8245)  # the battery carries on
    robot.step(A1)
    assert robot.position == (4, 1)
    assert robot.inputs()[1] == pytest.approx(75.0)
    robot.reset()
    assert robot.position == (0, 0) and robot.destination == (4, 0)  # episodes start at home


def test_switching_station_keeps_the_route_to_d():
    robot = SingleRobot(world(), SHORTEST_FULL)
    robot.step(A1)  # now at (1, 0), holding the route to D, one step along it
    assert robot.route_lengths().to_station == 5  # planned and held too
    held = robot.robots[0]
    assert list(held["route_state"]) == [HELD_ROUTE, HELD_ROUTE]
    step_before = int(held["route_step"][0])
    robot.use_station((2, 4))
    assert robot.station == (2, 4)
    assert held["route_state"][0] == HELD_ROUTE  # the route to D stays, where it was
    assert held["route_step"][0] == step_before
    assert held["route_state"][1] == NOT_HELD  # the one to the old station goes
    # eq 11 measures from the start of the task (0, 0): sqrt(17) / sqrt(20)
    assert robot.inputs()[2] == pytest.approx(100 * math.sqrt(17 / 20))
    assert robot.route_lengths() == RouteLengths(3, 5, 6)
    assert walk(robot, A1) == [(2, 0), (3, 0), (4, 0)]
    with pytest.raises(ValueError, match="start"):
        robot.assign(robot.position)  # a task to where it stands: nothing to do
