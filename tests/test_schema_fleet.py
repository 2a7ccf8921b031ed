"""The fleet parts of the scenario schema: random obstacles, generated robots, per-robot agents
and policies, lifelong tasks, episodes, seeds and outputs.

Every rule broken alone gives exactly its one problem line (file, YAML line, field path); the
random parts are deterministic for a seed and always valid, or refused with one clear line.
"""

from __future__ import annotations

import typing
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from conftest import BASE  # line numbers matter: see conftest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arp_agent.config import AgentConfig, LearningConfig
from arp_agent.policies.factory import METHODS
from fleet.scenario.draw import next_task
from fleet.scenario.loader import ScenarioError, load_scenarios
from fleet.scenario.model import GridSpec, PolicyName, RobotSpec, Scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "scenarios" / "examples"


GEN = """\
name: g
grid:
  size: 5
  obstacles: [[2, 0], [2, 1]]
robots:
  count: 3
  seed: 1
stations:
  - position: [4, 0]
    chargers: 1
"""

OBSTACLES = "  obstacles: [[2, 0], [2, 1]]"
DESTINATION = "    destination: [4, 4]\n"
LIFELONG = "episode: {mode: lifelong, horizon: 50}\n"
AGENT_FIELDS = "fuzzy, learning, apf, battery, reward, policy, sensing, planner, charger_ends"
POLICIES = "'fql', 'ql', 'fis', 'threshold', 'reserve', 'oracle' or 'random'"


def edited(base: str, *replacements: tuple[str, str]) -> str:
    text = base
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def random_grid(base: str, count: int, seed: int = 0) -> str:
    return edited(base, (OBSTACLES, f"  random: {{count: {count}, seed: {seed}}}"))


def with_robot_keys(keys: str, lifelong: bool = False) -> str:
    """BASE with ``keys`` (indented lines from line 8) added to its robot."""
    return edited(BASE, (DESTINATION, DESTINATION + keys)) + (LIFELONG if lifelong else "")


def write(tmp_path: Path, text: str, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(path: Path, overrides: tuple[str, ...] = ()) -> list[str]:
    """The loader's problems for ``path``, the file name cut to ``FILE``."""
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path, overrides)
    return [p.replace(str(path), "FILE", 1) for p in caught.value.problems]


def load_one(tmp_path: Path, text: str) -> Scenario:
    (scenario,) = load_scenarios(write(tmp_path, text, "ok.yaml"))
    return scenario


def free_graph(scenario: Scenario) -> nx.Graph:
    """The free cells' graph, built here from the obstacles rather than by the schema."""
    graph = nx.grid_2d_graph(scenario.grid.size, scenario.grid.size)
    graph.remove_nodes_from(scenario.obstacle_cells())
    return graph


def assert_valid_world(scenario: Scenario) -> None:
    """Every position free, starts distinct, and every robot reaches all it must."""
    graph = free_graph(scenario)
    blocked = scenario.obstacle_cells()
    stations = [s.position for s in scenario.stations]
    starts = [r.start for r in scenario.robots]
    assert len(set(starts)) == len(starts)
    for robot in scenario.robots:
        assert isinstance(robot, RobotSpec)
        goals = [*robot.destinations(), *stations]
        assert robot.start not in blocked and not set(goals) & blocked
        for goal in goals:
            assert nx.has_path(graph, robot.start, goal), (robot, goal)


# --- one rule, one problem -------------------------------------------------------------------

