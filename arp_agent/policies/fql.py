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
from arp_agent.fuzzy import N_RULES, FuzzyRuleBase
from arp_agent.navigation import Percept


class FuzzyQLearning:
    """The paper's FQL learner behind the :class:`~arp_agent.policies.base.Policy` interface."""

    name = "fql"
    learns = True
    stochastic = True
    needs_routes = False

    def __init__(
        self, fuzzy: FuzzyConfig, learning: LearningConfig, rng: np.random.Generator
    ) -> None:
        self.rules = FuzzyRuleBase(fuzzy)
        self.learning = learning
        self.rng = rng
        self.q = np.zeros((N_RULES, 2))
        """q(i, j): the learned table, 27 rules x 2 actions, zero at first."""
        self.traces = np.zeros((N_RULES, 2))
        """e(i, j) of eq 7."""
        self.steps = 0
        """T: steps since training began (drives eps)."""
        self._last_q = 0.0

    @property
    def epsilon(self) -> float:
        """Exploration probability eps = c / (c + T) for the next step."""
        c = self.learning.epsilon_scale
        return c / (c + self.steps)

    @property
    def table_bytes(self) -> int:
        return self.q.nbytes

    def begin_episode(self) -> None:
        self.traces[:] = 0.0

    def act(self, percept: Percept) -> int:
        firing = self.rules.firing(percept.bl, percept.drd, percept.drc)
        n = len(firing.index)
        # Two uniforms per firing rule: explore?, and which action if so.
        draws = self.rng.random(2 * n).tolist()
        epsilon = self.epsilon
        q_rows = self.q[firing.index, :].tolist()
        local: list[int] = []
        fuzzy_q = vote_a1 = vote_a2 = 0.0
        for k, (weight, (q1, q2)) in enumerate(zip(firing.weight, q_rows, strict=True)):
            if draws[k] < epsilon:
                choice = int(draws[n + k] < 0.5)
            else:
                choice = int(q2 > q1)  # argmax, ties to a1
            local.append(choice)
            if choice:
                fuzzy_q += weight * q2
                vote_a2 += weight
            else:
                fuzzy_q += weight * q1
                vote_a1 += weight
        self._last_q = fuzzy_q  # eq 6
        # Eq 7: every trace decays, the firing rules' chosen actions gain their strength.
        self.traces *= self.learning.gamma * self.learning.lam
        self.traces[firing.index, local] += firing.weight
        self.steps += 1
        return 1 if vote_a2 > vote_a1 else 0  # eq 5 as a strength vote, ties to a1

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        if terminal:
            value = 0.0
        else:
            # Eq 4 over the rules firing at x'.
            firing = self.rules.firing(next_percept.bl, next_percept.drd, next_percept.drc)
            best = self.q[firing.index, :].max(axis=1).tolist()
            value = sum(w * b for w, b in zip(firing.weight, best, strict=True))
        td_error = reward + self.learning.gamma * value - self._last_q  # eq 9
        self.q += (self.learning.alpha * td_error) * self.traces  # eq 8
