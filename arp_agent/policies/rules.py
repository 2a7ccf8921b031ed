"""Rule-of-thumb baselines (a battery threshold, a reserve rule, an oracle, coin flips) over
:func:`arp_agent.core.decisions.rule_act` and ``random_act``, and a trained learner acting
greedily on its table, as evaluations run it."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from arp_agent.core import decisions
from arp_agent.core.decisions import ORACLE, RANDOM, RESERVE, THRESHOLD
from arp_agent.policies.base import Drawing, Method, Percept


class Threshold(Method):
    """The introduction's "straightforward approach": charge when BL < threshold.

    At the station it stays until BL >= ``charge_to`` (hysteresis, as Open-RMF's
    ``recharge_soc``), then heads for D again. ``charge_to = threshold`` leaves as soon as BL
    is back above the threshold.
    """

    name = "threshold"
    kind = THRESHOLD

    def __init__(self, threshold: float, charge_to: float = 100.0) -> None:
        super().__init__(threshold=threshold, charge_to=charge_to)
        self.threshold = threshold
        self.charge_to = charge_to


class _RouteRule(Method):
    """A rule that decides on route lengths (built into its percepts with ``routes``)."""

    needs_routes = True

    def act(self, percept: Percept) -> int:
        if percept.routes is None:
            raise ValueError("this policy needs route lengths: build its percept with routes.")
        return super().act(percept)


class Reserve(_RouteRule):
    """Charge when the battery predicted after reaching D and then the nearest charger would
    fall below ``safety * threshold``: the rule of Open-RMF's fleet adapter. The prediction
    uses the route lengths on the robot's known map and the drain per move."""

    name = "reserve"
    kind = RESERVE

    def __init__(self, threshold: float, safety: float = 1.2, capacity: float = 100.0) -> None:
        super().__init__(reserve_threshold=threshold, safety=safety, capacity=capacity)
        self.threshold = threshold
        self.safety = safety
        self.capacity = capacity


class Oracle(_RouteRule):
    """Goes straight to D when the charge allows, else charges first, just enough to reach D.

    Run with the full map and shortest-path routes (the runner sees to it), this takes the
    shortest feasible route with charging: a lower bound on the steps of any method.
    """

    name = "oracle"
    kind = ORACLE

    def __init__(self, capacity: float = 100.0) -> None:
        super().__init__(capacity=capacity)
        self.capacity = capacity


class RandomChoice(Drawing):
    """a1 or a2 with equal odds at every step: what learning has to beat."""

    name = "random"
    kind = RANDOM
    draws_each = 1

    def act(self, percept: Percept) -> int:
        self.draws.ensure(1)
        return decisions.random_act(self.learner, self.draws.block)


class Learner(Protocol):
    """A learner that can act greedily on its table (FQL, QL)."""

    name: str

    @property
    def random_ties(self) -> bool:
        """Whether a greedy tie takes the uniform ``pick`` (QL's ``ql_ties=random``)."""

    def greedy_action(self, percept: Percept, pick: float = 1.0) -> int:
        """The best action by the table, without exploring or learning; ``pick``, a uniform,
        breaks a tie where the learner's reading draws one (QL's ``ql_ties=random``)."""


class Greedy(Method):
    """``learner``'s greedy action at every step: no exploration, no learning, and no draws
    but a tie's under QL's ``ql_ties=random``, one uniform a decision from ``rng`` (the
    evaluation's, never the learner's generator: evaluating changes nothing of the learner).

    The table stays the learner's (shared tables stay shared); evaluating never changes it.
    """

    def __init__(self, learner: Learner, rng: np.random.Generator | None = None) -> None:
        super().__init__()
        self.learner_of = learner
        self.name = f"{learner.name} (greedy)"
        if learner.random_ties and rng is None:
            raise ValueError(f"{learner.name} breaks ties at random: give Greedy a generator.")
        self.ties = rng if learner.random_ties else None
        """The generator of the ties' uniforms (None: ties to a1, nothing drawn)."""
        self.stochastic = self.ties is not None

    def act(self, percept: Percept) -> int:
        pick = 1.0 if self.ties is None else float(self.ties.random())
        return self.learner_of.greedy_action(percept, pick)