NO_WAY = "keeping every destination and station reachable (1000 draws from seed 0)"
CASES = {
    # grid.random
    "random and obstacles": (
        edited(BASE, ("  size: 5\n", "  size: 5\n  random: {count: 3, seed: 0}\n")),
        "FILE:4: grid.random: give either 'obstacles' or 'random', not both",
    ),
    "random and ascii": (
        edited(BASE, (OBSTACLES, "  random: {count: 3, seed: 0}\n  ascii: |\n    .....")),
        "FILE:4: grid.random: give either 'ascii' or 'random', not both",
    ),
    "all three obstacle forms": (
        edited(BASE, (OBSTACLES, OBSTACLES + "\n  random: {count: 3, seed: 0}\n  ascii: '.'")),
        "FILE:5: grid.random: give one of 'obstacles', 'ascii' and 'random', not all",
    ),
    "random count negative": (
        random_grid(BASE, -1),
        "FILE:4: grid.random.count: Input should be greater than or equal to 0, got -1",
    ),
    "random seed missing": (
        edited(BASE, (OBSTACLES, "  random: {count: 3}")),
        "FILE:4: grid.random.seed: required field is missing",
    ),
    "random seed negative": (
        random_grid(BASE, 3, -1),
        "FILE:4: grid.random.seed: Input should be greater than or equal to 0, got -1",
    ),
    "random unknown key": (
        edited(BASE, (OBSTACLES, "  random: {count: 3, seed: 0, density: 0.2}")),
        "FILE:4: grid.random.density: unknown field (allowed: count, seed)",
    ),
    "random count above the cells": (
        random_grid(BASE, 23),
        "FILE:4: grid.random.count: 23 random obstacles need 23 cells off the starts, "
        "destinations, task cells and stations, the grid has 22",
    ),
    "random obstacles that must cut a path": (
        random_grid(BASE, 22),
        f"FILE:4: grid.random.count: could not place 22 random obstacles {NO_WAY}",
    ),
    "random, a position off the grid (no draw)": (
        edited(random_grid(BASE, 3), ("destination: [4, 4]", "destination: [4, 5]")),
        "FILE:7: robots[0].destination: (4, 5) is outside the 5x5 grid",
    ),
    # robots: {count, seed, agent, policy}
    "generated count 0": (
        edited(GEN, ("count: 3", "count: 0")),
        "FILE:6: robots.count: Input should be greater than or equal to 1, got 0",
    ),
    "generated count a string": (
        edited(GEN, ("count: 3", "count: many")),
        "FILE:6: robots.count: Input should be a valid integer, got 'many'",
    ),
    "generated seed missing": (
        edited(GEN, ("  seed: 1\n", "")),
        "FILE:5: robots.seed: required field is missing",
    ),
    "generated unknown key": (
        edited(GEN, ("  seed: 1\n", "  seed: 1\n  colour: red\n")),
        "FILE:8: robots.colour: unknown field (allowed: count, seed, agent, policy)",
    ),
    "generated policy unknown": (
        edited(GEN, ("  seed: 1\n", "  seed: 1\n  policy: dqn\n")),
        f"FILE:8: robots.policy: Input should be {POLICIES}, got 'dqn'",
    ),
    "generated agent bad value": (
        edited(GEN, ("  seed: 1\n", "  seed: 1\n  agent: {learning: {gamma: 2}}\n")),
        "FILE:8: robots.agent.learning.gamma: Input should be less than or equal to 1, got 2",
    ),
    "generated agent unknown key": (
        edited(GEN, ("  seed: 1\n", "  seed: 1\n  agent: {colour: red}\n")),
        f"FILE:8: robots.agent.colour: unknown field (allowed: {AGENT_FIELDS})",
    ),
    "generated robots more than the free cells": (
        "name: g\ngrid: {size: 10, random: {count: 19, seed: 0}}\n"
        "robots: {count: 90, seed: 0}\nstations: [{position: [9, 9]}]\n",
        "FILE:3: robots.count: 90 robots need 180 free cells, the grid has 80",
    ),
    "generated robots, the station walled in": (
        edited(GEN, (OBSTACLES, "  obstacles: [[3, 0], [3, 1], [4, 1]]")),
        "FILE:6: robots.count: 3 robots need 6 free cells reachable from the stations, there are 0",
    ),
    "generated robots, a station out of reach": (
        edited(GEN, (OBSTACLES, "  obstacles: [[3, 3], [3, 4], [4, 3]]"))
        + "  - position: [4, 4]\n",
        "FILE:11: stations[1].position: station (4, 4) is not reachable from station (4, 0) "
        "of stations[0]: generated robots must reach every station",
    ),
    "generated robots, a station on an obstacle": (
        edited(GEN, (OBSTACLES, "  obstacles: [[4, 0]]")),
        "FILE:9: stations[0].position: (4, 0) is on an obstacle",
    ),
    "generated robots, random count above the cells": (
        random_grid(GEN, 25),
        "FILE:4: grid.random.count: 25 random obstacles need 25 cells off the stations, "
        "the grid has 24",
    ),
    "generated robots, random obstacles leave no room": (
        random_grid(GEN, 20),
        "FILE:6: robots.count: 3 robots need 6 free cells, the grid has 4",
    ),
    "generated robots, random obstacles must cut the stations apart": (
        edited(random_grid(GEN, 21), ("count: 3", "count: 1"), ("[4, 0]", "[0, 0]"))
        + "  - position: [4, 4]\n",
        "FILE:4: grid.random.count: could not place 21 random obstacles keeping every station "
        "reachable with room for 1 robot (1000 draws from seed 0)",
    ),
    # a robot's tasks, agent and policy
    "tasks in an episodic scenario": (
        with_robot_keys("    tasks: [[0, 4]]\n"),
        "FILE:8: robots[0].tasks: a task list needs episode.mode 'lifelong': "
        "an episodic robot stops at its destination",
    ),
    "task on the destination": (
        with_robot_keys("    tasks: [[4, 4]]\n", lifelong=True),
        "FILE:8: robots[0].tasks[0]: (4, 4) is the previous destination: there is nothing to do",
    ),
    "task on the previous task": (
        with_robot_keys("    tasks:\n      - [0, 4]\n      - [0, 4]\n", lifelong=True),
        "FILE:10: robots[0].tasks[1]: (0, 4) is the previous destination: there is nothing to do",
    ),
    "task off the grid": (
        with_robot_keys("    tasks: [[5, 0]]\n", lifelong=True),
        "FILE:8: robots[0].tasks[0]: (5, 0) is outside the 5x5 grid",
    ),
    "task on an obstacle": (
        with_robot_keys("    tasks: [[0, 4], [2, 1]]\n", lifelong=True),
        "FILE:8: robots[0].tasks[1]: (2, 1) is on an obstacle",
    ),
    "task out of reach": (
        edited(
            with_robot_keys("    tasks: [[0, 4]]\n", lifelong=True),
            (OBSTACLES, "  obstacles: [[0, 3], [1, 4]]"),
        ),
        "FILE:8: robots[0].tasks[0]: task (0, 4) is not reachable from start (0, 0)",
    ),
    "task not a cell": (
        with_robot_keys("    tasks: [3]\n", lifelong=True),
        "FILE:8: robots[0].tasks[0]: Input should be a list, got 3",
    ),
    "tasks not a list": (
        with_robot_keys("    tasks: 3\n", lifelong=True),
        "FILE:8: robots[0].tasks: Input should be a list, got 3",
    ),
    "robot agent bad value": (
        with_robot_keys("    agent:\n      learning:\n        gamma: 2\n"),
        "FILE:10: robots[0].agent.learning.gamma: Input should be less than or equal to 1, got 2",
    ),
    "robot agent bad choice": (
        with_robot_keys("    agent: {sensing: sonar}\n"),
        "FILE:8: robots[0].agent.sensing: Input should be 'bump' or 'full', got 'sonar'",
    ),
    "robot agent unknown key": (
        with_robot_keys("    agent: {colour: red}\n"),
        f"FILE:8: robots[0].agent.colour: unknown field (allowed: {AGENT_FIELDS})",
    ),
    "robot agent unknown nested key": (
        with_robot_keys("    agent: {apf: {rh0: 1}}\n"),
        "FILE:8: robots[0].agent.apf.rh0: unknown field (allowed: xi, eta, rho0, repulsion)",
    ),
    "robot agent not a mapping": (
        with_robot_keys("    agent: 3\n"),
        "FILE:8: robots[0].agent: Input should be a mapping, got 3",
    ),
    "robot agent block not a mapping": (
        with_robot_keys("    agent: {learning: 3}\n"),
        "FILE:8: robots[0].agent.learning: Input should be a mapping, got 3",
    ),
    "robot policy unknown": (
        with_robot_keys("    policy: dqn\n"),
        f"FILE:8: robots[0].policy: Input should be {POLICIES}, got 'dqn'",
    ),
    "robot unknown key": (
        with_robot_keys("    colour: red\n"),
        "FILE:8: robots[0].colour: unknown field "
        "(allowed: start, destination, tasks, agent, policy)",
    ),
    # scenario level
    "policy unknown": (
        BASE + "policy: dqn\n",
        f"FILE:11: policy: Input should be {POLICIES}, got 'dqn'",
    ),
    "station_choice unknown": (
        BASE + "station_choice: random\n",
        "FILE:11: station_choice: Input should be 'nearest' or 'least_queued', got 'random'",
    ),
    "max_cycles 0": (
        BASE + "episode: {max_cycles: 0}\n",
        "FILE:11: episode.max_cycles: Input should be greater than or equal to 1, got 0",
    ),
    "max_cycles not an integer": (
        BASE + "episode: {max_cycles: 1.5}\n",
        "FILE:11: episode.max_cycles: Input should be a valid integer, got 1.5",
    ),
    "mode unknown": (
        BASE + "episode: {mode: forever}\n",
        "FILE:11: episode.mode: Input should be 'episodic' or 'lifelong', got 'forever'",
    ),
    "lifelong without a horizon": (
        BASE + "episode:\n  mode: lifelong\n",
        "FILE:11: episode.horizon: required when mode is 'lifelong': "
        "the ticks of a lifelong episode",
    ),
    "horizon in an episodic scenario": (
        BASE + "episode:\n  horizon: 50\n",
        "FILE:12: episode.horizon: only a lifelong episode has a horizon (mode is 'episodic'): "
        "use max_cycles",
    ),
    "max_cycles in a lifelong scenario": (
        BASE + "episode:\n  mode: lifelong\n  horizon: 50\n  max_cycles: 20\n",
        "FILE:14: episode.max_cycles: a lifelong episode lasts 'horizon' ticks: "
        "give horizon, not max_cycles",
    ),
    "horizon 0": (
        BASE + "episode: {mode: lifelong, horizon: 0}\n",
        "FILE:11: episode.horizon: Input should be greater than or equal to 1, got 0",
    ),
    "task_seed negative": (
        BASE + "episode: {task_seed: -1}\n",
        "FILE:11: episode.task_seed: Input should be greater than or equal to 0, got -1",
    ),
    "episode unknown key": (
        BASE + "episode: {length: 3}\n",
        "FILE:11: episode.length: unknown field "
        "(allowed: max_cycles, mode, horizon, task_seed, redraw)",
    ),
    "seeds empty": (BASE + "seeds: []\n", "FILE:11: seeds: needs at least 1 item, got 0"),
    "seeds repeated": (
        BASE + "seeds: [1, 2, 1]\n",
        "FILE:11: seeds[2]: 1 is listed twice (also seeds[0])",
    ),
    "seed negative": (
        BASE + "seeds: [-1]\n",
        "FILE:11: seeds[0]: Input should be greater than or equal to 0, got -1",
    ),
    "seeds not a list": (BASE + "seeds: 3\n", "FILE:11: seeds: Input should be a list, got 3"),
    "animate not a bool": (
        BASE + "outputs: {animate: 3}\n",
        "FILE:11: outputs.animate: Input should be a valid boolean, got 3",
    ),
    "outputs dir empty": (
        BASE + "outputs: {dir: ''}\n",
        "FILE:11: outputs.dir: String should have at least 1 character, got ''",
    ),
    "outputs unknown key": (
        BASE + "outputs: {format: png}\n",
        "FILE:11: outputs.format: unknown field (allowed: dir, animate)",
    ),
}


