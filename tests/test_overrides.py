"""``--set KEY=VALUE`` overrides in the loader: applied to every scenario of a file, before
validation, and every problem they cause named by the override, without a line."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from conftest import BASE  # line numbers matter: see conftest

from arp_agent.config import AgentConfig, ApfConfig
from fleet.scenario.loader import ScenarioError, load_scenarios, parse_overrides
from fleet.scenario.model import Scenario, ScenarioSuite

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


SUITE = """\
x-shared: &shared
  grid: {size: 5, obstacles: [[2, 0], [2, 1]]}
  stations: [{position: [4, 0]}]
  agent: {apf: {xi: 1.0}}
scenarios:
  - <<: *shared
    name: first
    robots: [{start: [0, 0], destination: [4, 4]}]
  - <<: *shared
    name: second
    robots: [{start: [0, 4], destination: [4, 4]}]
"""


def write(tmp_path: Path, text: str = BASE) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def problems_of(path: Path, *overrides: str) -> list[str]:
    """The problems the loader reports for ``path`` with ``overrides``, the file cut to ``FILE``."""
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path, overrides)
    return [p.replace(str(path), "FILE", 1) for p in caught.value.problems]


# --- applied to every scenario ---------------------------------------------------------------


def test_an_override_changes_every_paper_scenario_and_nothing_else() -> None:
    plain = load_scenarios(SCENARIOS / "paper.yaml")
    changed = load_scenarios(SCENARIOS / "paper.yaml", ["agent.apf.rho0=1.0"])
    assert len(changed) == len(plain) == 15
    for old, new in zip(plain, changed, strict=True):
        assert new.agent.apf.rho0 == 1.0
        assert new.agent == old.agent.model_copy(
            update={"apf": old.agent.apf.model_copy(update={"rho0": 1.0})}
        )
        assert new.model_dump(exclude={"agent"}) == old.model_dump(exclude={"agent"})


def test_overrides_create_the_missing_blocks(tmp_path: Path) -> None:
    (scenario,) = load_scenarios(
        write(tmp_path), ["agent.apf.rho0=1.0", "training.max_episodes=200"]
    )
    assert scenario.agent == AgentConfig(apf=ApfConfig(rho0=1.0))
    assert scenario.training.max_episodes == 200
    assert scenario.training.max_steps == 100  # the rest of the new block keeps its defaults


def test_an_override_replaces_a_file_value_and_keeps_its_siblings() -> None:
    scenarios = load_scenarios(SCENARIOS / "long_trip.yaml", ["training.max_steps=150"])
    assert [s.training.max_steps for s in scenarios] == [150, 150]
    assert [s.agent.battery.drain_per_step for s in scenarios] == [3.0, 3.5]


@pytest.mark.parametrize(
    ("override", "read"),
    [
        ("agent.sensing=full", lambda s: s.agent.sensing == "full"),
        ("agent.policy.threshold=25", lambda s: s.agent.policy.threshold == 25.0),
        ("grid.obstacles=[[3, 3], [1, 2]]", lambda s: s.obstacle_cells() == {(3, 3), (1, 2)}),
        ("description=a note", lambda s: s.description == "a note"),
        (" training . successes = 3", lambda s: s.training.successes == 3),
        ("agent.learning.alpha=1e-3", lambda s: s.agent.learning.alpha == 0.001),
    ],
)
def test_values_are_read_as_yaml(
    tmp_path: Path, override: str, read: Callable[[Scenario], bool]
) -> None:
    (scenario,) = load_scenarios(write(tmp_path), [override])
    assert read(scenario)


def test_the_last_override_of_a_field_wins(tmp_path: Path) -> None:
    overrides = ["agent.apf={rho0: 3.0, xi: 1.0}", "agent.apf.rho0=4.0"]
    (scenario,) = load_scenarios(write(tmp_path), overrides)
    assert (scenario.agent.apf.rho0, scenario.agent.apf.xi) == (4.0, 1.0)


def test_an_override_does_not_leak_between_scenarios_sharing_an_anchor(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The merged anchor gives both scenarios the same ``agent`` dict: each gets its own."""
    seen: list[dict[str, Any]] = []
    validate = ScenarioSuite.model_validate

    def spy(data: dict[str, Any]) -> ScenarioSuite:
        seen.append(data)
        return validate(data)

    monkeypatch.setattr(ScenarioSuite, "model_validate", spy)
    first, second = load_scenarios(write(tmp_path, SUITE), ["agent.apf.rho0=1.5"])
    for scenario in (first, second):
        assert scenario.agent.apf == ApfConfig(xi=1.0, rho0=1.5)
    one, two = seen[0]["scenarios"]
    assert one["agent"] is not two["agent"] and one["robots"] is not two["robots"]
    assert one["agent"] == two["agent"] == {"apf": {"xi": 1.0, "rho0": 1.5}}
    assert seen[0]["x-shared"]["agent"] == {"apf": {"xi": 1.0}}  # the anchor is untouched


# --- problems --------------------------------------------------------------------------------


def test_a_bad_value_is_named_by_its_override(tmp_path: Path) -> None:
    assert problems_of(write(tmp_path), "agent.learning.gamma=2") == [
        "FILE: agent.learning.gamma: Input should be less than or equal to 1, got 2 "
        "(from --set agent.learning.gamma=2)"
    ]


def test_a_bad_value_alike_in_every_scenario_is_one_line(tmp_path: Path) -> None:
    assert problems_of(write(tmp_path, SUITE), "agent.apf.rho0=abc") == [
        "FILE: agent.apf.rho0: Input should be a valid number, unable to parse string as a "
        "number, got 'abc' (from --set agent.apf.rho0=abc, in all 2 scenarios)"
    ]


