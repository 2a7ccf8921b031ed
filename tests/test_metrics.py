"""Episode metrics on hand-made scenarios whose queue waits can be worked out on paper.

The corridor: one free row, three robots in a line behind a station with one charger, each
robot's destination the cell just past the station. Everyone passes through the station
cell, and the threshold policy at 100 keeps a robot there until it is full. With a drain
and a charge rate of 10 % per tick, robot k (start x = k, station x = 4) arrives in step
4 - k with 100 - 10 (4 - k) %, and FIFO serves them in arrival order: robot 2 arrives at
t = 1 and charges 1-3, robot 1 waits 2-3 and charges 3-6, robot 0 waits 3-6 and charges
6-10; each leaves the tick after it is full, onto its destination.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from conftest import corridor

from arp_agent.policies.factory import agent_for, make_policies
from arp_agent.runner import robot_generators
from fleet.env import FleetEnv
from fleet.experiments.fleet_runs import policy_episode, train
from fleet.experiments.metrics import (
    METRICS,
    EpisodeResult,
    episode_metrics,
    fleet_episode,
    summarise,
)
from fleet.experiments.run_command import format_summary, run_scenario
from fleet.scenario.model import Scenario
from stations.stats import StationSummary


def _run(mapping: dict[str, Any], method: str = "threshold", seed: int = 0) -> EpisodeResult:
    return fleet_episode(Scenario.model_validate(mapping), method, seed)


def test_fifo_queue_waits_by_hand() -> None:
    result = _run(corridor())
    assert result.waits == {"robot_0": 3.0, "robot_1": 1.0, "robot_2": 0.0}
    assert [r.steps for r in result.records.values()] == [11, 7, 4]
    assert result.ticks == 11
    m = summarise(result)
    assert m["completion_rate"] == 1.0
    assert m["depleted"] == 0.0
    assert m["wait_mean"] == pytest.approx(4 / 3)
    assert m["wait_p95"] == 3.0  # nearest rank of three values: the largest
    assert m["wait_max"] == 3.0
    assert m["utilisation"] == pytest.approx(9 / 11)  # charging 2 + 3 + 4 ticks of 11
    assert m["final_bl_mean"] == pytest.approx(90.0)  # full, then one move onto D
    assert m["steps_per_task"] == pytest.approx(22 / 3)
    assert m["makespan"] == 11.0
    assert m["throughput"] == pytest.approx(300 / 11)
    assert m["queued_at_end"] == 0.0
    assert list(m) == list(METRICS)


def test_two_chargers_take_the_queue_away() -> None:
    m = summarise(_run(corridor(chargers=2)))
    # Robot 1 charges at once beside robot 2; robot 0 waits for robot 2's charger (t 3-3).
    assert (m["wait_mean"], m["wait_max"]) == (0.0, 0.0)
    assert m["utilisation"] == pytest.approx((2 + 3 + 4) / (2 * m["makespan"]))


def test_truncated_episode_counts_open_sessions_up_to_its_end() -> None:
    """Cut after 5 ticks: robot 2 done, robot 1 still charging (3-5), robot 0 still queued."""
    result = _run(corridor(max_steps=5))
    assert result.waits == {"robot_0": 2.0, "robot_1": 1.0, "robot_2": 0.0}
    m = summarise(result)
    assert m["queued_at_end"] == 1.0  # robot 0: its wait of 2 is cut off at the cap
    # Cut at 8 instead: robot 0 is on the charger (6-10), nobody waits.
    assert summarise(_run(corridor(max_steps=8)))["queued_at_end"] == 0.0
    assert m["completion_rate"] == pytest.approx(1 / 3)
    assert m["utilisation"] == pytest.approx(4 / 5)  # robot 2 for 2 ticks, robot 1 for 2
    assert m["final_bl_mean"] == pytest.approx((60 + 90 + 90) / 3)  # robot 1 mid-charge at 90
    assert m["steps_per_task"] == 4.0  # only robot 2 finished
    assert m["makespan"] == 5.0
    assert m["throughput"] == pytest.approx(20.0)


def test_depleted_robot_and_no_completions() -> None:
    # Threshold 0 never charges: 100 -> 70 -> 40 -> 10 -> out on the fourth move.
    result = _run(corridor((0,), station=5, destination=5 - 1, drain=30.0, threshold=0.0))
    m = summarise(result)
    assert m["depleted"] == 1.0
    assert m["completion_rate"] == 0.0
    assert m["final_bl_mean"] == 0.0
    assert math.isnan(m["steps_per_task"])
    assert m["makespan"] == 4.0
    assert m["throughput"] == 0.0
    assert m["utilisation"] == 0.0


def test_utilisation_weights_stations_by_chargers() -> None:
    def station(busy: float, elapsed: float = 20.0) -> StationSummary:
        return StationSummary(1, 0.0, 0.0, 0.0, busy / elapsed, 0.0, busy, elapsed, 0.0)

    result = EpisodeResult(
        records=_run(corridor((2,))).records,
        waits={"robot_0": 0.0},
        stations=(station(10.0), station(0.0)),
        chargers=(1, 3),
        ticks=20,
    )
    assert summarise(result)["utilisation"] == pytest.approx(10 / (1 * 20 + 3 * 20))


@pytest.mark.parametrize("method", ["threshold", "fql"])
def test_fleet_episode_is_trains_last_episode(method: str) -> None:
    """The same episodes as :func:`fleet.experiments.fleet_runs.train`: a learner trains first."""
    scenario = Scenario.model_validate(corridor((1, 2), rate=None, threshold=30.0))
    result = fleet_episode(scenario, method, seed=3)
    run = train(scenario, method, seed=3)
    assert result.episodes == run.episodes
    for name, robot in run.robots.items():
        assert result.records[name] == robot.episodes[-1]


def test_episode_metrics_from_a_finished_env() -> None:
    """What ``fleet run`` would call: the runner's episode, then the metrics from the env."""
    scenario = Scenario.model_validate(corridor())
    agent = agent_for("threshold", scenario.agent)
    env = FleetEnv(scenario)
    policies = make_policies("threshold", agent, robot_generators(0, 3), share=False)
    records = policy_episode(env, dict(zip(env.possible_agents, policies, strict=True)), 1, 0)
    assert episode_metrics(env, records) == summarise(_run(corridor()))


def test_fleet_run_says_how_many_robots_were_still_queued() -> None:
    cut = run_scenario(Scenario.model_validate(corridor(max_steps=5)), "threshold", 0)
    assert "max 2.00 (1 still queued at the end), utilisation" in format_summary(cut, Path("o"))
    whole = run_scenario(Scenario.model_validate(corridor()), "threshold", 0)
    assert "still queued" not in format_summary(whole, Path("o"))