@pytest.mark.parametrize(("text", "expected"), CASES.values(), ids=CASES.keys())
def test_one_broken_rule_gives_one_exact_problem(tmp_path: Path, text: str, expected: str) -> None:
    assert problems_of(write(tmp_path, text)) == [expected]


def test_the_base_files_are_valid(tmp_path: Path) -> None:
    for text in (BASE, GEN, random_grid(BASE, 3), random_grid(GEN, 3)):
        assert_valid_world(load_one(tmp_path, text))


def test_a_problem_from_an_override_names_it(tmp_path: Path) -> None:
    assert problems_of(write(tmp_path, GEN), ("robots.count=90",)) == [
        "FILE: robots.count: 90 robots need 180 free cells, the grid has 22 "
        "(from --set robots.count=90)"
    ]


# --- the examples ----------------------------------------------------------------------------


def test_every_example_loads() -> None:
    files = sorted(EXAMPLES.glob("*.yaml"))
    assert {f.name for f in files} >= {
        "ascii.yaml",
        "generated.yaml",
        "heterogeneous.yaml",
        "lifelong.yaml",
    }
    for path in files:
        for scenario in load_scenarios(path):
            assert_valid_world(scenario)


def test_example_generated() -> None:
    (scenario,) = load_scenarios(EXAMPLES / "generated.yaml")
    assert len(scenario.robots) == 6 and len(scenario.obstacle_cells()) == 15
    assert {scenario.policy_for(i) for i in range(6)} == {"threshold"}
    assert scenario.agent_for(0).policy.threshold == 40
    assert scenario.agent_for(0).battery.drain_per_step == 4.0
    assert scenario.episode_length() == 150 and scenario.seeds == (0, 1, 2)
    cells = [c for r in scenario.robots for c in (r.start, r.destination)]
    assert len(set(cells)) == 12  # starts and destinations all distinct
    assert not set(cells) & {s.position for s in scenario.stations}


