"""FQL's eq 4-9 and QL's update, checked against values computed by hand, and against the
equations written out plainly over long streams of decisions, bit for bit."""

import math

import numpy as np
import pytest

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.core.decisions import ql_level, ql_state
from arp_agent.core.fuzzy import firing
from arp_agent.core.world_arrays import rule_sets
from arp_agent.policies.base import Percept
from arp_agent.policies.fis import FixedFuzzy
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import TabularQLearning


def percept(bl: float, drd: float, drc: float) -> Percept:
    return Percept(bl, drd, drc, at_station=False, drain_per_step=1.8245)


# Rules 0-based (9 b + 3 d + c): LB-C-F = 11, LB-N-F = 14, FB-C-F = 20, FB-N-F = 23.
X = percept(74.457, 25.0, 100.0)  # FB 0.97285, LB 0.02715; C 0.5, N 0.5; F 1
X_NEXT = percept(72.6325, 10.0, 100.0)  # FB 0.881625, LB 0.118375; C 1; F 1


def greedy_fql() -> FuzzyQLearning:
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))
    fql.table.steps = 10**15  # eps = 1e-14: the greedy choice, so the numbers below are exact
    q = np.zeros((27, 2))
    q[20] = (0.2, 0.5)
    q[23] = (0.4, 0.1)
    q[14] = (0.3, 0.0)
    fql.q = q
    return fql


def test_eps_schedule():
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))
    assert fql.epsilon == 1.0  # T = 0
    fql.table.steps = 90
    assert fql.epsilon == pytest.approx(0.1)  # 10 / (10 + 90)


def test_global_action_eq_5_as_a_strength_vote():
    # At X the strengths over their sum are 0.013575 (rules 11, 14), 0.486425 (20, 23).
    fql = greedy_fql()
    for for_a2, expected in [
        ((20, 11), 0),  # 0.5 vs 0.5: tie to a1
        ((20, 23), 1),  # 0.97285 vs 0.02715
        ((20,), 0),  # 0.486425 vs 0.513575
        ((11, 14, 20), 1),  # 0.513575 vs 0.486425
    ]:
        q = np.zeros((27, 2))
        q[list(for_a2), 1] = 1.0  # each rule's greedy local action: a2 where q says so
        fql.q = q
        assert fql.greedy_action(X) == expected, for_a2
        fis = FixedFuzzy(FuzzyConfig())
        outputs = np.zeros(27, np.int64)
        outputs[list(for_a2)] = 1
        fis.learner[0]["outputs"] = outputs  # the expert's table, rewritten
        assert fis.act(X) == expected, for_a2


def test_fql_act_eq_5_6_7():
    fql = greedy_fql()
    # Local greedy actions: rule 20 a2, rule 23 a1, rules 11 and 14 a1 (ties to a1).
    # Votes: a2 0.486425, a1 0.486425 + 2 * 0.013575 = 0.513575, so a1.
    assert fql.act(X) == 0
    # Eq 6: 0.486425 * 0.5 + 0.486425 * 0.4 + 0.013575 * 0 + 0.013575 * 0.3 = 0.441855
    assert fql.last_q == pytest.approx(0.441855)
    # Eq 7 from zero traces: alpha_i / sum alpha at each rule's local action.
    expected = np.zeros((27, 2))
    expected[20, 1] = expected[23, 0] = 0.486425
    expected[11, 0] = expected[14, 0] = 0.013575
    np.testing.assert_allclose(fql.traces, expected, atol=1e-12)
    assert fql.table.steps == 10**15 + 1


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
    assert ql_level(74.5) == 75 and ql_level(74.457) == 74 and ql_level(-0.2) == 0
    assert ql_level(100.4) == 100 and ql_level(0.5) == 1  # half up
    assert ql_state((X.bl, X.drd, X.drc)) == (74 * 101 + 25) * 101 + 100
    ql = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    ql.table.steps = 10**15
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
    rules, weights = firing(X.bl, X.drd, X.drc, rule_sets(FuzzyConfig()))
    assert len(rules) == 4
    actions = []
    for _ in range(40):
        draws = twin.random(8)
        explore = draws[:4] < fql.epsilon
        picks = np.where(explore, draws[4:] < 0.5, False)  # q = 0: greedy would be a1
        expected = int(weights[picks].sum() > weights[~picks].sum())
        actions.append(fql.act(X))
        assert actions[-1] == expected
    assert fql.table.steps == 40
    assert set(actions) == {0, 1}
    fql.begin_episode()
    assert fql.table.steps == 40  # T counts since training began, across episodes


