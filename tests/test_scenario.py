"""The scenario schema and loader: the shipped files load, and every broken file is reported
as exact one-line problems naming the file, the YAML line and the field."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from conftest import BASE  # line numbers matter: see conftest
from pydantic import ValidationError

from arp_agent.config import LearningConfig, TrainingConfig
from arp_agent.world import World
from fleet.scenario.loader import ScenarioError, load_scenarios
from fleet.scenario.model import Scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def write(tmp_path: Path, text: str, name: str = "bad.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(path: Path) -> list[str]:
    """The problems the loader reports for ``path``, with the file name cut to ``FILE``."""
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path)
    assert str(caught.value) == "\n".join(caught.value.problems)
    return [p.replace(str(path), "FILE", 1) for p in caught.value.problems]


def edited(*replacements: tuple[str, str]) -> str:
    text = BASE
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    return text


# --- the shipped scenario files --------------------------------------------------------------


def test_base_is_valid(tmp_path: Path) -> None:
    (scenario,) = load_scenarios(write(tmp_path, BASE))
    assert scenario.obstacle_cells() == frozenset({(2, 0), (2, 1)})
    assert scenario.to_world() == World(5, frozenset({(2, 0), (2, 1)}), (0, 0), (4, 4), (4, 0))


def test_paper_has_fifteen_scenarios_of_twenty_obstacles(paper: list[Scenario]) -> None:
    assert [s.name for s in paper] == [f"paper-{k:02d}" for k in range(1, 16)]
    for scenario in paper:
        world = scenario.to_world()
        assert world.size == 10
        assert (world.start, world.destination, world.station) == ((0, 0), (5, 9), (9, 5))
        assert len(scenario.grid.obstacles or ()) == 20
        assert len(world.obstacles) == 20
        assert scenario.stations[0].chargers == 1
    assert len({s.obstacle_cells() for s in paper}) == 15  # fifteen different maps


def test_paper_defaults_are_the_design_defaults(paper: list[Scenario]) -> None:
    assert paper[0].agent.battery.drain_per_step == 1.8245
    assert paper[0].training.max_steps == 100


def test_long_trip_needs_the_station() -> None:
    """Direct trip drains more than a battery; each leg via the station leaves a quarter."""
    scenarios = load_scenarios(SCENARIOS / "long_trip.yaml")
    assert scenarios
    for scenario in scenarios:
        world = scenario.to_world()
        graph = nx.grid_2d_graph(world.size, world.size)
        graph.remove_nodes_from(world.obstacles)
        steps = {
            leg: nx.shortest_path_length(graph, a, b)
            for leg, (a, b) in {
                "direct": (world.start, world.destination),
                "to station": (world.start, world.station),
                "onward": (world.station, world.destination),
            }.items()
        }
        drain = scenario.agent.battery.drain_per_step
        capacity = scenario.agent.battery.capacity
        assert steps["direct"] * drain > capacity, scenario.name
        assert steps["to station"] * drain <= 0.75 * capacity, scenario.name
        assert steps["onward"] * drain <= 0.75 * capacity, scenario.name
        assert scenario.training.max_steps == 200


# --- one rule, one problem -------------------------------------------------------------------

ALLOWED = (
    "allowed: name, description, grid, robots, stations, agent, training, policy, "
    "station_choice, episode, tasks, dispatch, seeds, outputs"
)
CASES = {
    "unknown field": (
        edited(("name: t\n", "name: t\ncolour: red\n")),
        f"FILE:2: colour: unknown field ({ALLOWED})",
    ),
    "unknown nested field": (
        edited(("    chargers: 1\n", "    chargers: 1\n    charger: 2\n")),
        "FILE:11: stations[0].charger: unknown field "
        "(allowed: position, chargers, charge_model, discipline, critical)",
    ),
    "wrong type": (
        edited(("size: 5", "size: five")),
        "FILE:3: grid.size: Input should be a valid integer, got 'five'",
    ),
    "cell not a pair": (
        edited(("start: [0, 0]", "start: 0")),
        "FILE:6: robots[0].start: Input should be a list, got 0",
    ),
    "negative size": (
        edited(("size: 5", "size: -5")),
        "FILE:3: grid.size: Input should be greater than 0, got -5",
    ),
    "obstacle outside grid": (
        edited(("  obstacles: [[2, 0], [2, 1]]", "  obstacles:\n    - [2, 0]\n    - [5, 1]")),
        "FILE:6: grid.obstacles[1]: (5, 1) is outside the 5x5 grid",
    ),
    "duplicate obstacle": (
        edited(("[[2, 0], [2, 1]]", "[[2, 0], [2, 1], [2, 0]]")),
        "FILE:4: grid.obstacles[2]: (2, 0) is listed twice (also obstacles[0])",
    ),
    "start on obstacle": (
        edited(("[[2, 0], [2, 1]]", "[[2, 0], [0, 0]]")),
        "FILE:6: robots[0].start: (0, 0) is on an obstacle",
    ),
    "destination outside grid": (
        edited(("destination: [4, 4]", "destination: [4, 5]")),
        "FILE:7: robots[0].destination: (4, 5) is outside the 5x5 grid",
    ),
    "destination unreachable": (
        edited(("[[2, 0], [2, 1]]", "[[3, 4], [4, 3]]")),
        "FILE:7: robots[0].destination: destination (4, 4) is not reachable from start (0, 0)",
    ),
    "station unreachable": (
        edited(("[[2, 0], [2, 1]]", "[[3, 0], [4, 1]]")),
        "FILE:9: stations[0].position: station (4, 0) is not reachable from start (0, 0)",
    ),
    "station on obstacle": (
        edited(("[[2, 0], [2, 1]]", "[[4, 0]]")),
        "FILE:9: stations[0].position: (4, 0) is on an obstacle",
    ),
    "duplicate starts": (
        edited(("stations:\n", "  - start: [0, 0]\n    destination: [1, 4]\nstations:\n")),
        "FILE:8: robots[1].start: (0, 0) is also the start of robots[0]",
    ),
    "duplicate stations": (
        edited(("    chargers: 1\n", "    chargers: 1\n  - position: [4, 0]\n")),
        "FILE:11: stations[1].position: (4, 0) is also the position of stations[0]",
    ),
    "no robots": (
        edited(("robots:\n  - start: [0, 0]\n    destination: [4, 4]\n", "robots: []\n")),
        "FILE:5: robots: needs at least 1 item, got 0",
    ),
    "no stations": (
        edited(("stations:\n  - position: [4, 0]\n    chargers: 1\n", "stations: []\n")),
        "FILE:8: stations: needs at least 1 item, got 0",
    ),
    "missing field": (
        edited(("robots:\n  - start: [0, 0]\n    destination: [4, 4]\n", "")),
        "FILE:1: robots: required field is missing",
    ),
    "a count given true": (
        BASE + "training:\n  max_steps: true\n",
        "FILE:12: training.max_steps: should be a number, got True",
    ),
    "a rate given yes (YAML 1.1's true)": (
        BASE + "agent:\n  learning: {alpha: yes}\n",
        "FILE:12: agent.learning.alpha: should be a number, got True",
    ),
    "a breakpoint given true": (
        BASE + "agent:\n  fuzzy:\n    distance: {C: [0, 0, 15, true], N: [15, 35, 55, 75], "
        "F: [55, 75, 100, 100]}\n",
        "FILE:13: agent.fuzzy.distance.C[3]: should be a number, got True",
    ),
    "chargers 0": (
        edited(("chargers: 1", "chargers: 0")),
        "FILE:10: stations[0].chargers: Input should be greater than or equal to 1, got 0",
    ),
    "both ascii and obstacles": (
        edited(("  size: 5\n", "  size: 5\n  ascii: |\n    .....\n")),
        "FILE:4: grid.ascii: give either 'obstacles' or 'ascii', not both",
    ),
    "neither ascii nor obstacles": (
        edited(("  obstacles: [[2, 0], [2, 1]]\n", "")),
        "FILE:2: grid: give the obstacles, as 'obstacles: [[x, y], ...]', as 'ascii:' "
        "or as 'random: {count: N, seed: S}'",
    ),
    "ascii too few rows": (
        edited(("  obstacles: [[2, 0], [2, 1]]", "  ascii: |\n    ..#..\n    .....")),
        "FILE:4: grid.ascii: the map has 2 rows, expected 5",
    ),
    "a bad AgentConfig value": (
        BASE + "agent:\n  learning:\n    gamma: 2\n",
        "FILE:13: agent.learning.gamma: Input should be less than or equal to 1, got 2",
    ),
    "a name that is a path": (
        edited(("name: t", "name: ../../t")),
        "FILE:1: name: names a folder: no '/', '\\' or NUL, and not '.' or '..', got '../../t'",
    ),
    "a battery over 100 %": (
        BASE + "agent:\n  battery:\n    capacity: 150\n",
        "FILE:13: agent.battery.capacity: Input should be less than or equal to 100, got 150",
    ),
    "an infinite field radius": (
        BASE + "agent:\n  apf:\n    rho0: .inf\n",
        "FILE:13: agent.apf.rho0: Input should be less than or equal to 256, got inf",
    ),
    "a field radius past the largest grid": (
        BASE + "agent:\n  apf:\n    rho0: 1000\n",
        "FILE:13: agent.apf.rho0: Input should be less than or equal to 256, got 1000",
    ),
    "a bad AgentConfig choice": (
        BASE + "agent: {sensing: sonar}\n",
        "FILE:11: agent.sensing: Input should be 'bump' or 'full', got 'sonar'",
    ),
    "a bad TrainingConfig value": (
        BASE + "training: {max_steps: 0}\n",
        "FILE:11: training.max_steps: Input should be greater than 0, got 0",
    ),
    "duplicate key": (
        BASE + "name: u\n",
        "FILE:11: name: duplicate key (first at line 1)",
    ),
    "YAML syntax error": (
        edited(("[[2, 0], [2, 1]]", "[[2, 0], [2, 1]")),
        "FILE:5: YAML syntax error: expected ',' or ']', but got '<scalar>' "
        "(while parsing a flow sequence started at line 4)",
    ),
    "tab indentation": (
        edited(("  size: 5", "\tsize: 5")),
        "FILE:3: YAML syntax error: found character '\\t' that cannot start any token "
        "(while scanning for the next token)",
    ),
    "unsafe tag": (
        "name: !!python/object/apply:os.system [ls]\n",
        "FILE:1: YAML error: could not determine a constructor for the tag "
        "'tag:yaml.org,2002:python/object/apply:os.system'",
    ),
    "empty file": ("", "FILE: the file is empty: expected a scenario or 'scenarios:'"),
    "nested hundreds deep": (
        "name: t\ndescription: " + "[" * 500 + "]" * 500 + "\n",
        "FILE: nested too deeply (lists or mappings inside each other hundreds deep)",
    ),
    "only comments": (
        "# nothing yet\n",
        "FILE: the file is empty: expected a scenario or 'scenarios:'",
    ),
    "top level a list": (
        "- name: t\n",
        "FILE:1: the top level must be a mapping (a scenario, or 'scenarios:' with a list of "
        "them), got a list",
    ),
    "empty suite": ("scenarios: []\n", "FILE:1: scenarios: needs at least 1 item, got 0"),
    "suite item not a mapping": (
        "scenarios: [3]\n",
        "FILE:1: scenarios[0]: Input should be a mapping, got 3",
    ),
}


@pytest.mark.parametrize(("text", "expected"), CASES.values(), ids=CASES.keys())
def test_one_broken_rule_gives_one_exact_problem(tmp_path: Path, text: str, expected: str) -> None:
    assert problems_of(write(tmp_path, text)) == [expected]


def test_ascii_bad_character_and_wrong_width(tmp_path: Path) -> None:
    ascii_map = "  ascii: |\n" + "    ..#..\n" * 3 + "    ..x..\n    ....\n"
    text = edited(("  obstacles: [[2, 0], [2, 1]]", ascii_map))
    assert problems_of(write(tmp_path, text)) == [
        "FILE:4: grid.ascii: row 3 has 'x': use '.' for free, '#' for obstacle "
        "and 'o' for open floor",
        "FILE:4: grid.ascii: row 4 has 4 columns, expected 5",
    ]


def test_the_message_starts_with_the_file_as_given(tmp_path: Path) -> None:
    path = write(tmp_path, edited(("size: 5", "size: -5")))
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(str(path))
    assert caught.value.problems == [f"{path}:3: grid.size: Input should be greater than 0, got -5"]


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    assert problems_of(tmp_path / "nope.yaml") == ["FILE: no such file"]
    assert problems_of(tmp_path) == ["FILE: is a folder, not a file"]
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe")
    assert problems_of(binary) == ["FILE: not UTF-8 text (invalid start byte at byte 0)"]


def test_every_problem_of_a_file_is_reported_at_once(tmp_path: Path) -> None:
    text = edited(
        ("[[2, 0], [2, 1]]", "[[2, 0], [9, 9], [2, 0], [-1, 0]]"),
        ("chargers: 1", "chargers: 0"),
    )
    text += "agent: {learning: {gamma: 2}}\n"
    assert problems_of(write(tmp_path, text)) == [
        "FILE:4: grid.obstacles[1]: (9, 9) is outside the 5x5 grid",
        "FILE:4: grid.obstacles[2]: (2, 0) is listed twice (also obstacles[0])",
        "FILE:4: grid.obstacles[3]: (-1, 0) is outside the 5x5 grid",
        "FILE:10: stations[0].chargers: Input should be greater than or equal to 1, got 0",
        "FILE:11: agent.learning.gamma: Input should be less than or equal to 1, got 2",
    ]


def test_every_cross_field_problem_of_a_scenario_is_reported(tmp_path: Path) -> None:
    text = edited(
        ("[[2, 0], [2, 1]]", "[[1, 0], [1, 1], [0, 1]]"),  # walls the start in
        ("stations:\n", "  - start: [0, 0]\n    destination: [9, 4]\nstations:\n"),
    )
    assert problems_of(write(tmp_path, text)) == [
        "FILE:7: robots[0].destination: destination (4, 4) is not reachable from start (0, 0) "
        "of robots[0]",
        "FILE:8: robots[1].start: (0, 0) is also the start of robots[0]",
        "FILE:9: robots[1].destination: (9, 4) is outside the 5x5 grid",
        "FILE:11: stations[0].position: station (4, 0) is not reachable from start (0, 0) "
        "of robots[0]",
    ]  # robots[1] is not checked for reachability: its start is already reported


# --- suites, anchors, ascii ------------------------------------------------------------------

SUITE = """\
x-shared: &shared
  grid:
    size: 5
    obstacles: [[2, 0], [2, 1]]
  stations:
    - position: [4, 0]
