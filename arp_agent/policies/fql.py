"""Fuzzy Q-learning (section 3.2, eq 4-9) over the 27 rules of Table 1.

The rules are :mod:`arp_agent.core.decisions`' (``fql_act``, ``fql_learn``); this module holds
the table robots may share and the learner one robot is.
"""

from __future__ import annotations

import numpy as np

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.core import decisions
from arp_agent.core.decisions import FQL, MOST_DRAWS
from arp_agent.core.fuzzy import N_RULES
from arp_agent.core.world_arrays import rule_sets
from arp_agent.policies.base import Drawing, LearnedTable, Percept


class FqlTable(LearnedTable):
    """The learned part of FQL: q(2 i + j) of the 27 rules and T, shareable by several robots."""

    __slots__ = ()

    def __init__(self) -> None:
        super().__init__((2 * N_RULES,))

    def as_array(self) -> np.ndarray:
        """q(i, j) as a 27 x 2 read-only copy."""
        table = self.q.reshape(N_RULES, 2).copy()
        table.flags.writeable = False
        return table

    def load(self, table: np.ndarray) -> None:
        """Replace q(i, j) by ``table`` (27 x 2), in place: every robot sharing it sees it."""
        table = np.asarray(table, dtype=float)
        if table.shape != (N_RULES, 2):
            raise ValueError(f"a q table is {N_RULES} x 2, got shape {table.shape}.")
        self.q[:] = table.reshape(-1)


class FuzzyQLearning(Drawing):
    """The paper's FQL learner: one robot's traces, last fuzzy Q and generator, learning into
    an :class:`FqlTable` that is its own unless one is passed in to share with other robots
    (parameter sharing: every robot's updates go into the one table, through its own traces).
    """

    name = "fql"
    kind = FQL
    learns = True
    draws_each = MOST_DRAWS
    random_ties = False
    """Greedy, a tie of the vote goes to a1 (eq 5): no uniform is drawn for it."""

    def __init__(
        self,
        fuzzy: FuzzyConfig,
        learning: LearningConfig,
        rng: np.random.Generator,
        table: FqlTable | None = None,
    ) -> None:
        super().__init__(
            rng,
            alpha=learning.alpha,
            gamma=learning.gamma,
            decay=learning.gamma * learning.lam,
            scale=learning.epsilon_scale,
            clock=decisions.CLOCKS.index(learning.epsilon_clock),
            explore_all=learning.fql_explore == "global",
            argmax=learning.fql_action == "argmax",
        )
        self.learner[0]["sets"] = rule_sets(fuzzy)
        self.learning = learning
        self.table: FqlTable = table if table is not None else FqlTable()

    @property
    def q(self) -> np.ndarray:
        """q(i, j): the learned table, 27 rules x 2 actions (a read-only copy)."""
        return self.table.as_array()

    @q.setter
    def q(self, table: np.ndarray) -> None:
        self.table.load(table)

    @property
    def traces(self) -> np.ndarray:
        """e(i, j) of eq 7, 27 x 2 (a copy)."""
        return self.learner[0]["traces"].reshape(N_RULES, 2).copy()

    @traces.setter
    def traces(self, traces: np.ndarray) -> None:
        """Replace e(i, j) by ``traces`` (27 x 2): a restored checkpoint's."""
        flat = np.asarray(traces, dtype=float).reshape(2 * N_RULES)
        self.learner[0]["traces"] = flat
        self.learner[0]["touched"] = flat != 0

    @property
    def last_q(self) -> float:
        """The fuzzy Q of eq 6 for the last action chosen, which ``learn`` updates towards."""
        return float(self.learner[0]["last_q"])

    @last_q.setter
    def last_q(self, value: float) -> None:
        self.learner[0]["last_q"] = value

    @property
    def epsilon(self) -> float:
        """Exploration probability eps = c / (c + T) for the next decision."""
        return decisions.epsilon(self.learner, self.table.arrays[1])

    def act(self, percept: Percept) -> int:
        self.draws.ensure(MOST_DRAWS)
        return decisions.fql_act(self.learner, self.table.arrays, self.draws.block, percept[:3])

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        decisions.fql_learn(self.learner, self.table.q, reward, next_percept[:3], terminal)

    def greedy_action(self, percept: Percept, pick: float = 1.0) -> int:
        """Eq 5 with every rule on its best action (no exploration, no trace, T unchanged):
        what the learned table does, for evaluation (ties to a1: ``pick`` is unused)."""
        return decisions.fql_greedy(self.learner, self.table.q, percept[:3])
