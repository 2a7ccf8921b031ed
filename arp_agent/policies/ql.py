"""Tabular Q-learning on the integer state (BL, DRD, DRC): the paper's 101^3-state baseline.

The rules are :mod:`arp_agent.core.decisions`' (``ql_act``, ``ql_learn``): the same alpha,
gamma, eps schedule and reward as FQL.
"""

from __future__ import annotations

import numpy as np

from arp_agent.config import LearningConfig
from arp_agent.core import decisions
from arp_agent.core.decisions import QL, QL_LEVELS
from arp_agent.policies.base import Drawing, LearnedTable, Percept

LEVELS = QL_LEVELS
"""Integer values 0..100 of each input: 101^3 = 1,030,301 states, as the paper counts."""


class QTable(LearnedTable):
    """The learned part of QL: Q(BL, DRD, DRC, a) over the 101^3 states and T, shareable by
    several robots."""

    __slots__ = ()

    def __init__(self) -> None:
        super().__init__((LEVELS, LEVELS, LEVELS, 2))

    @classmethod
    def initial(cls, learning: LearningConfig, rng: np.random.Generator) -> QTable:
        """A new table as ``learning.ql_init`` starts it: zeros, or uniform on [0, ql_init)
        drawn from ``rng`` (which then goes on to the run's decisions). A table shared by
        several robots starts as the first of them would start its own, from its generator
        (:func:`~arp_agent.policies.factory.new_table`)."""
        table = cls()
        if learning.ql_init > 0:
            table.q[...] = rng.random(table.q.shape) * learning.ql_init
        return table


class TabularQLearning(Drawing):
    """One-step Q-learning: one robot's last (state, action) and generator, learning into a
    :class:`QTable` that is its own unless one is passed in to share."""

    name = "ql"
    kind = QL
    learns = True
    draws_each = 2

    def __init__(
        self, learning: LearningConfig, rng: np.random.Generator, table: QTable | None = None
    ) -> None:
        own = table if table is not None else QTable.initial(learning, rng)  # (before any draw)
        super().__init__(
            rng,
            alpha=learning.alpha,
            gamma=learning.gamma,
            scale=learning.epsilon_scale,
            clock=decisions.CLOCKS.index(learning.epsilon_clock),
            random_ties=learning.ql_ties == "random",
        )
        self.learning = learning
        self.table: QTable = own

    @property
    def q(self) -> np.ndarray:
        """Q(BL, DRD, DRC, a): the table itself (writes go to every robot sharing it)."""
        return self.table.q

    def act(self, percept: Percept) -> int:
        self.draws.ensure(2)
        return decisions.ql_act(self.learner, self.table.arrays, self.draws.block, percept[:3])

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        decisions.ql_learn(self.learner, self.table.arrays[0], reward, next_percept[:3], terminal)

    @property
    def random_ties(self) -> bool:
        """Whether the argmax breaks ties by a uniform (``ql_ties=random``), not to a1."""
        return bool(self.learner[0]["random_ties"])

    def greedy_action(self, percept: Percept, pick: float = 1.0) -> int:
        """argmax Q at the percept's state (no exploration, T unchanged); a tie to a1, or with
        :attr:`random_ties` to a2 when the uniform ``pick`` < 0.5."""
        return decisions.ql_greedy(self.learner, self.table.arrays[0], percept[:3], pick)