scenarios:
  - <<: *shared
    name: first
    robots: [{start: [0, 0], destination: [4, 4]}]
  - <<: *shared
    name: second
    robots: [{start: [0, 4], destination: [4, 4]}]
"""


def test_suite_with_anchor_and_extension_key(tmp_path: Path) -> None:
    first, second = load_scenarios(write(tmp_path, SUITE))
    assert (first.name, second.name) == ("first", "second")
    assert first.grid == second.grid
    assert second.to_world().start == (0, 4)


def test_a_problem_in_a_merged_anchor_points_at_the_anchor(tmp_path: Path) -> None:
    text = SUITE.replace("    - position: [4, 0]", "    - position: [4, 0]\n      chargers: 0")
    assert problems_of(write(tmp_path, text)) == [
        "FILE:7: scenarios[0].stations[0].chargers: "
        "Input should be greater than or equal to 1, got 0",
        "FILE:7: scenarios[1].stations[0].chargers: "
        "Input should be greater than or equal to 1, got 0",
    ]


def test_suite_problems_name_the_scenario(tmp_path: Path) -> None:
    text = SUITE.replace("[0, 4]", "[2, 1]")
    assert problems_of(write(tmp_path, text)) == [
        "FILE:13: scenarios[1].robots[0].start: (2, 1) is on an obstacle",
    ]


def test_suite_names_are_distinct(tmp_path: Path) -> None:
    text = SUITE.replace("name: second", "name: first")
    assert problems_of(write(tmp_path, text)) == [
        "FILE:12: scenarios[1].name: 'first' is also the name of scenarios[0]",
    ]


def test_suite_unknown_top_level_key(tmp_path: Path) -> None:
    assert problems_of(write(tmp_path, SUITE + "name: x\n")) == [
        "FILE:14: name: unknown field (allowed: scenarios)"
    ]


def test_extension_key_in_a_single_scenario(tmp_path: Path) -> None:
    (scenario,) = load_scenarios(write(tmp_path, "x-note: anything\n" + BASE))
    assert scenario.name == "t"


def test_ascii_map_rows_are_y_and_columns_x(tmp_path: Path) -> None:
    ascii_map = "  ascii: |\n" + "    ..#..\n" * 2 + "    .....\n" * 3
    text = edited(("  obstacles: [[2, 0], [2, 1]]", ascii_map))
    (scenario,) = load_scenarios(write(tmp_path, text))
    assert scenario.obstacle_cells() == frozenset({(2, 0), (2, 1)})


def test_to_world_needs_exactly_one_robot_and_station(tmp_path: Path) -> None:
    text = edited(("stations:\n", "  - start: [1, 0]\n    destination: [4, 3]\nstations:\n"))
    (scenario,) = load_scenarios(write(tmp_path, text))
    with pytest.raises(ValueError, match="needs exactly one of each"):
        scenario.to_world()


def test_models_checked_from_python_too() -> None:
    data = {
        "name": "p",
        "grid": {"size": 3, "obstacles": [[3, 0]]},
        "robots": [{"start": [0, 0], "destination": [2, 2]}],
        "stations": [{"position": [1, 1]}],
    }
    with pytest.raises(ValidationError, match=r"obstacles\[0\]: \(3, 0\) is outside the 3x3 grid"):
        Scenario.model_validate(data)


def test_destination_on_the_start_is_refused(tmp_path):
    path = tmp_path / "same.yaml"
    path.write_text(
        "name: s\ngrid: {size: 4, obstacles: []}\nrobots:\n"
        "  - {start: [1, 1], destination: [1, 1]}\nstations:\n  - {position: [3, 3]}\n"
    )
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path)
    assert caught.value.problems == [
        f"{path}:4: robots[0].destination: (1, 1) is the start: there is nothing to do"
    ]


def test_a_lifelong_map_without_two_task_cells_is_refused(tmp_path: Path) -> None:
    text = (
        "name: t\n"
        "grid: {size: 2, obstacles: [[0, 1], [1, 1]]}\n"
        "robots: [{start: [1, 0], destination: [0, 0]}]\n"
        "stations: [{position: [0, 0]}]\n"
        "episode: {mode: lifelong, horizon: 20}\n"
    )
    assert problems_of(write(tmp_path, text)) == [
        "FILE:5: episode.mode: a lifelong robot needs two task cells to go between (free, "
        "reachable, no station); this map has 1"
    ]


def test_numpy_bools_are_no_numbers_either() -> None:
    with pytest.raises(ValidationError, match="should be a number"):
        LearningConfig(alpha=np.True_)
    with pytest.raises(ValidationError, match="should be a number"):
        TrainingConfig(max_steps=np.True_)
    assert LearningConfig(alpha=np.float32(0.5)).alpha == 0.5  # numpy numbers are numbers
    assert TrainingConfig(max_steps=np.int64(7)).max_steps == 7


def test_exponents_without_a_dot_are_numbers(tmp_path: Path) -> None:
    # PyYAML (YAML 1.1) reads 1e-3 and 1.5e3 as text; a scenario file reads them as numbers.
    text = edited(
        ("    chargers: 1\n", "    chargers: 1\n    charge_model: {model: linear, rate: 2.5e1}\n")
    )
    text += "agent:\n  learning: {alpha: 1e-3, epsilon_scale: 1E1}\n  apf: {eta: .5e2}\n"
    (scenario,) = load_scenarios(write(tmp_path, text))
    assert scenario.stations[0].charge_model.rate == 25.0
    learning = scenario.agent.learning
    assert (learning.alpha, learning.epsilon_scale, scenario.agent.apf.eta) == (0.001, 10.0, 50.0)
    (quoted,) = load_scenarios(write(tmp_path, BASE.replace("name: t", "name: '1e3'")))
    assert quoted.name == "1e3"  # quoted, it stays text
