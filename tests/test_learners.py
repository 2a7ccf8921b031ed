"""FQL's eq 4-9 and QL's update, checked against values computed by hand."""

import numpy as np
import pytest
from arp_agent.navigation import Percept

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.policies.base import aggregate
from arp_agent.policies.fis import FixedFuzzy
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import TabularQLearning, discretise, to_level


def percept(bl: float, drd: float, drc: float) -> Percept:
    return Percept(bl, drd, drc, at_station=False, drain_per_step=1.8245)


# Rules 0-based (9 b + 3 d + c): LB-C-F = 11, LB-N-F = 14, FB-C-F = 20, FB-N-F = 23.
X = percept(74.457, 25.0, 100.0)  # FB 0.97285, LB 0.02715; C 0.5, N 0.5; F 1
X_NEXT = percept(72.6325, 10.0, 100.0)  # FB 0.881625, LB 0.118375; C 1; F 1


def greedy_fql() -> FuzzyQLearning:
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))
    fql.steps = 10**15  # eps = 1e-14: the greedy choice, so the numbers below are exact
    q = np.zeros((27, 2))
    q[20] = (0.2, 0.5)
    q[23] = (0.4, 0.1)
    q[14] = (0.3, 0.0)
    fql.q = q
    return fql


def test_eps_schedule():
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))
    assert fql.epsilon == 1.0  # T = 0
    fql.steps = 90
    assert fql.epsilon == pytest.approx(0.1)  # 10 / (10 + 90)


def test_global_action_eq_5_as_a_strength_vote():
    strengths = np.array([0.3, 0.2, 0.5])
    assert aggregate(strengths, np.array([0, 0, 1])) == 0  # 0.5 vs 0.5: tie to a1
    assert aggregate(strengths, np.array([1, 0, 1])) == 1  # 0.8 vs 0.2
    assert aggregate(strengths, np.array([1, 0, 0])) == 0


def test_fql_act_eq_5_6_7():
    fql = greedy_fql()
    # Local greedy actions: rule 20 a2, rule 23 a1, rules 11 and 14 a1 (ties to a1).
    # Votes: a2 0.486425, a1 0.486425 + 2 * 0.013575 = 0.513575, so a1.
    assert fql.act(X) == 0
    # Eq 6: 0.486425 * 0.5 + 0.486425 * 0.4 + 0.013575 * 0 + 0.013575 * 0.3 = 0.441855
    assert fql._last_q == pytest.approx(0.441855)
    # Eq 7 from zero traces: alpha_i / sum alpha at each rule's local action.
    expected = np.zeros((27, 2))
    expected[20, 1] = expected[23, 0] = 0.486425
    expected[11, 0] = expected[14, 0] = 0.013575
    np.testing.assert_allclose(fql.traces, expected, atol=1e-12)


def test_fql_learn_eq_4_8_9():
    fql = greedy_fql()
    fql.act(X)
    q_before = fql.q.copy()
    fql.learn(1.0, X_NEXT, terminal=False)
    # Eq 4: V(x') = 0.881625 * max(0.2, 0.5) + 0.118375 * 0 = 0.4408125
    # Eq 9: dQ = 1 + 0.9 * 0.4408125 - 0.441855 = 0.95487625
    # Eq 8: q += 0.01 * dQ * e
    step = 0.01 * 0.95487625
    assert fql.q[20, 1] == pytest.approx(0.5 + step * 0.486425)
    assert fql.q[23, 0] == pytest.approx(0.4 + step * 0.486425)
    assert fql.q[14, 0] == pytest.approx(0.3 + step * 0.013575)
    assert fql.q[20, 0] == q_before[20, 0]  # no trace, no change


def test_fql_terminal_value_is_zero():
    fql = greedy_fql()
    fql.act(X)
    fql.learn(1.0, X_NEXT, terminal=True)
    step = 0.01 * (1.0 - 0.441855)
    assert fql.q[20, 1] == pytest.approx(0.5 + step * 0.486425)


