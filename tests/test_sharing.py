"""Parameter sharing: several robots' learners on one table, each with its own memory.

The numbers below reuse the hand-computed step of ``test_learners.py`` (the same percepts X and
X_NEXT, the same rule strengths) and carry it on to a second robot on the same table.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import fleet_scenario

from arp_agent.config import AgentConfig, FuzzyConfig, LearningConfig
from arp_agent.policies.base import Percept
from arp_agent.policies.factory import make_policies, make_policy, new_table
from arp_agent.policies.fql import FqlTable, FuzzyQLearning
from arp_agent.policies.ql import QTable, TabularQLearning
from arp_agent.runner import robot_generators
from fleet.env import load_scenario
from fleet.experiments.fleet_runs import Training

GREEDY = 10**15
"""T that makes eps = 1e-14: the greedy choice, so the hand-computed numbers are exact."""


def percept(bl: float, drd: float, drc: float) -> Percept:
    return Percept(bl, drd, drc, at_station=False, drain_per_step=1.8245)


# Rules 0-based (9 b + 3 d + c): LB-C-F = 11, LB-N-F = 14, FB-C-F = 20, FB-N-F = 23.
X = percept(74.457, 25.0, 100.0)  # FB 0.97285, LB 0.02715; C 0.5, N 0.5; F 1
X_NEXT = percept(72.6325, 10.0, 100.0)  # FB 0.881625, LB 0.118375; C 1; F 1
STRONG, WEAK = 0.486425, 0.013575  # strengths at X of rules 20 and 23, and of 11 and 14
ALPHA_11_NEXT = 0.118375  # strength of rule 11 at X_NEXT


def fql(table: FqlTable | None = None, seed: int = 0) -> FuzzyQLearning:
    return FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(seed), table)


def ql(table: QTable | None = None, seed: int = 0) -> TabularQLearning:
    return TabularQLearning(LearningConfig(), np.random.default_rng(seed), table)


def greedy_pair() -> tuple[FuzzyQLearning, FuzzyQLearning]:
    """Robots A and B on one greedy table holding the q values of ``test_learners.py``."""
    table = FqlTable()
    a, b = fql(table, seed=1), fql(table, seed=2)
    a.table.steps = GREEDY
    q = np.zeros((27, 2))
    q[20] = (0.2, 0.5)
    q[23] = (0.4, 0.1)
    q[14] = (0.3, 0.0)
    a.q = q
    return a, b


def first_step_traces() -> np.ndarray:
    """Eq 7 from zero traces at X under the greedy table: each rule's strength at its choice."""
    expected = np.zeros((27, 2))
    expected[20, 1] = expected[23, 0] = STRONG
    expected[11, 0] = expected[14, 0] = WEAK
    return expected


# --- FQL -------------------------------------------------------------------------------------


def test_fql_robots_on_one_table_see_each_others_updates():
    a, b = greedy_pair()
    assert b.table.steps == GREEDY and b.q[20, 1] == 0.5  # A's writes went into the shared table
    a.act(X)
    a.learn(1.0, X_NEXT, terminal=False)
    assert b.q[20, 1] > 0.5
    np.testing.assert_array_equal(a.q, b.q)
    assert a.table is b.table


def test_fql_traces_and_last_q_stay_per_robot():
    a, b = greedy_pair()
    a.act(X)
    a_traces = a.traces
    b.act(X_NEXT)  # B's decision decays and grows B's traces only
    np.testing.assert_array_equal(a.traces, a_traces)
    np.testing.assert_allclose(a.traces, first_step_traces(), atol=1e-12)
    expected_b = np.zeros((27, 2))
    expected_b[20, 1] = 1 - ALPHA_11_NEXT  # rule 20 at X_NEXT, a2 greedy
    expected_b[11, 0] = ALPHA_11_NEXT  # q(11) = (0, 0): a tie, to a1
    np.testing.assert_allclose(b.traces, expected_b, atol=1e-12)
    assert a.last_q == pytest.approx(0.441855)  # eq 6 at X, untouched by B's act
    b.begin_episode()
    assert b.traces.sum() == 0 and a.traces.sum() > 0


