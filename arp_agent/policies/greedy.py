"""A trained learner acting on its table alone: the policy evaluations run."""

from __future__ import annotations

from typing import Protocol

from arp_agent.policies.base import Method, Percept


class Learner(Protocol):
    """A learner that can act greedily on its table (FQL, QL)."""

    name: str

    def greedy_action(self, percept: Percept) -> int:
        """The best action by the table, without exploring or learning."""


class Greedy(Method):
    """``learner``'s greedy action at every step: no exploration, no learning, no draws.

    The table stays the learner's (shared tables stay shared); evaluating never changes it.
    """

    def __init__(self, learner: Learner) -> None:
        super().__init__()
        self.learner_of = learner
        self.name = f"{learner.name} (greedy)"

    def act(self, percept: Percept) -> int:
        return self.learner_of.greedy_action(percept)
