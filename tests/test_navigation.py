"""Algorithm 1 for one robot: moves, bumps, standby, recharge, depletion, eq 10-11."""

import math

import pytest
from arp_agent.navigation import A1, A2, Navigator, distance_ratio

from arp_agent.config import AgentConfig, BatteryConfig
from arp_agent.world import World


def world(**changes) -> World:
    spec = {"size": 5, "obstacles": [], "start": (0, 0), "destination": (4, 0), "station": (0, 4)}
    spec.update(changes)
    return World.build(**spec)


@pytest.mark.parametrize(
    ("current", "initial", "expected"),
    [(5.0, 10.0, 50.0), (20.0, 10.0, 100.0), (0.0, 10.0, 0.0), (3.0, 0.0, 0.0)],
)
def test_distance_ratio_eq_10_11(current, initial, expected):
    assert distance_ratio(current, initial) == expected


def test_inputs_after_one_move():
    nav = Navigator(world(destination=(3, 4), station=(4, 0)), AgentConfig())
    assert nav.inputs() == (100.0, 100.0, 100.0)
    nav.step(A2)  # towards the station at (4, 0): one move along +x
    assert nav.position == (1, 0)
    bl, drd, drc = nav.inputs()
    assert bl == pytest.approx(98.1755)
    assert drd == pytest.approx(100 * math.sqrt(20) / 5)  # 89.4427
    assert drc == pytest.approx(75.0)  # 3 of 4


def test_a_bump_records_the_obstacle_and_is_not_a_step():
    nav = Navigator(world(obstacles=[(2, 0)]), AgentConfig())
    nav.step(A1)
    assert nav.position == (1, 0)
    result = nav.step(A1)  # the next cell (2, 0) holds an obstacle the robot did not know
    assert result.bumps == 1
    assert nav.known == frozenset({(2, 0)})
    # Replanned from (1, 0) knowing (2, 0): the repulsion of the obstacle now known (30.75 at
    # distance 1, 12.7 at sqrt 2) outweighs the pull, so the field steps back to (0, 0) and
    # goes round through y = 1: one move this step, the rest of the route kept.
    assert nav.position == (0, 0)
    assert nav.route((4, 0)) == [(0, 1), (1, 1), (2, 1), (3, 1), (3, 0), (4, 0)]
    assert nav.battery.level == pytest.approx(100 - 2 * 1.8245)  # two moves drained, no bump


def test_full_sensing_knows_the_map_and_never_bumps():
    nav = Navigator(world(obstacles=[(2, 0)]), AgentConfig(sensing="full"))
    assert nav.known == frozenset({(2, 0)})
    assert all(nav.step(A1).bumps == 0 for _ in range(2))


def test_arrival_at_the_station_recharges_and_a2_there_is_standby():
    nav = Navigator(world(station=(0, 2)), AgentConfig())
    nav.step(A2)
    assert nav.battery.level < 100
    result = nav.step(A2)
    assert nav.position == (0, 2)
    assert result.charged
    assert nav.battery.level == 100.0
    standby = nav.step(A2)
    assert standby.kind == "standby"
    assert nav.position == (0, 2)
    assert nav.battery.level == 100.0


def test_reaching_the_destination_is_a_success():
    nav = Navigator(world(destination=(2, 0)), AgentConfig())
    assert not nav.step(A1).terminated
    result = nav.step(A1)
    assert result.reached and result.terminated and not result.depleted


def test_running_out_on_the_way_is_a_failure_even_on_arrival():
    config = AgentConfig(battery=BatteryConfig(drain_per_step=50.0))
    nav = Navigator(world(destination=(2, 0)), config)
    assert not nav.step(A1).depleted  # 50 left
    result = nav.step(A1)  # arrives with 0: it ran out on the way
    assert result.depleted and not result.reached


def test_percept_route_lengths():
    nav = Navigator(world(), AgentConfig(sensing="full", planner="shortest"))
    assert nav.percept().routes is None  # not planned unless asked for
    percept = nav.percept(routes=True)
    assert percept.routes.to_destination == 4
    assert percept.routes.to_station == 4
    assert percept.routes.destination_to_station == 8
    assert not percept.at_station


def test_bad_action_is_named():
    with pytest.raises(ValueError, match="action"):
        Navigator(world(), AgentConfig()).step(2)


def test_reset_forgets_obstacles_and_refills():
    nav = Navigator(world(obstacles=[(2, 0)]), AgentConfig())
    nav.step(A1)
    nav.step(A1)
    nav.reset()
    assert nav.position == (0, 0)
    assert nav.known == frozenset()
    assert nav.battery.level == 100.0


def test_a_new_task_measures_from_where_the_robot_stands():
    nav = Navigator(world(destination=(4, 0)), AgentConfig(sensing="full", planner="shortest"))
    for _ in range(4):
        nav.step(A1)
    assert nav.position == (4, 0)
    nav.assign((4, 4))
    assert nav.world.start == (4, 0) and nav.world.destination == (4, 4)
    assert nav.inputs()[1] == 100.0  # DRD: the whole new trip ahead
    assert nav.battery.level == pytest.approx(100 - 4 * 1.8245)  # the battery carries on
    nav.step(A1)
    assert nav.position == (4, 1)
    assert nav.inputs()[1] == pytest.approx(75.0)
    nav.reset()
    assert nav.position == (0, 0) and nav.world.destination == (4, 0)  # episodes start at home


def test_switching_station_keeps_the_route_to_d():
    nav = Navigator(world(), AgentConfig(sensing="full", planner="shortest"))
    to_d = nav.route((4, 0))
    nav.use_station((2, 4))
    assert nav.world.station == (2, 4)
    assert nav.route((4, 0)) is to_d
    assert nav.inputs()[2] == pytest.approx(100.0)  # at the start: the whole way to the station
    with pytest.raises(ValueError, match="start"):
        nav.assign(nav.position)  # a task to where it stands: nothing to do
