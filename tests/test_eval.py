"""Greedy evaluation: learners act on their tables alone; every method gets the same episodes."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import fleet_scenario

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.core.navigation import A1, A2
from arp_agent.policies.base import Percept
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import TabularQLearning
from arp_agent.policies.rules import Greedy
from fleet.cli.commands import main
from fleet.env import load_scenario
from fleet.experiments.checkpoint import save_checkpoint
from fleet.experiments.evaluation import (
    episode_seeds,
    evaluate_actor,
    evaluate_method,
    evaluate_training,
    format_table,
)
from fleet.experiments.fleet_runs import Training
from fleet.experiments.train_command import curve_row

FLEET = fleet_scenario(3, seed=4, drain=6.0, max_steps=40) | {"name": "fleet"}


def _percept(bl: float, drd: float = 100.0, drc: float = 100.0) -> Percept:
    return Percept(bl=bl, drd=drd, drc=drc, at_station=False, drain_per_step=2.0)


def _fql() -> FuzzyQLearning:
    return FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))


def test_fql_greedy_votes_with_rule_strengths():
    """BL 20, DRD = DRC = 100 fires rule 8 (VLB F F) at 0.75 and rule 17 (LB F F) at 0.25."""
    learner = _fql()
    q = np.zeros((27, 2))
    q[8] = [0.0, 1.0]  # the stronger rule prefers a2
    q[17] = [1.0, 0.0]
    learner.q = q
    assert learner.greedy_action(_percept(20.0)) == A2
    q[8], q[17] = [1.0, 0.0], [0.0, 1.0]
    learner.q = q
    assert learner.greedy_action(_percept(20.0)) == A1
    # BL 25 fires both at 0.5: a tie goes to a1.
    q[8], q[17] = [0.0, 1.0], [1.0, 0.0]
    learner.q = q
    assert learner.greedy_action(_percept(25.0)) == A1
    # Equal q values in a rule: a1.
    assert _fql().greedy_action(_percept(100.0)) == A1


def test_greedy_never_explores_learns_or_draws():
    learner = _fql()
    learner.q = np.tile([0.0, 1.0], (27, 1))  # a2 everywhere
    learner.table.steps = 0  # eps = 1: act() would explore at every rule
    state = learner.rng.bit_generator.state
    greedy = Greedy(learner)
    assert all(greedy.act(_percept(bl)) == A2 for bl in np.linspace(0, 100, 21))
    greedy.learn(5.0, _percept(50.0), False)
    assert learner.table.steps == 0
    assert learner.rng.bit_generator.state == state
    np.testing.assert_array_equal(learner.q, np.tile([0.0, 1.0], (27, 1)))


@pytest.mark.parametrize("ties", ["a1", "random"])
def test_ql_greedy_breaks_ties_as_ql_ties_says_from_the_evaluation_generator(ties: str):
    """On an empty table every state ties: to a1, drawing nothing, or (``random``) a2 exactly
    when the evaluation generator's uniform is below 0.5; the learner's generator and T stay."""
    learner = TabularQLearning(LearningConfig(ql_ties=ties), np.random.default_rng(0))
    learner.q[50, 20, 80] = [0.0, 0.5]  # one state that does not tie
    state = learner.rng.bit_generator.state
    greedy = Greedy(learner, np.random.default_rng(3))
    percepts = [_percept(bl, 40.0, 60.0) for bl in range(40)] + [_percept(50.0, 20.0, 80.0)]
    actions = [greedy.act(p) for p in percepts]
    picks = np.random.default_rng(3).random(len(percepts))
    expected = [int(u < 0.5) if ties == "random" else A1 for u in picks[:-1]]
    assert actions == [*expected, A2]
    assert A1 in actions[:-1] and (A2 in actions[:-1]) == (ties == "random")
    assert learner.rng.bit_generator.state == state and learner.table.steps == 0
    if ties == "random":
        with pytest.raises(ValueError, match="breaks ties at random: give Greedy a generator"):
            Greedy(learner)


def test_ql_greedy_is_the_argmax_at_the_rounded_state():
    learner = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    learner.q[50, 20, 80] = [0.0, 0.5]
    assert learner.greedy_action(_percept(49.6, 20.4, 80.0)) == A2
    assert learner.greedy_action(_percept(49.4, 20.4, 80.0)) == A1


def test_episode_seeds_are_fixed_and_distinct():
    assert episode_seeds(3, 5) == episode_seeds(3, 5)
    assert len(set(episode_seeds(3, 50))) == 50
    assert episode_seeds(3, 5) != episode_seeds(4, 5)
    assert episode_seeds(3, 5)[:3] == episode_seeds(3, 3)


def test_an_actor_and_the_equivalent_policy_give_the_same_metrics():
    """Always a1 as an actor, and the threshold rule at 0 (which never charges)."""
    agent = {"battery": {"drain_per_step": 15.0}, "policy": {"threshold": 0.0, "charge_to": 0.0}}
    scenario = load_scenario(FLEET | {"agent": agent})
    by_actor = evaluate_actor(
        scenario, lambda obs, infos: dict.fromkeys(obs, A1), episodes=4, seed=2
    )
    by_policy = evaluate_method(scenario, "threshold", episodes=4, seed=2)
    assert by_actor.episodes == by_policy.episodes
    assert by_actor.mean["depleted"] > 0  # at 15 % a move, these trips need a charge


def test_the_same_method_twice_gives_the_same_rows_and_random_differs_by_episode():
    scenario = load_scenario(FLEET)
    assert evaluate_method(scenario, "random", episodes=6, seed=1).episodes == (
        evaluate_method(scenario, "random", episodes=6, seed=1).episodes
    )
    rows = evaluate_method(scenario, "random", episodes=6, seed=1).episodes
    assert len({tuple(r.values()) for r in rows}) > 1


def test_evaluating_a_training_leaves_it_unchanged():
    training = Training(load_scenario(FLEET), "fql", 0)
    for _ in range(5):
        training.run_episode()
    before = [(np.array(p.q), p.table.steps) for p in training.policies.values()]
    evaluation = evaluate_training(training, episodes=3, seed=0)
    assert len(evaluation.episodes) == 3
    assert evaluation.label == "fql (trained, 5 episodes)"
    for (q, steps), policy in zip(before, training.policies.values(), strict=True):
        np.testing.assert_array_equal(q, policy.q)
        assert steps == policy.table.steps


def test_the_table_shows_every_method():
    scenario = load_scenario(FLEET)
    rows = [evaluate_method(scenario, m, episodes=2, seed=0) for m in ("fis", "oracle")]
    table = format_table(rows).splitlines()
    assert table[0].startswith("| method | completion_rate | depleted |")
    assert [line.split("|")[1].strip() for line in table[2:]] == ["fis", "oracle"]


def test_fleet_eval_compares_a_checkpoint_with_the_baselines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    scenario = load_scenario(FLEET)
    training = Training(scenario, "fql", 0)
    curve = [curve_row(training, training.run_episode()) for _ in range(4)]
    save_checkpoint(training, tmp_path / "c.npz", curve)
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(FLEET, sort_keys=False))
    args = ["eval", str(file), "--checkpoint", str(tmp_path / "c.npz"), "--episodes", "3"]
    assert main([*args, "--baselines", "fis,random", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| fql (trained, 4 episodes) |" in out and "| fis |" in out and "| random |" in out
    with (tmp_path / "eval.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["method"] for r in rows] == ["fql (trained, 4 episodes)", "fis", "random"]
    assert all(0.0 <= float(r["completion_rate"]) <= 1.0 for r in rows)


def test_a_scenario_file_or_mapping_serves_as_a_scenario() -> None:
    from fleet.experiments.fleet_runs import train
    from fleet.scenario.loader import load_scenarios

    path = Path(__file__).resolve().parents[1] / "scenarios" / "fleet_one_charger.yaml"
    scenario = load_scenarios(path)[0]
    mapping = yaml.safe_load(path.read_text())
    by_object = evaluate_method(scenario, "threshold", episodes=2, seed=0).mean
    assert evaluate_method(path, "threshold", episodes=2, seed=0).mean == by_object
    assert evaluate_method(mapping, "threshold", episodes=2, seed=0).mean == by_object
    assert train(str(path), "fis", 0).robots == train(scenario, "fis", 0).robots
