"""Robots meeting head-on: swaps are refused, so after ``PATIENCE`` refused ticks a robot
plans around the cell the other holds, and both get through."""

from __future__ import annotations

from arp_agent.config import AgentConfig
from arp_agent.core.navigation import detour
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World
from fleet.env import PATIENCE, FleetEnv
from fleet.experiments.fleet_runs import train

CORRIDOR = {
    "name": "corridor",
    # Two robots swap the ends of the top row; the only way past is the bay below it.
    "grid": {"size": 6, "ascii": "......\n.##.#.\n......\n.#.##.\n.#....\n......\n"},
    "robots": [
        {"start": [0, 0], "destination": [5, 5]},
        {"start": [5, 0], "destination": [0, 5]},
    ],
    "stations": [{"position": [2, 2], "chargers": 1}],
}


def test_head_on_robots_plan_around_each_other_and_arrive():
    for method in ("threshold", "fis", "reserve", "oracle"):
        run = train(FleetEnv(CORRIDOR).scenario, method, 0)
        assert [r.outcome for r in run.last.values()] == ["success", "success"], method
        # Refused a few ticks at most, not the whole episode.
        assert max(r.steps for r in run.last.values()) < 30


def test_the_detour_starts_after_patience_refused_ticks():
    env = FleetEnv(CORRIDOR)
    env.reset(seed=0)
    kinds = []
    for _ in range(12):
        infos = env.step(dict.fromkeys(env.agents, 0))[4]
        kinds.append([infos[a]["step"] for a in ("robot_0", "robot_1")])
    blocked = [k for k in kinds if "blocked" in k]
    assert 0 < len(blocked) <= PATIENCE + 1
    assert kinds[-1] == ["move", "move"]


def walk_to_d(robot: SingleRobot, limit: int = 20) -> list[tuple[int, int]]:
    """The cells robot passes through going a1 until it reaches D (or ``limit`` moves)."""
    cells = []
    for _ in range(limit):
        result = robot.step(0)
        assert result.kind == "move", result
        cells.append(robot.position)
        if result.reached:
            break
    return cells


def detour_around(robot: SingleRobot, cell: tuple[int, int]) -> None:
    """The standoff rule's replanning of the route to D (slot 0) around ``cell``."""
    detour(robot.robots[0], robot.known_mask[0], robot.arrays, robot.cache, 0, robot.number(cell))


def test_detour_avoids_the_cell_without_learning_it():
    world = World.build(4, frozenset(), (0, 0), (3, 0), (0, 3))
    straight = SingleRobot(world, AgentConfig())
    assert walk_to_d(straight) == [(1, 0), (2, 0), (3, 0)]  # the setting: through (1, 0)
    robot = SingleRobot(world, AgentConfig())
    robot.route_lengths()  # (its routes held, as a robot's are when it is refused a cell)
    known_map = int(robot.robots[0]["map"])
    detour_around(robot, (1, 0))
    assert robot.known == frozenset() and int(robot.robots[0]["map"]) == known_map
    route = walk_to_d(robot)
    assert (1, 0) not in route and route[-1] == (3, 0)
    assert (1, 0) not in robot.known


def test_no_detour_where_no_route_avoids_the_cell():
    world = World.build(3, frozenset({(0, 1), (1, 1), (2, 1)}), (0, 0), (2, 0), (0, 2))
    robot = SingleRobot(world, AgentConfig(sensing="full"))
    robot.route_lengths()
    before = robot.robots.tobytes()
    detour_around(robot, (1, 0))  # the wall leaves only the top row
    assert robot.robots.tobytes() == before  # the route stays, untouched
    detour_around(robot, (2, 0))  # never around the goal itself
    assert robot.robots.tobytes() == before
    assert walk_to_d(robot) == [(1, 0), (2, 0)]