def test_ql_terminal_and_ties():
    ql = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    ql.table.steps = 10**15
    assert ql.act(X) == 0  # all zero: ties go to a1
    ql.q[73, 10, 100] = (5.0, 5.0)
    ql.learn(1.0, X_NEXT, terminal=True)  # terminal: the next state's value is not used
    assert ql.q[74, 25, 100, 0] == pytest.approx(0.01)


def test_a_gap_in_the_fuzzy_sets_is_refused():
    battery = {"VLB": (0, 0, 10, 20), "LB": (30, 40, 50, 60), "FB": (70, 80, 100, 100)}
    with pytest.raises(ValueError, match="no set covers 20"):  # refused when configured
        FuzzyConfig(battery=battery)


# --- eq 4-9 and QL written plainly, against the learners over long streams ----------------


def plain_firing(bl: float, drd: float, drc: float, fuzzy: FuzzyConfig):
    """Fig. 2's trapezoids, Table 1's strengths (m_b m_d) m_c, each over numpy's sum of all
    27: the firing rules ascending and their weights alpha_i / sum alpha."""

    def mu(x: float, points) -> float:
        a, b, c, d = points
        if b <= x <= c:
            return 1.0
        if a < x < b:
            return (x - a) / (b - a)
        if c < x < d:
            return (d - x) / (d - c)
        return 0.0

    battery = [fuzzy.battery[name] for name in ("VLB", "LB", "FB")]
    distance = [fuzzy.distance[name] for name in ("C", "N", "F")]
    alpha = np.array(
        [(mu(bl, b) * mu(drd, d)) * mu(drc, c) for b in battery for d in distance for c in distance]
    )
    total = alpha.sum()
    rules = [i for i in range(27) if alpha[i] != 0.0]
    return rules, [float(alpha[i] / total) for i in rules]


class PlainFql:
    """Eq 4-9 as first written: a fresh rule lookup and ``rng.random(2 n)`` at every act."""

    def __init__(self, learning: LearningConfig, rng: np.random.Generator) -> None:
        self.fuzzy = FuzzyConfig()
        self.learning, self.rng = learning, rng
        self.q = [0.0] * 54
        self.steps = 0
        self.traces: dict[int, float] = {}
        self.last_q = 0.0

    def act(self, percept: Percept) -> int:
        rules, weights = plain_firing(percept.bl, percept.drd, percept.drc, self.fuzzy)
        n = len(rules)
        draws = self.rng.random(2 * n).tolist()
        c = self.learning.epsilon_scale
        epsilon = c / (c + self.steps)
        chosen, fuzzy_q, vote_a1, vote_a2 = [], 0.0, 0.0, 0.0
        for k, (rule, weight) in enumerate(zip(rules, weights, strict=True)):
            q1, q2 = self.q[2 * rule], self.q[2 * rule + 1]
            pick_a2 = draws[n + k] < 0.5 if draws[k] < epsilon else q2 > q1  # eq 5's local
            fuzzy_q += weight * (q2 if pick_a2 else q1)  # eq 6
            if pick_a2:
                vote_a2 += weight
            else:
                vote_a1 += weight
            chosen.append(2 * rule + pick_a2)
        self.last_q = fuzzy_q
        for key in self.traces:  # eq 7
            self.traces[key] *= self.learning.gamma * self.learning.lam
        for key, weight in zip(chosen, weights, strict=True):
            self.traces[key] = self.traces.get(key, 0.0) + weight
        self.steps += 1
        return 1 if vote_a2 > vote_a1 else 0

    def trace_array(self) -> np.ndarray:
        flat = np.zeros(54)
        for key, value in self.traces.items():
            flat[key] = value
        return flat.reshape(27, 2)

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        value = 0.0  # eq 4, 0 at a terminal state
        if not terminal:
            p = next_percept
            for rule, weight in zip(*plain_firing(p.bl, p.drd, p.drc, self.fuzzy), strict=True):
                value += weight * max(self.q[2 * rule], self.q[2 * rule + 1])
        step = self.learning.alpha * (reward + self.learning.gamma * value - self.last_q)  # eq 9
        for key, trace in self.traces.items():  # eq 8
            self.q[key] += step * trace