def test_example_heterogeneous() -> None:
    (scenario,) = load_scenarios(EXAMPLES / "heterogeneous.yaml")
    assert [scenario.policy_for(i) for i in range(3)] == ["fql", "ql", "reserve"]
    assert scenario.agent_for(0) is scenario.agent
    ql = scenario.agent_for(1)
    assert ql.learning == LearningConfig(alpha=0.05)
    assert ql.battery.drain_per_step == 3.0  # the scenario's, untouched by the robot
    reserve = scenario.agent_for(2)
    assert (reserve.battery.drain_per_step, reserve.policy.reserve_safety) == (6.0, 1.5)
    assert reserve.policy.reserve_threshold == 10.0
    assert scenario.station_choice == "least_queued"
    assert (scenario.outputs.dir, scenario.outputs.animate) == ("out/mixed-fleet", True)


def test_example_lifelong() -> None:
    (scenario,) = load_scenarios(EXAMPLES / "lifelong.yaml")
    assert scenario.episode.mode == "lifelong" and scenario.episode_length() == 400
    assert scenario.robots[0].destinations() == ((7, 7), (0, 7), (7, 0), (3, 3))
    assert scenario.robots[1].tasks == ()
    assert scenario.episode.task_seed == 42


def test_example_ascii() -> None:
    (scenario,) = load_scenarios(EXAMPLES / "ascii.yaml")
    assert scenario.grid.ascii is not None
    assert (1, 1) in scenario.obstacle_cells() and (1, 0) not in scenario.obstacle_cells()