def test_a_problem_that_differs_between_scenarios_is_told_for_each(tmp_path: Path) -> None:
    text = SUITE.replace("    name: second\n", "    name: second\n    policy: fis\n")
    assert problems_of(write(tmp_path, text), "policy.x=1", "agent.apf.rho0=-1") == [
        "FILE: scenarios[1].policy: cannot set 'x' in a string (from --set policy.x=1)",
        "FILE: agent.apf.rho0: Input should be greater than 0, got -1 (from --set "
        "agent.apf.rho0=-1, in all 2 scenarios)",
        "FILE: scenarios[0].policy: Input should be 'fql', 'ql', 'fis', 'threshold', "
        "'reserve', 'oracle' or 'random' (from --set policy.x=1)",
    ]


@pytest.mark.parametrize(
    "command",
    [
        ["validate", str(SCENARIOS / "paper.yaml")],
        ["reproduce", str(SCENARIOS / "paper.yaml"), "--seeds", "1", "--no-figures"],
        ["run", str(SCENARIOS / "paper.yaml"), "--scenario", "paper-01"],
        ["train", str(SCENARIOS / "paper.yaml"), "--scenario", "paper-03"],
        ["eval", str(SCENARIOS / "paper.yaml"), "--scenario", "paper-15"],
    ],
)
def test_a_knob_out_of_its_set_on_the_paper_suite_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str]
) -> None:
    from fleet.cli.commands import main

    out = ["--out", str(tmp_path / "out")] if command[0] != "validate" else []
    assert main([*command, *out, "--set", "agent.learning.ql_ties=maybe"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == (
        f"{SCENARIOS / 'paper.yaml'}: agent.learning.ql_ties: Input should be 'a1' or "
        "'random', got 'maybe' (from --set agent.learning.ql_ties=maybe, in all 15 scenarios)"
    )
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("override", "expected"),
    [
        (
            "agent.apf.rh0=1",
            "agent.apf.rh0: unknown field (allowed: xi, eta, rho0, repulsion)",
        ),
        (
            "colour=red",
            "colour: unknown field (allowed: name, description, grid, robots, stations, agent, "
            "training, policy, station_choice, episode, tasks, dispatch, seeds, outputs)",
        ),
        (  # the misspelt block was made by the override: it is named, not its inner key
            "agent.apff.rho0=1",
            "agent.apff: unknown field (allowed: fuzzy, learning, apf, battery, reward, policy, "
            "sensing, planner, charger_ends)",
        ),
    ],
)
def test_an_unknown_field_is_named_by_its_override(
    tmp_path: Path, override: str, expected: str
) -> None:
    assert problems_of(write(tmp_path), override) == [f"FILE: {expected} (from --set {override})"]


def test_a_path_through_a_value_that_is_not_a_mapping(tmp_path: Path) -> None:
    assert problems_of(write(tmp_path), "grid.size.x=1", "robots.start=[1, 1]") == [
        "FILE: grid.size: cannot set 'x' in a number (from --set grid.size.x=1)",
        "FILE: robots: cannot set 'start' in a list (from --set robots.start=[1, 1])",
    ]


def test_the_file_problems_keep_their_lines(tmp_path: Path) -> None:
    text = BASE.replace("chargers: 1", "chargers: 0") + "agent: {learning: {gamma: 0.5}}\n"
    assert problems_of(write(tmp_path, text), "agent.learning.gamma=2", "agent.apf.xi=-1") == [
        "FILE:10: stations[0].chargers: Input should be greater than or equal to 1, got 0",
        "FILE: agent.learning.gamma: Input should be less than or equal to 1, got 2 "
        "(from --set agent.learning.gamma=2)",
        "FILE: agent.apf.xi: Input should be greater than or equal to 0, got -1 "
        "(from --set agent.apf.xi=-1)",
    ]


def test_an_override_can_mend_a_file_value(tmp_path: Path) -> None:
    path = write(tmp_path, BASE + "agent: {learning: {gamma: 2}}\n")
    (scenario,) = load_scenarios(path, ["agent.learning.gamma=0.5"])
    assert scenario.agent.learning.gamma == 0.5


def test_a_problem_names_the_override_that_wrote_the_field_last(tmp_path: Path) -> None:
    overrides = ("agent.apf.rho0=-1", "agent.apf={rho0: -2}")
    assert problems_of(write(tmp_path), *overrides) == [
        "FILE: agent.apf.rho0: Input should be greater than 0, got -2 "
        "(from --set agent.apf={rho0: -2})"
    ]


def test_malformed_overrides_are_reported_before_the_file_is_read(tmp_path: Path) -> None:
    overrides = ["agent.apf.rho0", "=1", "agent..rho0=1", "ok=1", "x=[1,", "robots[0].start=[1,1]"]
    assert problems_of(tmp_path / "not-read.yaml", *overrides) == [
        "--set agent.apf.rho0: expected KEY=VALUE",
        "--set =1: expected KEY=VALUE",
        "--set agent..rho0=1: expected KEY=VALUE",
        "--set x=[1,: VALUE is not valid YAML: expected the node content, but found '<stream end>'",
        "--set robots[0].start=[1,1]: KEY names fields, not list items (robots[0]): set the whole "
        "list (robots=[...]) or edit the file",
    ]


def test_parse_overrides() -> None:
    (override,) = parse_overrides(["agent.apf.rho0=[1, 2]"])
    assert override.path == ("agent", "apf", "rho0")
    assert override.value == [1, 2]
    assert override.text == "agent.apf.rho0=[1, 2]"
    assert parse_overrides([]) == []