def test_fql_traces_decay_by_lambda_gamma():
    fql = greedy_fql()
    fql.act(X)
    fql.learn(0.0, X_NEXT, terminal=False)
    fql.act(X_NEXT)
    # Rule 23 fired at x but not at x': its trace only decays, by 0.9 * 0.9.
    assert fql.traces[23, 0] == pytest.approx(0.81 * 0.486425)
    # The update (dQ = 0.9 * 0.4408125 - 0.441855 < 0) pushed q(11, a1) below 0, so rule 11
    # now picks a2: its a1 trace decays and its a2 trace gets alpha_11(x') = 0.118375.
    assert fql.q[11, 0] < 0
    assert fql.traces[11, 0] == pytest.approx(0.81 * 0.013575)
    assert fql.traces[11, 1] == pytest.approx(0.118375)
    fql.begin_episode()
    assert not fql.traces.any()


def test_fql_table_is_27_by_2_and_guarded():
    fql = greedy_fql()
    assert fql.table_bytes == 27 * 2 * 8
    with pytest.raises(ValueError, match="read-only"):
        fql.q[0, 0] = 1.0  # a copy: writing to it would silently do nothing
    with pytest.raises(ValueError, match="27 x 2"):
        fql.q = np.zeros((26, 2))


def test_ql_state_and_update():
    assert to_level(74.5) == 75 and to_level(74.457) == 74 and to_level(-0.2) == 0
    assert discretise(X) == (74, 25, 100)
    ql = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    ql.steps = 10**15
    ql.q[74, 25, 100] = (0.0, 0.2)
    ql.q[73, 10, 100] = (0.5, 0.1)
    assert ql.act(X) == 1
    ql.learn(1.0, X_NEXT, terminal=False)  # X_NEXT rounds to (73, 10, 100)
    # Q += 0.01 (1 + 0.9 * 0.5 - 0.2) = 0.2 + 0.0125
    assert ql.q[74, 25, 100, 1] == pytest.approx(0.2125)
    assert ql.table_bytes == 101**3 * 2 * 8  # 16,484,816 bytes for 1,030,301 states


def test_fis_charges_only_when_the_table_says_so():
    fis = FixedFuzzy(FuzzyConfig())
    assert fis.act(percept(90.0, 60.0, 60.0)) == 0  # full battery: go
    assert fis.act(percept(5.0, 50.0, 10.0)) == 1  # VLB, D near, station very near: charge
    assert fis.act(percept(5.0, 5.0, 10.0)) == 0  # VLB but D very near: finish
    assert fis.act(percept(5.0, 90.0, 95.0)) == 0  # VLB, station far: no use turning back


def test_exploration_follows_the_generator_and_counts_steps():
    # At T = 0, eps = 1: every firing rule explores, its action is draws[n + k] < 0.5.
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(5))
    twin = np.random.default_rng(5)
    firing = fql.rules.firing(X.bl, X.drd, X.drc)  # 4 rules
    actions = []
    for _ in range(40):
        draws = twin.random(8)
        explore = draws[:4] < fql.epsilon
        picks = np.where(explore, draws[4:] < 0.5, False)  # q = 0: greedy would be a1
        weights = np.array(firing.weights)
        expected = int(weights[picks].sum() > weights[~picks].sum())
        actions.append(fql.act(X))
        assert actions[-1] == expected
    assert fql.steps == 40
    assert set(actions) == {0, 1}
    fql.begin_episode()
    assert fql.steps == 40  # T counts since training began, across episodes


def test_ql_terminal_and_ties():
    ql = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    ql.steps = 10**15
    assert ql.act(X) == 0  # all zero: ties go to a1
    ql.q[73, 10, 100] = (5.0, 5.0)
    ql.learn(1.0, X_NEXT, terminal=True)  # terminal: the next state's value is not used
    assert ql.q[74, 25, 100, 0] == pytest.approx(0.01)


def test_a_gap_in_the_fuzzy_sets_is_an_error():
    battery = {"VLB": (0, 0, 10, 20), "LB": (30, 40, 50, 60), "FB": (70, 80, 100, 100)}
    with pytest.raises(ValueError, match="no set covers 20"):  # refused when configured
        FuzzyConfig(battery=battery)
    # and, past validation (model_construct checks nothing), when no rule fires
    gappy = FuzzyConfig.model_construct(battery=battery, distance=FuzzyConfig().distance)
    fql = FuzzyQLearning(gappy, LearningConfig(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="gap"):
        fql.act(percept(25.0, 50.0, 50.0))