# --- random parts: deterministic, valid, in order --------------------------------------------

GENERATED = EXAMPLES / "generated.yaml"


def world_of(*overrides: str) -> tuple[frozenset, tuple[RobotSpec, ...]]:
    (scenario,) = load_scenarios(GENERATED, overrides)
    return scenario.obstacle_cells(), scenario.robots


def test_generated_world_is_the_same_for_a_seed() -> None:
    assert world_of() == world_of()
    assert world_of("robots.seed=3") == world_of("robots.seed=3")


def test_robot_seed_changes_the_robots_not_the_obstacles() -> None:
    """Obstacles are drawn first, so the robots' seed cannot move them."""
    obstacles, robots = world_of()
    other_obstacles, other_robots = world_of("robots.seed=12")
    assert other_obstacles == obstacles
    assert other_robots != robots


def test_grid_seed_changes_the_obstacles() -> None:
    obstacles, _ = world_of()
    assert world_of("grid.random.seed=8")[0] != obstacles


def test_random_obstacles_around_listed_robots(tmp_path: Path) -> None:
    text = with_robot_keys("    tasks: [[0, 4], [4, 2]]\n", lifelong=True)
    scenario = load_one(tmp_path, random_grid(text, 6, seed=5))
    assert len(scenario.obstacle_cells()) == 6
    assert_valid_world(scenario)
    assert scenario.free_graph().number_of_nodes() == 25 - 6
    again = load_one(tmp_path, random_grid(text, 6, seed=5))
    assert again.obstacle_cells() == scenario.obstacle_cells()
    seeds = {load_one(tmp_path, random_grid(text, 6, seed=s)).obstacle_cells() for s in range(5)}
    assert len(seeds) > 1


def test_a_bare_random_grid_has_no_obstacles_yet() -> None:
    grid = GridSpec.model_validate({"size": 4, "random": {"count": 2, "seed": 0}})
    with pytest.raises(ValueError, match="drawn by its scenario"):
        grid.cells()


