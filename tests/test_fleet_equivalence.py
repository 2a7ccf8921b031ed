"""n = 1 reproduces the single robot exactly (docs/design.md, the fleet).

A fleet of one robot with the paper's instant charger, trained through the PettingZoo API by
:func:`fleet.experiments.fleet_runs.train`, gives what :func:`arp_agent.runner.run_method` gives on
the same world: the same episodes, record for record and field by field (no tolerance), the same
convergence, the same learned table, and the same numbers drawn from the robot's generator.

The fleet's runner hands back its trained policies; the single robot's does not, so the tests
spy on the factory function it calls (``make_policy``) and keep what it built: the policy
itself, trained by the real loop.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import arp_agent.runner
import fleet.experiments.fleet_runs
from arp_agent.policies.base import Policy
from arp_agent.records import RunResult
from fleet.scenario.loader import load_scenarios
from fleet.scenario.model import Scenario

pytestmark = pytest.mark.slow  # the whole file trains every method ~100 times over

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PAPER_NAMES = [f"paper-{i:02d}" for i in range(1, 16)]
LONG_TRIP_NAMES = ["long-20x20", "long-16x16"]
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def by_name(paper: list[Scenario]) -> dict[str, Scenario]:
    return {s.name: s for s in paper}


@pytest.fixture(scope="module")
def long_trips() -> dict[str, Scenario]:
    return {s.name: s for s in load_scenarios(SCENARIOS / "long_trip.yaml")}


@pytest.fixture
def built(monkeypatch: pytest.MonkeyPatch) -> dict[str, list[Any]]:
    """What the single robot's policy factory returned, in call order (``single``): the fleet's
    runner hands its trained policies back itself."""
    made: dict[str, list[Any]] = {"single": []}

    def spy(kind: str, real: Any) -> Any:
        def keep(*args: Any, **kwargs: Any) -> Any:
            result = real(*args, **kwargs)
            made[kind].append(result)
            return result

        return keep

    monkeypatch.setattr(
        arp_agent.runner, "make_policy", spy("single", arp_agent.runner.make_policy)
    )
    return made


def run_both(
    scenario: Scenario, method: str, seed: int, built: dict[str, list[Any]]
) -> tuple[tuple[RunResult, Policy], tuple[RunResult, Policy]]:
    """(result, trained policy) of the fleet's robot_0 and of the single robot."""
    built["single"].clear()
    fleet_result = fleet.experiments.fleet_runs.train(scenario, method, seed)
    fleet_run, fleet_policy = fleet_result.robots["robot_0"], fleet_result.policies["robot_0"]
    single_run = arp_agent.runner.run_method(
        scenario.to_world(), method, seed, scenario.agent, scenario.training
    )
    [single_policy] = built["single"]
    return (fleet_run, fleet_policy), (single_run, single_policy)


def assert_same_run(scenario: Scenario, method: str, seed: int, built: dict) -> None:
    (fleet_run, fleet_policy), (single_run, single_policy) = run_both(scenario, method, seed, built)
    where = f"{scenario.name} {method} seed {seed}"
    assert fleet_run.epochs == single_run.epochs, where
    for ours, theirs in zip(fleet_run.episodes, single_run.episodes, strict=True):
        # epochs, steps, final BL, a1/a2, total reward, bumps, charges, trajectory, battery,
        # actions: every field exactly equal.
        assert asdict(ours) == asdict(theirs), f"{where}, episode {theirs.episode}"
    summary = ("method", "seed", "learns", "converged", "table_bytes", "successes_wanted", "tied")
    assert {k: getattr(fleet_run, k) for k in summary} == {
        k: getattr(single_run, k) for k in summary
    }, where
    if single_policy.learns:  # FQL, QL: the same table, after the same number of decisions
        np.testing.assert_array_equal(fleet_policy.q, single_policy.q, err_msg=where)
        assert fleet_policy.table.steps == single_policy.table.steps, where
    if hasattr(single_policy, "rng"):  # the same numbers drawn, no more, no fewer
        assert fleet_policy.rng.bit_generator.state == single_policy.rng.bit_generator.state, where


def test_the_paper_file_holds_the_15_scenarios(by_name: dict[str, Scenario]) -> None:
    assert list(by_name) == PAPER_NAMES


@pytest.mark.parametrize("method", arp_agent.runner.METHODS)
@pytest.mark.parametrize("name", PAPER_NAMES)
def test_one_robot_fleet_is_the_single_robot_on_the_paper_maps(
    by_name: dict[str, Scenario], name: str, method: str, built: dict
) -> None:
    for seed in SEEDS:
        assert_same_run(by_name[name], method, seed, built)


@pytest.mark.parametrize("method", ["fql", "fis"])
@pytest.mark.parametrize("name", LONG_TRIP_NAMES)
def test_one_robot_fleet_is_the_single_robot_on_long_trips(
    long_trips: dict[str, Scenario], name: str, method: str, built: dict
) -> None:
    assert list(long_trips) == LONG_TRIP_NAMES
    assert_same_run(long_trips[name], method, 0, built)


START_ON_STATION = Scenario.model_validate(
    {
        "name": "start-on-station",
        "grid": {"size": 6, "obstacles": [[2, 2], [3, 2]]},
        "robots": [{"start": [5, 5], "destination": [0, 0]}],
        "stations": [{"position": [5, 5]}],
    }
)


@pytest.mark.parametrize("method", ["fql", "random", "fis"])
def test_one_robot_fleet_is_the_single_robot_when_it_starts_on_the_station(
    method: str, built: dict
) -> None:
    """A start on the station's cell is no arrival: the robot stands by there on a2, as the
    single robot does, and charges only once it has moved in."""
    for seed in (0, 1):
        assert_same_run(START_ON_STATION, method, seed, built)
