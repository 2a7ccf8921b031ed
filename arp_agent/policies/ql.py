"""Tabular Q-learning on the integer state (BL, DRD, DRC): the paper's 101^3-state baseline."""

from __future__ import annotations

import math

import numpy as np

from arp_agent.config import LearningConfig
from arp_agent.navigation import Percept
from arp_agent.policies.base import TableLearner

LEVELS = 101
"""Integer values 0..100 of each input: 101^3 = 1,030,301 states, as the paper counts."""

State = tuple[int, int, int]


def to_level(value: float) -> int:
    """Round half up to an integer level in 0..100."""
    level = math.floor(value + 0.5)
    return 0 if level < 0 else LEVELS - 1 if level >= LEVELS else level  # (min/max cost calls)


def discretise(percept: Percept) -> State:
    """The QL state: (round BL, round DRD, round DRC)."""
    return to_level(percept.bl), to_level(percept.drd), to_level(percept.drc)


class QTable:
    """The learned part of QL: Q(s, a) over the 101^3 states and T, shareable by several robots.

    ``steps`` (T) counts the decisions taken on this table since training began, by every robot
    that uses it, so a shared table's eps = c / (c + T) decays with the fleet's experience, as
    :class:`~arp_agent.policies.fql.FqlTable` does.
    """

    __slots__ = ("q", "steps")

    def __init__(self) -> None:
        # np.zeros maps the pages lazily: only the states visited cost memory in practice.
        self.q = np.zeros((LEVELS, LEVELS, LEVELS, 2))
        """Q(BL, DRD, DRC, a), all zero at the start of training."""
        self.steps = 0
        """T: decisions since training began, summed over the robots using the table."""


class TabularQLearning(TableLearner):
    """One-step Q-learning, same alpha, gamma, eps schedule and reward as FQL.

    One learner is one robot: its last (state, action) and its random generator are its own.
    Q and T live in a :class:`QTable`, the learner's own unless one is passed in to share.
    """

    name = "ql"
    learns = True
    stochastic = True
    needs_routes = False

    def __init__(
        self, learning: LearningConfig, rng: np.random.Generator, table: QTable | None = None
    ) -> None:
        self.learning = learning
        self.rng = rng
        self.table = table if table is not None else QTable()
        """Q and T; possibly shared with other robots' learners."""
        self._last: tuple[State, int] | None = None
        self._next: tuple[Percept | None, State] = (None, (0, 0, 0))
        """The percept ``learn`` last discretised and its state: usually the next ``act``'s."""

    @property
    def q(self) -> np.ndarray:
        """Q(BL, DRD, DRC, a): the table itself (writes go to every robot sharing it)."""
        return self.table.q

    @property
    def table_bytes(self) -> int:
        """Size of the table; robots sharing a table each report it: count it once."""
        return self.table.q.nbytes

    def begin_episode(self) -> None:
        self._last = None

    def act(self, percept: Percept) -> int:
        seen, state = self._next
        if percept is not seen:  # (percepts are immutable: the same one, the same state)
            state = discretise(percept)
        # Both draws every step keep the random stream independent of the branch taken.
        explore, pick = self._uniforms.take(2)
        table, scale = self.table, self._scale
        if explore < scale / (scale + table.steps):  # eps = c / (c + T)
            action = 1 if pick < 0.5 else 0
        else:
            q1, q2 = table.q[state].tolist()
            action = 1 if q2 > q1 else 0  # argmax, ties to a1
        self._last = (state, action)
        table.steps += 1
        return action

    def greedy_action(self, percept: Percept) -> int:
        """argmax Q at the percept's state, ties to a1 (no exploration, T unchanged)."""
        q1, q2 = self.table.q[discretise(percept)].tolist()
        return int(q2 > q1)

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        if self._last is None:
            raise RuntimeError("learn() called before act().")
        state, action = self._last
        q = self.table.q
        future = 0.0
        if not terminal:
            after = discretise(next_percept)
            self._next = (next_percept, after)
            future = max(q[after].tolist())
        target = reward + self._gamma * future
        index = (*state, action)
        # In Python floats: the same IEEE operations as numpy's scalars, without their cost.
        old = q.item(index)
        q[index] = old + self._alpha * (target - old)
