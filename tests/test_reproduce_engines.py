"""``fleet reproduce`` runs one-robot scenarios on the single robot's own loop, and every other
scenario through the fleet env; ``--via-fleet`` runs them all through the env, with the same
results."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import pytest

import arp_agent.runner
import fleet.experiments.fleet_runs
from arp_agent.config import ApfConfig
from arp_agent.runner import METHODS
from fleet.experiments import reproduce as rep
from fleet.reports.tables import run_time
from fleet.scenario.loader import load_scenarios
from fleet.scenario.model import Scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def changed(scenario: Scenario, **update: object) -> Scenario:
    """``scenario`` with fields replaced, validated again."""
    return Scenario.model_validate({**scenario.model_dump(), **update})


def test_the_paper_scenarios_run_as_the_single_robot(paper: list[Scenario]) -> None:
    assert all(s.runs_as_single_robot() for s in paper)


def test_what_the_single_robot_cannot_run_goes_through_the_fleet(paper: list[Scenario]) -> None:
    base = paper[0]
    station = base.model_dump()["stations"][0]
    slow = {**station, "charge_model": {"model": "linear", "rate": 10.0}}
    robot = base.model_dump()["robots"][0]
    assert not changed(base, stations=[slow]).runs_as_single_robot()
    assert not changed(base, episode={"max_cycles": 7}).runs_as_single_robot()
    assert not changed(
        base, robots=[{**robot, "agent": {"apf": {"rho0": 1.0}}}]
    ).runs_as_single_robot()
    two = [robot, {**robot, "start": robot["destination"], "destination": robot["start"]}]
    assert not changed(base, robots=two).runs_as_single_robot()
    for name in ("fleet_one_charger.yaml",):
        assert not any(s.runs_as_single_robot() for s in load_scenarios(SCENARIOS / name))


def test_a_slow_charger_is_run_by_the_fleet_env(
    paper: list[Scenario], monkeypatch: pytest.MonkeyPatch
) -> None:
    station = paper[0].model_dump()["stations"][0]
    slow = changed(paper[0], stations=[{**station, "charge_model": {"model": "linear", "rate": 5}}])
    calls: list[str] = []
    loops: list[str] = []
    real = fleet.experiments.fleet_runs.train
    real_loop = arp_agent.runner.run_method

    def spy(scenario: Scenario, method: str, seed: int, **kwargs: object):
        calls.append(scenario.name)
        return real(scenario, method, seed, **kwargs)

    def loop_spy(world, method: str, seed: int, *args: object, **kwargs: object):
        loops.append(method)
        return real_loop(world, method, seed, *args, **kwargs)

    monkeypatch.setattr(fleet.experiments.fleet_runs, "train", spy)
    monkeypatch.setattr(arp_agent.runner, "run_method", loop_spy)
    assert asdict(rep.run_robot(slow, "fis", 0)) == asdict(rep.run_robot_in_fleet(slow, "fis", 0))
    assert (calls, loops) == ([slow.name, slow.name], [])
    rep.run_robot(paper[0], "fis", 0)
    # The instant charger: the single robot's loop, not the env.
    assert (calls, loops) == ([slow.name, slow.name], ["fis"])


@pytest.mark.slow  # the paper twice over, two seeds: about 20 s
def test_both_ways_give_the_same_results(paper: list[Scenario], tmp_path: Path) -> None:
    # All 15 maps and every method: the single robot's loop against the fleet env, each run
    # with planners of its own.
    report = rep.reproduce_scenarios(paper, tmp_path / "a", seeds=2, figures=False)
    other = rep.reproduce_scenarios(paper, tmp_path / "b", seeds=2, figures=False, via_fleet=True)
    for name in ("results.csv", "headline.json"):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()
    assert [r.as_csv() for r in report.rows] == [r.as_csv() for r in other.rows]
    for ours, theirs in zip(report.scenarios, other.scenarios, strict=True):
        for method in METHODS:
            assert [asdict(r) for r in ours.runs[method]] == [
                asdict(r) for r in theirs.runs[method]
            ]


def test_infinite_apf_settings_reproduce_both_ways(paper: list[Scenario], tmp_path: Path) -> None:
    agent = paper[0].agent.model_copy(update={"apf": ApfConfig(eta=math.inf)})
    chosen = [paper[0].model_copy(update={"agent": agent})]
    methods = ("fis", "threshold", "oracle")
    report = rep.reproduce_scenarios(chosen, tmp_path / "a", methods=methods, figures=False)
    other = rep.reproduce_scenarios(
        chosen, tmp_path / "b", methods=methods, figures=False, via_fleet=True
    )
    assert [r.as_csv() for r in report.rows] == [r.as_csv() for r in other.rows]


@pytest.mark.parametrize("via_fleet", [False, True])
def test_workers_give_the_results_of_one_process(
    paper: list[Scenario], tmp_path: Path, via_fleet: bool
) -> None:
    """Every run, record for record, in the file's order, on two worker processes."""
    chosen = paper[:3] if not via_fleet else paper[:1]
    methods = ("fql", "fis", "random")
    one = rep.reproduce_scenarios(
        chosen, tmp_path / "a", seeds=2, methods=methods, figures=False, via_fleet=via_fleet
    )
    two = rep.reproduce_scenarios(
        chosen,
        tmp_path / "b",
        seeds=2,
        methods=methods,
        figures=False,
        via_fleet=via_fleet,
        workers=2,
    )
    assert (two.workers, one.workers) == (2, 1)
    assert run_time(two).endswith(" on 2 workers") and " on " not in run_time(one)
    assert (tmp_path / "a" / "results.csv").read_text() == (
        tmp_path / "b" / "results.csv"
    ).read_text()
    for ours, theirs in zip(one.scenarios, two.scenarios, strict=True):
        assert (ours.name, ours.number, ours.world) == (theirs.name, theirs.number, theirs.world)
        for method in methods:
            assert [asdict(r) for r in ours.runs[method]] == [
                asdict(r) for r in theirs.runs[method]
            ]


def test_workers_must_be_at_least_one(paper: list[Scenario], tmp_path: Path) -> None:
    with pytest.raises(ValueError, match='"workers" must be >= 1'):
        rep.reproduce_scenarios(paper[:1], tmp_path, methods=("fis",), workers=0)


def test_a_fleet_scenario_is_refused_before_any_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On one process or on workers: before any run, so nothing runs for minutes first."""
    fleets = load_scenarios(SCENARIOS / "fleet_one_charger.yaml")

    def no_run(*args: object) -> None:
        raise AssertionError("a run was made")  # (raised in a worker, it comes back here)

    monkeypatch.setattr(rep, "run_robot", no_run)
    monkeypatch.setattr(rep, "run_robot_in_fleet", no_run)
    for workers in (1, 2):
        with pytest.raises(ValueError, match="4 robots and 1 stations"):
            rep.reproduce_scenarios(fleets, tmp_path, methods=("fql",), workers=workers)
    assert not (tmp_path / "results.csv").exists()