def test_scenarios_of_a_suite_draw_their_own_obstacles(tmp_path: Path) -> None:
    text = """\
x-grid: &grid {size: 6, random: {count: 8, seed: 2}}
scenarios:
  - {name: a, grid: *grid, robots: [{start: [0, 0], destination: [5, 5]}],
     stations: [{position: [5, 0]}]}
  - {name: b, grid: *grid, robots: {count: 2, seed: 0}, stations: [{position: [0, 5]}]}
"""
    a, b = load_scenarios(write(tmp_path, text, "suite.yaml"))
    for scenario in (a, b):
        assert len(scenario.obstacle_cells()) == 8
        assert_valid_world(scenario)
    assert (5, 0) not in a.obstacle_cells() and (0, 5) not in b.obstacle_cells()


def test_generated_robots_from_python() -> None:
    data = {
        "name": "p",
        "grid": {"size": 6, "obstacles": [[2, 2]]},
        "robots": {"count": 4, "seed": 9, "policy": "oracle"},
        "stations": [{"position": [5, 5]}],
    }
    scenario = Scenario.model_validate(data)
    assert isinstance(scenario.robots, tuple) and len(scenario.robots) == 4
    assert all(r.policy == "oracle" and r.agent is None for r in scenario.robots)
    assert Scenario.model_validate(data).robots == scenario.robots
    assert Scenario.model_validate(scenario) is scenario


# --- agent_for, policy_for, episodes ---------------------------------------------------------


def test_agent_for_merges_mappings_field_by_field(tmp_path: Path) -> None:
    keys = "    agent:\n      fuzzy: {battery: {VLB: [0, 0, 10, 30]}}\n      apf: {xi: 1.0}\n"
    scenario = load_one(tmp_path, with_robot_keys(keys) + "agent: {apf: {eta: 50}}\n")
    merged = scenario.agent_for(0)
    assert (merged.apf.xi, merged.apf.eta, merged.apf.rho0) == (1.0, 50.0, 2.0)
    assert merged.fuzzy.battery["VLB"] == (0.0, 0.0, 10.0, 30.0)
    assert merged.fuzzy.battery["LB"] == AgentConfig().fuzzy.battery["LB"]
    assert isinstance(merged, AgentConfig)


def test_agent_for_follows_a_replaced_scenario_agent(tmp_path: Path) -> None:
    scenario = load_one(tmp_path, with_robot_keys("    agent: {apf: {xi: 1.0}}\n"))
    copy = scenario.model_copy(update={"agent": AgentConfig(sensing="full")})
    assert copy.agent_for(0).sensing == "full" and copy.agent_for(0).apf.xi == 1.0
    assert scenario.agent_for(0).sensing == "bump"


def test_policy_for(tmp_path: Path) -> None:
    robot = "  - {start: [0, 4], destination: [4, 4], policy: fis}\n"
    text = edited(BASE, ("stations:\n", robot + "stations:\n"))
    scenario = load_one(tmp_path, text + "policy: random\n")
    assert [scenario.policy_for(0), scenario.policy_for(1)] == ["random", "fis"]
    assert load_one(tmp_path, BASE).policy_for(0) == "fql"


def test_policy_names_are_the_methods() -> None:
    assert typing.get_args(PolicyName) == METHODS


def test_defaults(tmp_path: Path) -> None:
    scenario = load_one(tmp_path, BASE)
    assert (scenario.policy, scenario.station_choice) == ("fql", "nearest")
    assert (scenario.episode.mode, scenario.episode.max_cycles) == ("episodic", None)
    assert scenario.episode_length() == scenario.training.max_steps == 100
    assert scenario.seeds == (0,)
    assert (scenario.outputs.dir, scenario.outputs.animate) == ("out", False)
    assert scenario.robots[0].tasks == () and scenario.robots[0].agent is None


def test_episode_length(tmp_path: Path) -> None:
    assert load_one(tmp_path, BASE + "episode: {max_cycles: 30}\n").episode_length() == 30
    assert load_one(tmp_path, BASE + LIFELONG).episode_length() == 50


def test_task_cells_and_next_task(tmp_path: Path) -> None:
    scenario = load_one(tmp_path, edited(BASE, (OBSTACLES, "  obstacles: [[0, 3], [1, 4]]")))
    cells = scenario.task_cells()
    assert len(cells) == 25 - 2 - 1 - 1  # obstacles, the walled-in (0, 4), the station
    assert (4, 0) not in cells and (0, 4) not in cells and cells == tuple(sorted(cells))
    draws = [next_task(cells, (0, 0), np.random.default_rng(7)) for _ in range(2)]
    assert draws[0] == draws[1] != (0, 0) and draws[0] in cells
    with pytest.raises(ValueError, match="no task cell"):
        next_task([(1, 1)], (1, 1), np.random.default_rng(0))


