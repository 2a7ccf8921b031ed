"""The readings of the paper's open points (``AgentConfig``'s knobs): each non-default one
changes a hand-checkable case the way it says, and a value out of its set is refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import BASE

from arp_agent.config import AgentConfig, ApfConfig, FuzzyConfig, LearningConfig
from arp_agent.core.fuzzy import paper_reward, weighted_reward
from arp_agent.core.world_arrays import repulsion, rule_sets
from arp_agent.policies.base import Percept
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import QTable, TabularQLearning
from arp_agent.runner import run_method
from arp_agent.world import World
from fleet.scenario.loader import ScenarioError, load_scenarios

X = Percept(74.457, 25.0, 100.0, at_station=False, drain_per_step=1.8245)
"""Rules 11 and 14 fire at 0.013575 of the strength, 20 and 23 at 0.486425 each."""


def fql(**learning: object) -> FuzzyQLearning:
    return FuzzyQLearning(FuzzyConfig(), LearningConfig(**learning), np.random.default_rng(0))


def test_eps_counts_decisions_episode_steps_or_episodes() -> None:
    by_episodes, by_steps, by_decisions = (
        fql(epsilon_clock=c) for c in ("episodes", "episode_steps", "decisions")
    )
    for learner in (by_episodes, by_steps, by_decisions):
        for _ in range(4):  # three episodes of 5 decisions finished, the 4th begun
            learner.begin_episode()
            for _ in range(5):
                learner.act(X)
    assert by_episodes.epsilon == 10 / 13  # T = 3 episodes finished (the 4th under way)
    assert by_steps.epsilon == 10 / 15  # T = 5 steps into this episode
    assert by_decisions.epsilon == 10 / 30  # T = 20 decisions since training began
    by_steps.begin_episode()
    assert by_steps.epsilon == 1.0


def test_ql_ties_go_to_a1_or_split_by_the_generator() -> None:
    chosen = {}
    for ties in ("a1", "random"):
        ql = TabularQLearning(LearningConfig(ql_ties=ties), np.random.default_rng(3))
        ql.table.steps = 10**15  # no exploration: every decision is the argmax, on all-zero Q
        chosen[ties] = [ql.act(X) for _ in range(400)]
    assert chosen["a1"] == [0] * 400
    assert 150 < sum(chosen["random"]) < 250  # a2 about half the time


def test_ql_starts_from_zeros_or_small_uniforms_drawn_first() -> None:
    assert not QTable.initial(LearningConfig(), np.random.default_rng(0)).q.any()
    table = QTable.initial(LearningConfig(ql_init=0.01), np.random.default_rng(5))
    expected = np.random.default_rng(5).random((101, 101, 101, 2)) * 0.01
    assert np.array_equal(table.q, expected) and table.q.max() < 0.01 and table.q.min() >= 0


def test_fql_explores_per_rule_or_with_one_draw_for_all() -> None:
    mixed = {}
    for explore in ("per_rule", "global"):
        learner = fql(fql_explore=explore)
        mixes = 0
        for _ in range(50):
            learner.begin_episode()
            learner.table.steps = 0  # eps = 1: every rule explores
            learner.act(X)
            raised = np.flatnonzero(learner.traces.reshape(-1)) % 2  # the action of each rule
            assert len(raised) == 4
            mixes += 0 < raised.sum() < 4
        mixed[explore] = mixes
    assert mixed["global"] == 0  # all four rules took the same action every time
    assert mixed["per_rule"] > 30  # (all four alike has odds 1/8)


def test_eq_5_as_a_vote_or_the_argmax_of_the_fuzzy_q() -> None:
    q = np.zeros((27, 2))
    q[20], q[23] = (0.0, 1.0), (0.1, 0.0)  # rules 11 and 14 tie, to a1
    actions = {}
    for reading in ("vote", "argmax"):
        learner = fql(fql_action=reading)
        learner.table.steps = 10**15
        learner.q = q
        actions[reading] = (learner.act(X), learner.greedy_action(X))
    assert actions["vote"] == (0, 0)  # a2 has rule 20's 0.486 against 0.514 for a1
    assert actions["argmax"] == (1, 1)  # Q(x, a2) = 0.486 > Q(x, a1) = 0.0486


def test_eq_2_as_khatib_or_as_printed() -> None:
    def push(apf: ApfConfig) -> dict[tuple[int, int], float]:
        return {(int(dx), int(dy)): p for dx, dy, p in repulsion(apf)}

    khatib, printed = push(ApfConfig()), push(ApfConfig(repulsion="printed"))
    assert khatib[(1, 0)] == printed[(1, 0)] == pytest.approx(61.5 * 0.5)  # (1/1 - 1/2) x 1
    assert khatib[(1, 1)] == pytest.approx(61.5 * (1 / math.sqrt(2) - 0.5))
    assert printed[(1, 1)] == pytest.approx(61.5 * (1 - math.sqrt(2) / 2))
    assert (2, 0) not in khatib and printed[(2, 0)] == -61.5 / 2  # d = rho0 pulls
    assert (2, 1) not in printed and len(khatib) == 8 and len(printed) == 12


def test_eq_12_by_the_strongest_sets_or_by_memberships() -> None:
    sets = rule_sets(FuzzyConfig())
    # DRD 25 is C and N at 0.5 (the tie to C), DRC 100 is F, BL 25 is VLB and LB at 0.5.
    assert paper_reward(25.0, 25.0, 100.0, sets) == 1.0
    assert weighted_reward(25.0, 25.0, 100.0, sets) == 0.5 + 0.0 - 1.0 * 0.5
    assert weighted_reward(100.0, 10.0, 10.0, sets) == pytest.approx(1.1)


ONE_MOVE = World.build(5, [], (0, 0), (0, 1), (4, 4))
"""D one move from the start: eq 12 is 0 before the move (far from both), +1 after it."""


def test_eq_12_on_the_state_after_the_move_or_before_it() -> None:
    rewards = {}
    for state in ("after", "before"):
        agent = AgentConfig.model_validate({"reward": {"state": state}})
        run = run_method(ONE_MOVE, "fis", 0, agent)
        assert run.episodes[0].outcome == "success" and run.episodes[0].steps == 1
        rewards[state] = run.episodes[0].total_reward
    assert rewards == {"after": 1.0, "before": 0.0}


BY_THE_STATION = World.build(5, [], (0, 0), (4, 4), (1, 1))
"""The threshold rule at 100 % goes for D first, to (1, 0), then (at 98 %) to the station;
full there, it leaves for D and turns back at once."""


@pytest.mark.parametrize(
    ("ends", "outcome", "converged"),
    [("no", "truncated", False), ("failure", "at_station", False), ("success", "success", True)],
)
def test_arriving_at_the_station_ends_the_episode_or_not(ends, outcome, converged) -> None:
    agent = AgentConfig.model_validate(
        {"charger_ends": ends, "policy": {"threshold": 100.0, "charge_to": 100.0}}
    )
    run = run_method(BY_THE_STATION, "threshold", 0, agent)
    (episode,) = run.episodes
    assert episode.outcome == outcome and run.converged == converged
    assert episode.actions[:2] == [0, 1] and episode.trajectory[2] == (1, 1)
    # ended where it charged, or charged and went on (to and fro until the cap)
    assert (episode.steps, episode.charges) == ((2, 1) if ends != "no" else (100, 50))


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("agent.learning.epsilon_clock=hours", "agent.learning.epsilon_clock"),
        ("agent.learning.ql_ties=a2", "agent.learning.ql_ties"),
        ("agent.learning.ql_init=2", "agent.learning.ql_init"),
        ("agent.learning.fql_explore=none", "agent.learning.fql_explore"),
        ("agent.learning.fql_action=mean", "agent.learning.fql_action"),
        ("agent.apf.repulsion=coulomb", "agent.apf.repulsion"),
        ("agent.reward.state=during", "agent.reward.state"),
        ("agent.reward.sets=fuzzy", "agent.reward.sets"),
        ("agent.charger_ends=maybe", "agent.charger_ends"),
    ],
)
def test_a_reading_out_of_its_set_is_one_line(tmp_path: Path, override: str, field: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(BASE, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path, [override])
    (problem,) = caught.value.problems
    assert f": {field}: " in problem and "\n" not in problem and f"--set {override}" in problem


def test_ending_at_the_station_is_refused_where_the_fleet_env_would_run(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(BASE + "training: {max_steps: 50}\n", encoding="utf-8")
    (one,) = load_scenarios(path, ["agent.charger_ends=failure"])  # the single robot's run
    assert one.runs_as_single_robot()
    with pytest.raises(ScenarioError) as caught:  # two robots: the fleet env
        load_scenarios(
            path,
            [
                "agent.charger_ends=failure",
                "robots=[{start: [0, 0], "
                "destination: [4, 4]}, {start: [0, 4], destination: [4, 4]}]",
            ],
        )
    (problem,) = caught.value.problems
    assert problem == (
        f"{path}: agent.charger_ends: 'failure' ends episodes at the station in the single "
        "robot's run only (one robot, one instant station, episodic, the same agent): this "
        "scenario runs in the fleet env, whose episodes never end there; set it to 'no' (from "
        "--set agent.charger_ends=failure)"
    )


def test_a_robot_of_a_fleet_ending_at_the_station_is_named(tmp_path: Path) -> None:
    """Only the second robot's own agent sets it: the problem names that robot's field."""
    path = tmp_path / "s.yaml"
    robots = "[{start: [0, 0], destination: [4, 4]}, {start: [0, 4], destination: [4, 4], "
    path.write_text(BASE, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path, [f"robots={robots}agent: {{charger_ends: success}}}}]"])
    (problem,) = caught.value.problems
    assert ": robots[1].agent.charger_ends: 'success' ends episodes at the station" in problem


def test_reproduce_via_the_fleet_refuses_ending_at_the_station(tmp_path: Path) -> None:
    from fleet.experiments.reproduce import reproduce

    paper = Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"
    with pytest.raises(ScenarioError) as caught:
        reproduce(paper, tmp_path, via_fleet=True, overrides=["agent.charger_ends=success"])
    (problem,) = caught.value.problems
    assert problem.startswith(f"{paper}: --via-fleet: agent.charger_ends is the single robot's")


def test_fleet_reproduce_via_the_fleet_refuses_it_in_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fleet import cli

    out = tmp_path / "out"
    argv = ["reproduce", "--via-fleet", "--set", "agent.charger_ends=failure", "--out", str(out)]
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.splitlines()) == 1
    assert "--via-fleet: agent.charger_ends is the single robot's rule" in captured.err
    assert not out.exists()
