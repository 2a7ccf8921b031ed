"""Tabular Q-learning on the integer state (BL, DRD, DRC): the paper's 101^3-state baseline."""

from __future__ import annotations

import math

import numpy as np

from arp_agent.config import LearningConfig
from arp_agent.navigation import Percept

LEVELS = 101
"""Integer values 0..100 of each input: 101^3 = 1,030,301 states, as the paper counts."""

State = tuple[int, int, int]


def to_level(value: float) -> int:
    """Round half up to an integer level in 0..100."""
    return min(max(math.floor(value + 0.5), 0), LEVELS - 1)


def discretise(percept: Percept) -> State:
    """The QL state: (round BL, round DRD, round DRC)."""
    return to_level(percept.bl), to_level(percept.drd), to_level(percept.drc)


class TabularQLearning:
    """One-step Q-learning, same alpha, gamma, eps schedule and reward as FQL."""

    name = "ql"
    learns = True
    stochastic = True
    needs_routes = False

    def __init__(self, learning: LearningConfig, rng: np.random.Generator) -> None:
        self.learning = learning
        self.rng = rng
        # np.zeros maps the pages lazily: only the states visited cost memory in practice.
        self.q = np.zeros((LEVELS, LEVELS, LEVELS, 2))
        self.steps = 0
        self._last: tuple[State, int] | None = None

    @property
    def epsilon(self) -> float:
        """eps = c / (c + T), T the steps since training began."""
        c = self.learning.epsilon_scale
        return c / (c + self.steps)

    @property
    def table_bytes(self) -> int:
        return self.q.nbytes

    def begin_episode(self) -> None:
        self._last = None

    def act(self, percept: Percept) -> int:
        state = discretise(percept)
        # Both draws every step keep the random stream independent of the branch taken.
        explore, pick = self.rng.random(2).tolist()
        if explore < self.epsilon:
            action = int(pick < 0.5)
        else:
            q1, q2 = self.q[state].tolist()
            action = int(q2 > q1)  # argmax, ties to a1
        self._last = (state, action)
        self.steps += 1
        return action

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        if self._last is None:
            raise RuntimeError("learn() called before act().")
        state, action = self._last
        future = 0.0 if terminal else max(self.q[discretise(next_percept)].tolist())
        target = reward + self.learning.gamma * future
        index = (*state, action)
        self.q[index] += self.learning.alpha * (target - self.q[index])
