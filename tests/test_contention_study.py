"""The contention study's sweep file loads, every cell is a valid scenario, and the fleet is
what docs/contention.md says: every trip passes the station and needs one charge there."""

from __future__ import annotations

from pathlib import Path

import networkx as nx

from fleet.cli.commands import main
from fleet.experiments.sweep_spec import load_sweep
from fleet.scenario.loader import load_scenarios
from stations.disciplines import DISCIPLINES

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
STUDY = SCENARIOS / "contention.yaml"
FLEET = SCENARIOS / "contention_fleet.yaml"


def test_every_cell_of_the_study_is_a_valid_scenario() -> None:
    sweep = load_sweep(STUDY)  # builds and checks the scenario of every run
    assert sweep.axes["robots.count"] == (1, 2, 4, 8, 16)
    assert sweep.axes["stations[0].chargers"] == (1, 2, 4)
    assert set(sweep.axes["stations[0].discipline"]) == set(DISCIPLINES)
    assert set(sweep.axes["policy"]) == {"fql", "fis", "threshold", "reserve"}
    assert len(sweep.axes["seed"]) >= 3
    assert len(sweep.runs) == 5 * 3 * 3 * 4 * len(sweep.axes["seed"])
    for run in sweep.runs:
        station = run.scenario.stations[0]
        assert len(run.scenario.robots) == run.cell["robots.count"]
        assert station.chargers == run.cell["stations[0].chargers"]
        assert station.discipline == run.cell["stations[0].discipline"]
    assert len({run.seed for run in sweep.runs}) == len(sweep.runs) // 4  # policies paired


def test_the_fleet_file_validates_on_the_command_line() -> None:
    assert main(["validate", str(FLEET)]) == 0


def test_every_trip_passes_the_station_and_needs_one_charge() -> None:
    (scenario,) = load_scenarios(FLEET)
    station = scenario.stations[0].position
    graph = scenario.free_graph()
    without_station = graph.copy()
    without_station.remove_node(station)
    levels = set()
    for i, robot in enumerate(scenario.robots):
        drain = scenario.agent_for(i).battery.drain_per_step
        to_station = nx.shortest_path_length(graph, robot.start, station)
        onwards = nx.shortest_path_length(graph, station, robot.destination)
        assert not nx.has_path(without_station, robot.start, robot.destination)
        assert (to_station + onwards) * drain > 100  # one battery is not enough...
        assert to_station * drain < 100 and onwards * drain < 100  # ...one charge is
        levels.add(100 - to_station * drain)
    assert len(levels) == 4  # four battery grades arrive with four levels
    assert len({robot.start for robot in scenario.robots}) == 16


def test_fleet_validate_checks_every_shipped_file_sweeps_included(capsys) -> None:
    """The README's ``fleet validate scenarios/*.yaml``: sweep files are checked as sweeps."""
    root = FLEET.parent
    files = sorted(root.glob("*.yaml")) + sorted((root / "sweeps").glob("*.yaml"))
    assert main(["validate", *map(str, files)]) == 0
    out = capsys.readouterr().out
    assert f"{root / 'contention.yaml'}: a sweep of 540 runs OK" in out


def test_fleet_validate_reports_a_broken_sweep_in_one_line(tmp_path, capsys) -> None:
    broken = tmp_path / "broken.yaml"
    grid = "grid:\n  robots.count: [1, 2]\n  stations[0].charger: [1]\n  policy: [fis]\n"
    broken.write_text(f"base: {FLEET}\n{grid}")
    assert main(["validate", str(broken)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"{broken}:4: ")
    assert "stations[0].charger: unknown field" in err[0]


def test_fleet_validate_reads_a_grid_that_is_no_list_as_a_sweep(tmp_path, capsys) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text(f"base: {FLEET}\ngrid:\n  policy: threshold\n")
    assert main(["validate", str(broken)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{broken}:3: grid.policy: Input should be a valid list, got 'threshold'"]
