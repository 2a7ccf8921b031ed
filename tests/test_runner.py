"""Training runs: bit-for-bit repeatable, the oracle a lower bound, long trips need the station;
and what a policy is told, step by step."""

import os
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import pytest
from conftest import paper_scenario

from arp_agent.config import AgentConfig, FuzzyConfig, TrainingConfig
from arp_agent.core.fuzzy import paper_reward
from arp_agent.core.world_arrays import rule_sets
from arp_agent.runner import METHODS, robot_generators, run_method
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World
from fleet.env import FleetEnv
from fleet.experiments.fleet_runs import policy_episode
from fleet.scenario.loader import load_scenarios

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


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
    assert len({tuple((e.steps, e.a1, e.total_reward) for e in r.episodes) for r in runs}) > 1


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
    runs = [
        subprocess.Popen(
            [sys.executable, "-c", DIGEST, str(SCENARIOS / "paper.yaml")],
            env={**os.environ, "PYTHONHASHSEED": hash_seed},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for hash_seed in ("0", "1", "12345")
    ]
    outputs = [run.communicate() for run in runs]
    assert [run.returncode for run in runs] == [0, 0, 0], [err for _, err in outputs]
    digests = {out for out, _ in outputs}
    assert len(digests) == 1 and len(digests.pop().strip()) == 64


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
    """A policy that always goes to D and records what the loop tells it."""

    name, learns, stochastic, needs_routes, table_bytes = "spy", True, True, False, 0

    def __init__(self):
        self.calls = []

    def begin_episode(self):
        self.calls.append("begin")

    def act(self, percept):
        self.calls.append(("act", percept))
        return 0

    def learn(self, reward, next_percept, terminal):
        self.calls.append(("learn", reward, next_percept, terminal))


def spy_episode(max_cycles: int | None) -> tuple:
    """One episode of a Spy as the one robot of a fleet on paper-01: its record and calls."""
    env = FleetEnv(paper_scenario("paper-01"), max_cycles=max_cycles)
    spy = Spy()
    record = policy_episode(env, {"robot_0": spy}, 1, 0)["robot_0"]
    assert spy.calls[0] == "begin" and spy.calls.count("begin") == 1
    acts, learns = spy.calls[1::2], spy.calls[2::2]
    assert [c[0] for c in acts] == ["act"] * record.steps
    assert [c[0] for c in learns] == ["learn"] * record.steps  # act, learn, act, learn...
    # Each learn's next percept is the one the next act is given.
    assert [c[2] for c in learns[:-1]] == [c[1] for c in acts[1:]]
    sets = rule_sets(FuzzyConfig())
    for _, reward, after, _ in learns:  # eq 12 on the state after the move (no bonus here)
        assert reward == paper_reward(after.bl, after.drd, after.drc, sets)
    return record, [c[1] for c in acts], learns


def test_a_policy_learns_from_the_state_after_each_move_and_truncation_is_not_terminal():
    record, acts, learns = spy_episode(3)
    assert record.outcome == "truncated" and record.steps == 3
    assert [p.bl for p in acts] == pytest.approx([100.0, 98.1755, 96.351])
    assert [c[2].bl for c in learns] == pytest.approx([98.1755, 96.351, 94.5265])  # after
    assert [c[3] for c in learns] == [False, False, False]  # the cap bootstraps
    record, acts, learns = spy_episode(None)
    assert record.outcome == "success" and learns[-1][3] is True  # reaching D is terminal
    assert [c[3] for c in learns[:-1]] == [False] * (record.steps - 1)
    assert learns[-1][1] == 1.0  # eq 12 at D: DRD = 0 is C
    # The fleet of one is the single robot: the same inputs, step by step.
    robot = SingleRobot(paper_scenario("paper-01").to_world(), AgentConfig())
    single = [robot.percept()]
    while not robot.step(0).terminated:
        single.append(robot.percept())
    assert acts == single


def test_not_converged_at_the_episode_cap():
    # A start with no charge to spare: D is 8 moves away, the battery lasts 3.
    world = World.build(9, [], (0, 0), (8, 0), (0, 8))
    agent = AgentConfig.model_validate({"battery": {"drain_per_step": 30.0}})
    run = run_method(world, "fql", 0, agent, TrainingConfig(max_episodes=7))
    assert run.epochs == 7 and not run.converged
    assert all(e.outcome == "depleted" for e in run.episodes)


def test_episodes_longer_than_the_first_log_and_a_huge_step_cap():
    """The log grows past its first 1,024 steps (D walled in: the robot is stuck or stands
    by until the cap); a cap of 10**12 steps where every episode ends allocates nothing of
    its size."""
    walled = World(6, frozenset({(4, 5), (5, 4), (4, 4)}), (0, 0), (5, 5), (0, 0))
    training = TrainingConfig(max_steps=3000, max_episodes=1)
    run = run_method(walled, "random", 1, AgentConfig(), training)
    first = run.episodes[0]
    assert first.outcome == "truncated" and first.steps == 3000 and len(first.battery) == 3001
    assert not run.converged
    open_map = World(6, frozenset(), (0, 0), (5, 5), (0, 0))
    training = TrainingConfig(max_steps=10**12, max_episodes=3)
    run = run_method(open_map, "random", 1, AgentConfig(), training)
    assert run.epochs == 3 and all(e.outcome != "truncated" for e in run.episodes)


def test_episode_bookkeeping_is_consistent(paper):
    scenario = paper[4]
    run = run_method(scenario.to_world(), "random", 1, scenario.agent, scenario.training)
    assert run.epochs > 2
    for e in run.episodes:  # the newest and the last success keep their lists, no other
        listed = e is run.episodes[-1] or e is run.reported
        assert e.steps == e.a1 + e.a2 == (len(e.actions) if listed else e.steps)
        assert len(e.trajectory) == len(e.battery) == (e.steps + 1 if listed else 0)
        assert not listed or e.final_bl == e.battery[-1]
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
        assert all(e.charges >= 1 for e in wins)
        assert scenario.to_world().station in run.reported.trajectory  # (its lists kept)
