"""FQL's fast path against eq 4-9 written plainly, bit for bit.

The learner reuses the firing rules ``learn`` found for the next percept when ``act`` gets that
same percept, and draws into a reused array: neither may change an action, a q value, a trace,
the fuzzy Q kept for the update or what the generator has consumed.
"""

import numpy as np
import pytest
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import Percept

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.policies.fql import FuzzyQLearning


class Reference:
    """Eq 4-9 as first written: a fresh rule lookup and ``rng.random(2 n)`` at every act."""

    def __init__(self, learning: LearningConfig, rng: np.random.Generator) -> None:
        self.rules = FuzzyRuleBase(FuzzyConfig())
        self.learning, self.rng = learning, rng
        self.q = [0.0] * 54
        self.steps = 0
        self.traces: dict[int, float] = {}
        self.last_q = 0.0

    def act(self, percept: Percept) -> int:
        firing = self.rules.firing(percept.bl, percept.drd, percept.drc)
        n = len(firing.rules)
        draws = self.rng.random(2 * n).tolist()
        c = self.learning.epsilon_scale
        epsilon = c / (c + self.steps)
        chosen, fuzzy_q, vote_a1, vote_a2 = [], 0.0, 0.0, 0.0
        for k, (rule, weight) in enumerate(zip(firing.rules, firing.weights, strict=True)):
            q1, q2 = self.q[2 * rule], self.q[2 * rule + 1]
            pick_a2 = draws[n + k] < 0.5 if draws[k] < epsilon else q2 > q1
            fuzzy_q += weight * (q2 if pick_a2 else q1)
            if pick_a2:
                vote_a2 += weight
            else:
                vote_a1 += weight
            chosen.append(2 * rule + pick_a2)
        self.last_q = fuzzy_q
        for key in self.traces:
            self.traces[key] *= self.learning.gamma * self.learning.lam
        for key, weight in zip(chosen, firing.weights, strict=True):
            self.traces[key] = self.traces.get(key, 0.0) + weight
        self.steps += 1
        return 1 if vote_a2 > vote_a1 else 0

    def trace_array(self) -> np.ndarray:
        flat = np.zeros(54)
        for key, value in self.traces.items():
            flat[key] = value
        return flat.reshape(27, 2)

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        value = 0.0
        if not terminal:
            p = next_percept
            firing = self.rules.firing(p.bl, p.drd, p.drc)
            for rule, weight in zip(firing.rules, firing.weights, strict=True):
                value += weight * max(self.q[2 * rule], self.q[2 * rule + 1])
        step = self.learning.alpha * (reward + self.learning.gamma * value - self.last_q)
        for key, trace in self.traces.items():
            self.q[key] += step * trace


def stream(length: int, seed: int) -> list[tuple[float, float, float]]:
    """Inputs on a coarse grid, so that they repeat (cached rules) as a robot's do."""
    rng = np.random.default_rng(seed)
    return [tuple(x) for x in (rng.integers(0, 41, size=(length, 3)) * 2.5).tolist()]


@pytest.mark.parametrize("copies", [False, True], ids=["same percept", "equal copies"])
@pytest.mark.parametrize("scale", [10.0, 1e12], ids=["eps decaying", "always exploring"])
def test_fast_path_is_bit_identical(copies: bool, scale: float):
    learning = LearningConfig(epsilon_scale=scale)
    fql = FuzzyQLearning(FuzzyConfig(), learning, np.random.default_rng(3))
    ref = Reference(learning, np.random.default_rng(3))
    inputs = stream(1_500, seed=4)
    percepts = [Percept(*x, at_station=False, drain_per_step=1.0) for x in inputs]
    events = np.random.default_rng(5)
    for t in range(len(percepts) - 1):
        # With copies, act never sees the object learn saw: the plain lookup path.
        seen = Percept(*percepts[t]) if copies else percepts[t]
        assert fql.act(seen) == ref.act(seen)
        reward, terminal = float(events.uniform(-1, 1)), bool(events.random() < 0.02)
        fql.learn(reward, percepts[t + 1], terminal)
        ref.learn(reward, percepts[t + 1], terminal)
        assert np.array(fql.table.q).tobytes() == np.array(ref.q).tobytes()
        assert fql.table.steps == ref.steps
        assert fql.last_q == ref.last_q
        np.testing.assert_array_equal(fql.traces, ref.trace_array())
        assert fql.rng.bit_generator.state == ref.rng.bit_generator.state
        if terminal:
            fql.begin_episode()
            ref.traces.clear()
