"""Rule-of-thumb baselines: a battery threshold, a reserve rule, an oracle, and coin flips."""

from __future__ import annotations

import numpy as np

from arp_agent.navigation import A1, A2, Percept, RouteLengths
from arp_agent.policies.base import NoLearning
from arp_agent.policies.uniforms import DrawsUniforms


def _routes(percept: Percept) -> RouteLengths:
    if percept.routes is None:
        raise ValueError("this policy needs route lengths: build its percept with routes=True.")
    return percept.routes


class Threshold(NoLearning):
    """The introduction's "straightforward approach": charge when BL < threshold.

    At the station it stays until BL >= ``charge_to`` (hysteresis, as Open-RMF's
    ``recharge_soc``), then heads for D again. ``charge_to = threshold`` leaves as soon as BL
    is back above the threshold.
    """

    name = "threshold"
    stochastic = False

    def __init__(self, threshold: float, charge_to: float = 100.0) -> None:
        self.threshold = threshold
        self.charge_to = charge_to

    def act(self, percept: Percept) -> int:
        if percept.at_station and percept.bl < self.charge_to:
            return A2
        return A2 if percept.bl < self.threshold else A1


class Reserve(NoLearning):
    """Charge when the battery predicted after reaching D and then the nearest charger would
    fall below ``safety * threshold``: the rule of Open-RMF's fleet adapter.

    The prediction uses the route lengths on the robot's known map and the drain per move.
    """

    name = "reserve"
    stochastic = False
    needs_routes = True

    def __init__(self, threshold: float, safety: float = 1.2, capacity: float = 100.0) -> None:
        self.threshold = threshold
        self.safety = safety
        self.capacity = capacity

    def act(self, percept: Percept) -> int:
        routes = _routes(percept)
        if percept.at_station and percept.bl >= self.capacity:
            return A1  # charging more is impossible: go, whatever the prediction says
        if routes.to_destination is None:
            return A2
        after_task = routes.to_destination + (routes.destination_to_station or 0)
        predicted = percept.bl - percept.drain_per_step * after_task
        return A2 if predicted < self.safety * self.threshold else A1


class Oracle(NoLearning):
    """Goes straight to D when the charge allows, else charges first, just enough to reach D.

    Run with the full map and shortest-path routes (the runner sees to it), this takes the
    shortest feasible route with charging: a lower bound on the steps of any method.
    """

    name = "oracle"
    stochastic = False
    needs_routes = True

    def __init__(self, capacity: float = 100.0) -> None:
        self.capacity = capacity

    def act(self, percept: Percept) -> int:
        moves = _routes(percept).to_destination
        if moves is not None and percept.bl - percept.drain_per_step * moves > 0:
            return A1
        if percept.at_station:
            # Charging (on a charger that takes ticks) until D is in reach; full and still
            # short, nothing is gained by staying: go.
            return A1 if percept.bl >= self.capacity else A2
        return A2


class RandomChoice(NoLearning, DrawsUniforms):
    """a1 or a2 with equal odds at every step: what learning has to beat.

    Its uniforms come a block at a time (one ``rng.random()`` call costs more than the rest of
    the decision), the same numbers as a call each; ``rng`` reads the generator as those calls
    would have left it. So, as a learner does, the policy owns its generator: give each
    policy its own, and read or set its state through ``policy.rng`` each time (see
    :class:`~arp_agent.policies.uniforms.Uniforms`).
    """

    name = "random"
    stochastic = True

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def act(self, percept: Percept) -> int:
        return 1 if self._uniforms.one() < 0.5 else 0