def test_fql_shared_two_robot_sequence_by_hand():
    a, b = greedy_pair()
    # A at X: the step of test_learners.py; Q_A = 0.441855, dQ = 1 + 0.9 * 0.4408125 - Q_A
    # = 0.95487625, so q += s e with s = 0.01 dQ = 0.0095487625.
    assert a.act(X) == 0
    a.learn(1.0, X_NEXT, terminal=False)
    s = 0.0095487625
    q20, q23, q14, q11 = 0.5 + s * STRONG, 0.4 + s * STRONG, 0.3 + s * WEAK, s * WEAK
    assert (q20, q23, q14, q11) == pytest.approx(
        (0.5046447568, 0.4046447568, 0.3001296245, 0.0001296245)
    )
    np.testing.assert_allclose(b.q[[20, 23, 14, 11], [1, 0, 0, 0]], (q20, q23, q14, q11))
    # B at X on A's table, with fresh traces: the same local choices (rule 20 a2, the rest a1),
    # so the same vote (a1) and Q_B = 0.486425 (q20 + q23) + 0.013575 (q11 + q14).
    assert b.act(X) == 0
    q_b = STRONG * (q20 + q23) + WEAK * (q11 + q14)
    assert q_b == pytest.approx(0.4463771710)
    assert b.last_q == pytest.approx(q_b)
    np.testing.assert_allclose(b.traces, first_step_traces(), atol=1e-12)
    # B ends its task (terminal, r = 0): dQ = -Q_B through B's traces into the shared table.
    b.learn(0.0, X_NEXT, terminal=True)
    t = 0.01 * -q_b
    expected = (q20 + t * STRONG, q23 + t * STRONG, q14 + t * WEAK, q11 + t * WEAK)
    assert expected == pytest.approx((0.5024734666, 0.4024734666, 0.3000690287, 0.0000690287))
    np.testing.assert_allclose(a.q[[20, 23, 14, 11], [1, 0, 0, 0]], expected)
    assert a.q[20, 0] == 0.2  # no trace, no change
    assert a.table.steps == b.table.steps == GREEDY + 2


def test_fql_t_counts_every_robots_decisions():
    table = FqlTable()
    a, b = fql(table, seed=1), fql(table, seed=2)
    assert a.epsilon == b.epsilon == 1.0  # T = 0
    for _ in range(50):
        a.act(X)
    for _ in range(40):
        b.act(X_NEXT)
    assert table.steps == a.table.steps == b.table.steps == 90
    assert b.epsilon == pytest.approx(0.1)  # 10 / (10 + 90): B explores less for A's decisions
    b.begin_episode()
    assert b.table.steps == 90  # T counts since training began, across episodes
    b.table.steps = 5  # the setter writes the shared counter
    assert a.table.steps == 5


def test_fql_unshared_tables_are_independent():
    a, b = fql(seed=1), fql(seed=1)
    assert a.table is not b.table
    a.act(X)
    a.learn(1.0, X_NEXT, terminal=False)
    assert a.q.any() and not b.q.any()
    assert (a.table.steps, b.table.steps) == (1, 0)


def test_fql_given_a_fresh_table_is_the_single_robot_learner_bit_for_bit():
    own, given = fql(seed=7), fql(FqlTable(), seed=7)
    for k in range(200):
        x = X if k % 3 else X_NEXT
        assert own.act(x) == given.act(x)
        own.learn(0.5, X_NEXT, terminal=k % 50 == 49)
        given.learn(0.5, X_NEXT, terminal=k % 50 == 49)
    assert own.table.q.tobytes() == given.table.q.tobytes()  # the same floats, exactly
    assert own.table.steps == given.table.steps == 200


def test_fql_table_load_is_in_place_and_checked():
    table = FqlTable()
    a, b = fql(table), fql(table)
    q = b.q  # a copy, read-only
    a.q = np.ones((27, 2))
    assert not q.any() and b.q.all()
    with pytest.raises(ValueError, match="27 x 2"):
        table.load(np.zeros(54))


# --- QL --------------------------------------------------------------------------------------


def test_ql_shared_two_robot_sequence_by_hand():
    table = QTable()
    a, b = ql(table, seed=1), ql(table, seed=2)
    a.table.steps = GREEDY
    a.q[74, 25, 100] = (0.0, 0.2)  # X rounds to (74, 25, 100)
    a.q[73, 10, 100] = (0.5, 0.1)  # X_NEXT rounds to (73, 10, 100)
    assert a.act(X) == 1
    a.learn(1.0, X_NEXT, terminal=False)
    # A: Q += 0.01 (1 + 0.9 * 0.5 - 0.2) = 0.2 + 0.0125, seen by B.
    assert b.q[74, 25, 100, 1] == pytest.approx(0.2125)
    assert b.act(X) == 1
    b.learn(0.0, X_NEXT, terminal=False)
    # B: Q += 0.01 (0 + 0.9 * 0.5 - 0.2125) = 0.2125 + 0.002375
    assert a.q[74, 25, 100, 1] == pytest.approx(0.214875)
    assert a.table.steps == b.table.steps == GREEDY + 2


