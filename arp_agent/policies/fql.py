"""Fuzzy Q-learning (section 3.2, eq 4-9) over the 27 rules of Table 1.

Each rule i keeps q(i, j) for the two actions. At every step each rule picks a local action
(eps-greedy, eps = c / (c + T)), the rules vote with their strengths for the global action
(eq 5), and the fuzzy Q of the local choices (eq 6) is kept for the update: after the step,
dQ = r + gamma V(x') - Q(x, a) (eq 9, V of eq 4, 0 at a terminal state) and q += alpha dQ e
(eq 8) with the eligibility traces of eq 7.
"""

from __future__ import annotations

import numpy as np

from arp_agent.config import FuzzyConfig, LearningConfig
from arp_agent.fuzzy import N_RULES, FiringRules, FuzzyRuleBase
from arp_agent.navigation import Percept
from arp_agent.policies.base import TableLearner


class FqlTable:
    """The learned part of FQL: q(i, j) of the 27 rules and T, shareable by several robots.

    The table is small (27 x 2) and at most 8 rules fire at a time, so it is kept as a plain
    Python list indexed ``2 i + j``: for arrays this small, numpy's per-call overhead costs more
    than the arithmetic.

    ``steps`` (T) counts the decisions taken on this table since training began, by every robot
    that uses it, so a shared table's eps = c / (c + T) decays with the fleet's experience: a
    table that has seen a thousand decisions explores as little as it would after a thousand
    decisions of one robot, whichever robots took them.
    """

    __slots__ = ("q", "steps")

    def __init__(self) -> None:
        self.q: list[float] = [0.0] * (2 * N_RULES)
        """q(2 i + j), all zero at the start of training."""
        self.steps = 0
        """T: decisions since training began, summed over the robots using the table."""

    def as_array(self) -> np.ndarray:
        """q(i, j) as a 27 x 2 read-only copy."""
        table = np.array(self.q).reshape(N_RULES, 2)
        table.flags.writeable = False
        return table

    def load(self, table: np.ndarray) -> None:
        """Replace q(i, j) by ``table`` (27 x 2), in place: every robot sharing it sees it."""
        table = np.asarray(table, dtype=float)
        if table.shape != (N_RULES, 2):
            raise ValueError(f"a q table is {N_RULES} x 2, got shape {table.shape}.")
        self.q[:] = table.reshape(-1).tolist()


class FuzzyQLearning(TableLearner):
    """The paper's FQL learner behind the :class:`~arp_agent.policies.base.Policy` interface.

    One learner is one robot: its eligibility traces, the fuzzy Q of its last choice and its
    random generator are its own. The q table and T live in an :class:`FqlTable`, which is the
    learner's own unless one is passed in to share with other robots (parameter sharing: every
    robot's updates go into the one table, through that robot's own traces).
    ``q`` and ``traces`` give numpy copies of the state.
    """

    name = "fql"
    learns = True
    stochastic = True
    needs_routes = False

    def __init__(
        self,
        fuzzy: FuzzyConfig,
        learning: LearningConfig,
        rng: np.random.Generator,
        table: FqlTable | None = None,
    ) -> None:
        self.rules = FuzzyRuleBase(fuzzy)
        self.learning = learning
        self.rng = rng
        self.table = table if table is not None else FqlTable()
        """q and T; possibly shared with other robots' learners."""
        self._traces: dict[int, float] = {}
        """Non-zero e(2 i + j) of eq 7; the others are zero."""
        self._last_q = 0.0
        self._next: tuple[Percept | None, FiringRules | None] = (None, None)
        """The percept ``learn`` last fuzzified and its firing rules: usually the next ``act``'s."""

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
        flat = np.zeros(2 * N_RULES)
        for key, value in self._traces.items():
            flat[key] = value
        return flat.reshape(N_RULES, 2)

    @traces.setter
    def traces(self, traces: np.ndarray) -> None:
        """Replace e(i, j) by ``traces`` (27 x 2): a restored checkpoint's."""
        flat = np.asarray(traces, dtype=float).reshape(2 * N_RULES).tolist()
        self._traces = {key: value for key, value in enumerate(flat) if value}

    @property
    def last_q(self) -> float:
        """The fuzzy Q of eq 6 for the last action chosen, which ``learn`` updates towards."""
        return self._last_q

    @last_q.setter
    def last_q(self, value: float) -> None:
        self._last_q = value

    @property
    def table_bytes(self) -> int:
        """The table as the float64 array it is: 27 x 2 x 8 bytes.

        Robots sharing a table each report it: count a shared table once.
        """
        return 2 * N_RULES * 8

    def begin_episode(self) -> None:
        self._traces.clear()

    def act(self, percept: Percept) -> int:
        # Usually learn has just fuzzified this very percept (immutable): skip a second lookup.
        seen, firing = self._next
        if firing is None or percept is not seen:
            firing = self.rules.firing(percept.bl, percept.drd, percept.drc)
        slots = firing.slots
        n = len(slots)
        draws = self._uniforms.take(2 * n)  # two per firing rule: explore?, and which action
        table = self.table
        scale = self._scale
        epsilon = scale / (scale + table.steps)
        q = table.q
        # Eq 7: every trace decays, then each firing rule's chosen action gains its strength.
        traces = self._traces
        decay = self._decay
        for key in traces:
            traces[key] *= decay
        fuzzy_q = vote_a1 = vote_a2 = 0.0
        # The first n draws pair with the rules (zip stops there), the last n are the coins.
        for (key, weight), explore, coin in zip(slots, draws, draws[n:], strict=False):
            q1, q2 = q[key], q[key + 1]
            # Explore with probability eps (the coin picks the action), else argmax (ties to a1).
            if (coin < 0.5) if explore < epsilon else (q2 > q1):
                fuzzy_q += weight * q2
                vote_a2 += weight
                key += 1
            else:
                fuzzy_q += weight * q1
                vote_a1 += weight
            traces[key] = traces.get(key, 0.0) + weight
        self._last_q = fuzzy_q  # eq 6 (the weights are already alpha_i / sum alpha)
        table.steps += 1
        return 1 if vote_a2 > vote_a1 else 0  # eq 5 as a strength vote, ties to a1

    def greedy_action(self, percept: Percept) -> int:
        """Eq 5 with every rule on its best action (no exploration, no trace, T unchanged):
        what the learned table does, for evaluation."""
        firing = self.rules.firing(percept.bl, percept.drd, percept.drc)
        q = self.table.q
        vote_a1 = vote_a2 = 0.0
        for key, weight in firing.slots:
            if q[key + 1] > q[key]:  # argmax, ties to a1
                vote_a2 += weight
            else:
                vote_a1 += weight
        return 1 if vote_a2 > vote_a1 else 0

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        q = self.table.q
        value = 0.0
        if not terminal:  # eq 4 over the rules firing at x'; 0 at a terminal state
            firing = self.rules.firing(next_percept.bl, next_percept.drd, next_percept.drc)
            self._next = (next_percept, firing)
            for key, weight in firing.slots:
                q1, q2 = q[key], q[key + 1]
                value += weight * (q2 if q2 > q1 else q1)  # max(q1, q2), ties to q1 as max()
        td_error = reward + self._gamma * value - self._last_q  # eq 9
        step = self._alpha * td_error
        for key, trace in self._traces.items():  # eq 8
            q[key] += step * trace
