"""Build any method's policy by name."""

from __future__ import annotations

import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.policies.base import Policy
from arp_agent.policies.fis import FixedFuzzy
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import TabularQLearning
from arp_agent.policies.rules import Oracle, RandomChoice, Reserve, Threshold

METHODS: tuple[str, ...] = ("fql", "ql", "fis", "threshold", "reserve", "oracle", "random")
"""Every decision method, the paper's three first."""


def make_policy(method: str, agent: AgentConfig, rng: np.random.Generator) -> Policy:
    """The policy ``method`` names, set up from ``agent`` and drawing from ``rng``."""
    if method == "fql":
        return FuzzyQLearning(agent.fuzzy, agent.learning, rng)
    if method == "ql":
        return TabularQLearning(agent.learning, rng)
    if method == "fis":
        return FixedFuzzy(agent.fuzzy)
    if method == "threshold":
        return Threshold(agent.policy.threshold)
    if method == "reserve":
        return Reserve(
            agent.policy.reserve_threshold, agent.policy.reserve_safety, agent.battery.capacity
        )
    if method == "oracle":
        return Oracle()
    if method == "random":
        return RandomChoice(rng)
    raise ValueError(f'unknown method {method!r}; choose one of {", ".join(METHODS)}.')


def agent_for(method: str, agent: AgentConfig) -> AgentConfig:
    """The robot a method runs on: the oracle knows the map and takes shortest routes."""
    if method == "oracle":
        return agent.model_copy(update={"sensing": "full", "planner": "shortest"})
    return agent
