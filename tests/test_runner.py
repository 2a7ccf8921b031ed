"""Training runs: bit-for-bit repeatable, the oracle a lower bound, long trips need the station."""

import os
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import pytest
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import Navigator

from arp_agent.config import AgentConfig, FuzzyConfig, TrainingConfig
from arp_agent.runner import METHODS, robot_generators, run_episode, run_method
from arp_agent.world import World
from fleet.scenario.loader import load_scenarios

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def paper():
    return load_scenarios(SCENARIOS / "paper.yaml")


@pytest.fixture(scope="module")
def long_trips():
    return load_scenarios(SCENARIOS / "long_trip.yaml")


@pytest.mark.parametrize("method", METHODS)
def test_a_seeded_run_repeats_bit_for_bit(paper, method):
    scenario = paper[1]
    first = run_method(scenario.to_world(), method, 7, scenario.agent, scenario.training)
    again = run_method(scenario.to_world(), method, 7, scenario.agent, scenario.training)
    # Every episode: trajectory, battery trace, actions, rewards, exactly equal (no tolerance).
    assert [asdict(e) for e in first.episodes] == [asdict(e) for e in again.episodes]


@pytest.mark.parametrize("method", ["fql", "ql", "random"])
def test_seeds_matter_for_stochastic_methods(paper, method):
    scenario = paper[0]
    runs = [run_method(scenario.to_world(), method, s, scenario.agent) for s in range(3)]
    assert len({tuple(r.episodes[0].actions) for r in runs}) > 1


DIGEST = """
import hashlib, sys
from dataclasses import asdict
from fleet.scenario.loader import load_scenarios
from arp_agent.runner import run_method
digest = hashlib.sha256()
for scenario in load_scenarios(sys.argv[1])[:3]:
    for method in ("fql", "ql", "fis"):
        run = run_method(scenario.to_world(), method, 11, scenario.agent, scenario.training)
        digest.update(repr([asdict(e) for e in run.episodes]).encode())
print(digest.hexdigest())
"""


def test_runs_do_not_depend_on_the_process_or_its_hash_seed():
    # Sets and dicts of cells iterate in hash order; a result must not.
    digests = {
        subprocess.run(
            [sys.executable, "-c", DIGEST, str(SCENARIOS / "paper.yaml")],
            env={**os.environ, "PYTHONHASHSEED": hash_seed},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for hash_seed in ("0", "1", "12345")
    }
    assert len(digests) == 1


def test_robot_generators_are_independent_and_the_first_is_the_single_robot():
    one = robot_generators(3, 1)[0].random(5)
    four = robot_generators(3, 4)
    assert (four[0].random(5) == one).all()
    assert not (four[1].random(5) == one).all()


def test_deterministic_baselines_run_one_episode_and_learners_stop_at_five(paper):
    scenario = paper[0]
    fis = run_method(scenario.to_world(), "fis", 0, scenario.agent, scenario.training)
    assert fis.epochs == 1 and not fis.learns and fis.table_bytes == 0
    fql = run_method(scenario.to_world(), "fql", 0, scenario.agent, scenario.training)
    wins = [e for e in fql.episodes if e.success]
    assert fql.converged and len(wins) == 5
    assert fql.episodes[-1].success  # training stops on the fifth success
    assert fql.reported is wins[-1]


class Spy:
    """A policy that always goes to D and records what the runner tells it."""

    name, learns, stochastic, needs_routes, table_bytes = "spy", True, True, False, 0

    def __init__(self):
        self.calls = []

    def begin_episode(self):
        self.calls.append("begin")

    def act(self, percept):
        self.calls.append(("act", percept.bl))
        return 0

    def learn(self, reward, next_percept, terminal):
        self.calls.append(("learn", reward, next_percept.bl, terminal))


def test_the_runner_learns_from_the_state_after_each_move_and_truncation_is_not_terminal():
    world = World.build(6, [], (0, 0), (5, 5), (5, 0))
    navigator = Navigator(world, AgentConfig())
    spy = Spy()
    record = run_episode(navigator, spy, FuzzyRuleBase(FuzzyConfig()), 3, 1)
    assert record.outcome == "truncated" and record.steps == 3
    assert spy.calls[0] == "begin"
    acts = [c for c in spy.calls if c[0] == "act"]
    learns = [c for c in spy.calls if c[0] == "learn"]
    assert [c[1] for c in acts] == pytest.approx([100.0, 98.1755, 96.351])
    assert [c[2] for c in learns] == pytest.approx([98.1755, 96.351, 94.5265])  # after the move
    assert [c[3] for c in learns] == [False, False, False]  # the cap bootstraps
    spy = Spy()
    done = run_episode(navigator, spy, FuzzyRuleBase(FuzzyConfig()), 20, 2)
    assert done.outcome == "success" and spy.calls[-1][3] is True  # reaching D is terminal
    assert spy.calls[-1][1] == 1.0  # eq 12 at D: DRD = 0 is C


def test_not_converged_at_the_episode_cap():
    # A start with no charge to spare: D is 8 moves away, the battery lasts 3.
    world = World.build(9, [], (0, 0), (8, 0), (0, 8))
    agent = AgentConfig.model_validate({"battery": {"drain_per_step": 30.0}})
    run = run_method(world, "fql", 0, agent, TrainingConfig(max_episodes=7))
    assert run.epochs == 7 and not run.converged
    assert all(e.outcome == "depleted" for e in run.episodes)


def test_episode_bookkeeping_is_consistent(paper):
    scenario = paper[4]
    run = run_method(scenario.to_world(), "random", 1, scenario.agent, scenario.training)
    for e in run.episodes:
        assert e.steps == e.a1 + e.a2 == len(e.actions)
        assert len(e.trajectory) == len(e.battery) == e.steps + 1
        assert e.final_bl == e.battery[-1]
        assert all(0.0 <= b <= 100.0 for b in e.battery)


def test_the_oracle_is_a_lower_bound_on_steps(paper):
    for scenario in paper:
        world = scenario.to_world()
        oracle = run_method(world, "oracle", 0, scenario.agent, scenario.training).reported
        assert oracle.success
        for method in ("fis", "fql", "ql", "threshold"):
            run = run_method(world, method, 0, scenario.agent, scenario.training)
            if run.reported.success:
                assert run.reported.steps >= oracle.steps, (scenario.name, method)


def test_the_paper_maps_never_need_a_charge(paper):
    for scenario in paper:
        oracle = run_method(scenario.to_world(), "oracle", 0, scenario.agent).reported
        assert oracle.success and oracle.charges == 0


def test_long_trips_cannot_be_done_on_one_battery(long_trips):
    for scenario in long_trips:
        oracle = run_method(scenario.to_world(), "oracle", 0, scenario.agent, scenario.training)
        assert oracle.reported.success and oracle.reported.charges >= 1


@pytest.mark.slow
def test_fql_learns_to_recharge_on_long_trips(long_trips):
    # Measured over 20 seeds: FQL converges on 10 (20x20) and 5 (16x16); on seeds 0-7 of the
    # 20x20 map, on 4 (0, 1, 3, 4). A success there is impossible without the station.
    scenario = long_trips[0]
    runs = [
        run_method(scenario.to_world(), "fql", seed, scenario.agent, scenario.training)
        for seed in range(8)
    ]
    converged = [r for r in runs if r.converged]
    assert len(converged) >= 3
    for run in converged:
        wins = [e for e in run.episodes if e.success]
        assert len(wins) == 5
        assert all(e.charges >= 1 and scenario.to_world().station in e.trajectory for e in wins)