def test_ql_last_decision_stays_per_robot():
    table = QTable()
    a, b = ql(table, seed=1), ql(table, seed=2)
    a.table.steps = GREEDY
    a.q[73, 10, 100] = (0.0, 0.4)
    assert a.act(X) == 0  # Q(X) = (0, 0): a tie, to a1
    assert b.act(X_NEXT) == 1
    a.learn(1.0, X_NEXT, terminal=True)  # updates A's (X, a1), not B's (X_NEXT, a2)
    b.learn(1.0, X, terminal=True)
    assert a.q[74, 25, 100, 0] == pytest.approx(0.01)
    assert a.q[73, 10, 100, 1] == pytest.approx(0.4 + 0.01 * (1 - 0.4))
    b.begin_episode()
    with pytest.raises(RuntimeError, match="before act"):
        b.learn(1.0, X, terminal=True)
    a.learn(1.0, X_NEXT, terminal=True)  # A still remembers its decision


def test_ql_t_counts_both_and_unshared_tables_are_independent():
    table = QTable()
    a, b = ql(table), ql(table)
    a.act(X)
    b.act(X)
    b.act(X)
    assert table.steps == a.table.steps == b.table.steps == 3  # eps = 10 / (10 + 3) for both
    c, d = ql(), ql()
    c.table.steps = GREEDY
    c.act(X)
    c.learn(1.0, X_NEXT, terminal=True)
    assert c.q.any() and not d.q.any()
    assert d.table.steps == 0


# --- the factory -----------------------------------------------------------------------------


def rngs(n: int) -> list[np.random.Generator]:
    return [np.random.default_rng(k) for k in range(n)]


@pytest.mark.parametrize(("method", "kind"), [("fql", FqlTable), ("ql", QTable)])
def test_make_policies_shares_one_table_when_asked(method: str, kind: type) -> None:
    shared = make_policies(method, AgentConfig(), rngs(3), share=True)
    tables = {id(p.table) for p in shared}  # type: ignore[attr-defined]
    assert len(shared) == 3 and len(tables) == 1
    assert isinstance(shared[0].table, kind)  # type: ignore[attr-defined]
    assert len({id(p) for p in shared}) == 3
    assert len({id(p.rng) for p in shared}) == 3  # type: ignore[attr-defined]
    alone = make_policies(method, AgentConfig(), rngs(3), share=False)
    assert len({id(p.table) for p in alone}) == 3  # type: ignore[attr-defined]


@pytest.mark.parametrize("method", ["fis", "threshold", "reserve", "oracle", "random"])
def test_make_policies_without_a_table_ignores_share(method: str) -> None:
    for share in (True, False):
        policies = make_policies(method, AgentConfig(), rngs(2), share=share)
        assert len(policies) == 2 and policies[0] is not policies[1]
        assert all(p.table_bytes == 0 for p in policies)
    a, b = make_policies("random", AgentConfig(), rngs(2), share=True)
    assert a.rng is not b.rng  # type: ignore[attr-defined]


def test_make_policy_uses_the_shared_table_or_refuses_it():
    table = new_table("fql", LearningConfig(), np.random.default_rng(0))
    policy = make_policy("fql", AgentConfig(), np.random.default_rng(0), table)
    assert policy.table is table  # type: ignore[attr-defined]
    assert new_table("fis", LearningConfig(), np.random.default_rng(0)) is None
    assert isinstance(new_table("ql", LearningConfig(), np.random.default_rng(0)), QTable)
    with pytest.raises(ValueError, match="'ql' takes a shared QTable, got a FqlTable"):
        make_policy("ql", AgentConfig(), np.random.default_rng(0), table)
    with pytest.raises(ValueError, match="'fis' has no table"):
        make_policy("fis", AgentConfig(), np.random.default_rng(0), table)
    with pytest.raises(ValueError, match="unknown method 'sarsa'"):
        make_policy("sarsa", AgentConfig(), np.random.default_rng(0), table)


@pytest.mark.parametrize("share", [True, False])
def test_a_fleet_starts_its_ql_tables_from_ql_init_as_single_robots_of_its_seeds_would(share):
    """``ql_init`` > 0 in a fleet: robot k's table (or, shared, the one table, robot 0's) is
    the one a single QL robot drawing from robot k's generator starts from, and that
    generator goes on to the decisions from the same state (shared, the others drew none)."""
    mapping = fleet_scenario(3, seed=4)
    mapping["agent"]["learning"] = {"ql_init": 0.5}
    training = Training(load_scenario(mapping), "ql", 7, share=share)
    policies = list(training.policies.values())
    rngs = robot_generators(7, 3)
    alone = [TabularQLearning(LearningConfig(ql_init=0.5), rng) for rng in rngs]
    assert len({id(p.table) for p in policies}) == (1 if share else 3)
    for k, policy in enumerate(policies):
        own = alone[0 if share else k]
        assert np.array_equal(policy.q, own.q)
        drew = alone[k].rng if k == 0 or not share else robot_generators(7, 3)[k]
        assert policy.rng.bit_generator.state == drew.bit_generator.state
    assert 0.0 < policies[0].q.min() and policies[0].q.max() < 0.5