class PlainQl:
    """One-step Q-learning on the rounded inputs: two uniforms a decision (explore?, which)."""

    def __init__(self, learning: LearningConfig, rng: np.random.Generator) -> None:
        self.learning, self.rng = learning, rng
        self.q: dict[tuple, list[float]] = {}
        self.steps = 0
        self.last: tuple = ()

    @staticmethod
    def state(p: Percept) -> tuple[int, int, int]:
        return tuple(min(100, max(0, math.floor(x + 0.5))) for x in (p.bl, p.drd, p.drc))

    def act(self, percept: Percept) -> int:
        s = self.state(percept)
        explore, pick = self.rng.random(2).tolist()
        c = self.learning.epsilon_scale
        q1, q2 = self.q.get(s, [0.0, 0.0])
        action = int(pick < 0.5) if explore < c / (c + self.steps) else int(q2 > q1)
        self.last = (s, action)
        self.steps += 1
        return action

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        future = 0.0 if terminal else max(self.q.get(self.state(next_percept), [0.0, 0.0]))
        s, a = self.last
        row = self.q.setdefault(s, [0.0, 0.0])
        row[a] += self.learning.alpha * (reward + self.learning.gamma * future - row[a])


def stream(length: int, seed: int) -> list[Percept]:
    """Inputs on a coarse grid, so that they repeat as a robot's do."""
    rng = np.random.default_rng(seed)
    values = (rng.integers(0, 41, size=(length, 3)) * 2.5).tolist()
    return [Percept(*x, at_station=False, drain_per_step=1.0) for x in values]


@pytest.mark.parametrize("scale", [10.0, 1e12], ids=["eps decaying", "always exploring"])
def test_fql_is_eq_4_to_9_written_plainly(scale: float):
    learning = LearningConfig(epsilon_scale=scale)
    fql = FuzzyQLearning(FuzzyConfig(), learning, np.random.default_rng(3))
    ref = PlainFql(learning, np.random.default_rng(3))
    percepts = stream(1_500, seed=4)
    events = np.random.default_rng(5)
    for t in range(len(percepts) - 1):
        assert fql.act(percepts[t]) == ref.act(percepts[t])
        reward, terminal = float(events.uniform(-1, 1)), bool(events.random() < 0.02)
        fql.learn(reward, percepts[t + 1], terminal)
        ref.learn(reward, percepts[t + 1], terminal)
        assert fql.table.q.tobytes() == np.array(ref.q).tobytes()
        assert fql.table.steps == ref.steps
        assert fql.last_q == ref.last_q
        np.testing.assert_array_equal(fql.traces, ref.trace_array())
        if t % 50 == 0:  # (reading it syncs the generator, dropping the block drawn ahead)
            assert fql.rng.bit_generator.state == ref.rng.bit_generator.state
        if terminal:
            fql.begin_episode()
            ref.traces.clear()
    assert fql.rng.bit_generator.state == ref.rng.bit_generator.state
    assert fql.table.q.any()


@pytest.mark.parametrize("scale", [10.0, 1e12], ids=["eps decaying", "always exploring"])
def test_ql_is_one_step_q_learning_written_plainly(scale: float):
    learning = LearningConfig(epsilon_scale=scale, alpha=0.3)
    ql = TabularQLearning(learning, np.random.default_rng(3))
    ref = PlainQl(learning, np.random.default_rng(3))
    percepts = stream(1_500, seed=6)
    events = np.random.default_rng(7)
    for t in range(len(percepts) - 1):
        assert ql.act(percepts[t]) == ref.act(percepts[t])
        reward, terminal = float(events.uniform(-1, 1)), bool(events.random() < 0.02)
        ql.learn(reward, percepts[t + 1], terminal)
        ref.learn(reward, percepts[t + 1], terminal)
        s, a = ref.last
        assert ql.q[s][a] == ref.q[s][a]
        if terminal:
            ql.begin_episode()
    assert ql.table.steps == ref.steps == len(percepts) - 1
    assert ql.rng.bit_generator.state == ref.rng.bit_generator.state
    assert np.count_nonzero(ql.q) == sum(v != 0.0 for row in ref.q.values() for v in row)
    for s, row in ref.q.items():
        assert ql.q[s].tolist() == row


def test_decisions_on_tied_values_are_counted():
    # QL, all Q zero: every decision is in a tied state; once Q(s, a1) is learned, none is.
    ql = TabularQLearning(LearningConfig(), np.random.default_rng(0))
    ql.act(X)
    ql.act(X)
    assert ql.tied == 2.0
    ql.learn(1.0, X_NEXT, terminal=True)  # Q(X, a) = 0.01 for the action taken
    ql.act(X)
    assert ql.tied == 2.0  # 2 of 3 decisions tied
    # FQL, all q zero: all the rule weight (summing to 1) is on tied rules.
    fql = FuzzyQLearning(FuzzyConfig(), LearningConfig(), np.random.default_rng(0))
    fql.act(X)
    assert fql.tied == pytest.approx(1.0)
    # greedy_fql's table: of the rules firing at X only rule 11 (weight 0.013575) is tied.
    fql = greedy_fql()
    fql.act(X)
    fql.act(X)
    assert fql.tied == pytest.approx(2 * 0.013575)