# --- random sizes, counts and seeds ----------------------------------------------------------

FEW = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def listed_case(draw: st.DrawFn) -> tuple[int, int, int, list[tuple[int, int]]]:
    size = draw(st.integers(2, 9))
    cells = [(x, y) for x in range(size) for y in range(size)]
    picks = draw(st.lists(st.sampled_from(cells), min_size=3, max_size=3, unique=True))
    count = draw(st.integers(0, size * size))
    return size, count, draw(st.integers(0, 2**32)), picks


@FEW
@given(listed_case())
def test_random_obstacles_are_valid_or_one_clear_problem(
    tmp_path_factory: pytest.TempPathFactory, case: tuple[int, int, int, list[tuple[int, int]]]
) -> None:
    size, count, seed, (start, goal, station) = case
    text = (
        f"name: h\ngrid: {{size: {size}, random: {{count: {count}, seed: {seed}}}}}\n"
        f"robots: [{{start: {list(start)}, destination: {list(goal)}}}]\n"
        f"stations: [{{position: {list(station)}}}]\n"
    )
    path = write(tmp_path_factory.mktemp("h"), text)
    try:
        (scenario,) = load_scenarios(path)
    except ScenarioError as err:
        room = size * size - 3
        expected = (
            f"{count} random obstacles need {count} cells off the starts, destinations, task "
            f"cells and stations, the grid has {room}"
            if count > room
            else f"could not place {count} random obstacles keeping every destination and "
            f"station reachable (1000 draws from seed {seed})"
        )
        assert err.problems == [f"{path}:2: grid.random.count: {expected}"]
        assert count > 0
        return
    assert len(scenario.obstacle_cells()) == count
    assert_valid_world(scenario)


@st.composite
def generated_case(draw: st.DrawFn) -> tuple[int, int, int, int, int, list[tuple[int, int]]]:
    size = draw(st.integers(2, 9))
    cells = [(x, y) for x in range(size) for y in range(size)]
    stations = draw(st.lists(st.sampled_from(cells), min_size=1, max_size=2, unique=True))
    count = draw(st.integers(0, size * size))
    robots = draw(st.integers(1, max(1, size * size // 2)))
    return size, count, draw(st.integers(0, 2**32)), robots, draw(st.integers(0, 99)), stations


@FEW
@given(generated_case())
def test_generated_robots_on_random_obstacles_are_valid_or_one_clear_problem(
    tmp_path_factory: pytest.TempPathFactory,
    case: tuple[int, int, int, int, int, list[tuple[int, int]]],
) -> None:
    size, count, seed, robots, robot_seed, stations = case
    text = (
        f"name: h\ngrid: {{size: {size}, random: {{count: {count}, seed: {seed}}}}}\n"
        f"robots: {{count: {robots}, seed: {robot_seed}}}\n"
        f"stations: [{', '.join(f'{{position: {list(s)}}}' for s in stations)}]\n"
    )
    path = write(tmp_path_factory.mktemp("h"), text)
    try:
        (scenario,) = load_scenarios(path)
    except ScenarioError as err:
        cells = size * size - len(stations)
        if count > cells:
            expected = (
                f"2: grid.random.count: {count} random obstacles need {count} cells off the "
                f"stations, the grid has {cells}"
            )
        elif 2 * robots > cells - count:
            need = "1 robot needs 2" if robots == 1 else f"{robots} robots need {2 * robots}"
            expected = f"3: robots.count: {need} free cells, the grid has {cells - count}"
        else:
            expected = (
                f"2: grid.random.count: could not place {count} random obstacles keeping every "
                f"station reachable with room for {robots} robot{'s' if robots != 1 else ''} "
                f"(1000 draws from seed {seed})"
            )
        assert err.problems == [f"{path}:{expected}"]
        return
    assert len(scenario.robots) == robots and len(scenario.obstacle_cells()) == count
    assert_valid_world(scenario)
    cells = [c for r in scenario.robots for c in (r.start, r.destination)]
    assert len(set(cells)) == 2 * robots
    assert not set(cells) & {tuple(s) for s in stations}
