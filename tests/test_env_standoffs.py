"""Robots meeting head-on: swaps are refused, so after ``PATIENCE`` refused ticks a robot
plans around the cell the other holds, and both get through."""

from __future__ import annotations

from arp_agent.navigation import Navigator

from arp_agent.config import AgentConfig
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


def test_detour_avoids_the_cell_without_learning_it():
    world = World.build(4, frozenset(), (0, 0), (3, 0), (0, 3))
    nav = Navigator(world, AgentConfig())
    assert nav.detour((3, 0), (1, 0))
    route = nav.route((3, 0))
    assert (1, 0) not in route and route[-1] == (3, 0)
    assert (1, 0) not in nav.known


def test_no_detour_where_no_route_avoids_the_cell():
    world = World.build(3, frozenset({(0, 1), (1, 1), (2, 1)}), (0, 0), (2, 0), (0, 2))
    nav = Navigator(world, AgentConfig(sensing="full"))
    before = nav.route((2, 0))
    assert not nav.detour((2, 0), (1, 0))  # the wall leaves only the top row
    assert nav.route((2, 0)) == before
    assert not nav.detour((2, 0), (2, 0))  # never around the goal itself
