"""Build any method's policy by name, for one robot or for a fleet that may share a table.

The learners (FQL, QL) keep their table apart from each robot's own state, so several robots'
policies can learn into one table (parameter sharing); the other methods have no table.
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

from arp_agent.config import AgentConfig, LearningConfig
from arp_agent.policies.base import Policy
from arp_agent.policies.fis import FixedFuzzy
from arp_agent.policies.fql import FqlTable, FuzzyQLearning
from arp_agent.policies.ql import QTable, TabularQLearning
from arp_agent.policies.rules import Oracle, RandomChoice, Reserve, Threshold

METHODS: tuple[str, ...] = ("fql", "ql", "fis", "threshold", "reserve", "oracle", "random")
"""Every decision method, the paper's three first."""

_T = TypeVar("_T", FqlTable, QTable)

Table = FqlTable | QTable
"""A learned table that robots can share: FQL's or QL's."""

_TABLES: dict[str, type[FqlTable] | type[QTable]] = {"fql": FqlTable, "ql": QTable}
"""The table type of each method that has one."""


def has_table(method: str) -> bool:
    """Whether ``method`` learns a table that robots can share (FQL, QL)."""
    return method in _TABLES


def make_policy(
    method: str, agent: AgentConfig, rng: np.random.Generator, shared: Table | None = None
) -> Policy:
    """The policy ``method`` names, set up from ``agent`` and drawing from ``rng``.

    ``shared`` is a table to learn into together with other robots (``None``: a table of its
    own). Only FQL (an :class:`FqlTable`) and QL (a :class:`QTable`) take one.

    Raises:
        ValueError: for an unknown method, or a ``shared`` table the method cannot use.
    """
    # An unknown method is left to the error at the end, which lists the known ones.
    if shared is not None and method in METHODS and method not in _TABLES:
        raise ValueError(f"method {method!r} has no table, got a shared {type(shared).__name__}.")
    if method == "fql":
        return FuzzyQLearning(agent.fuzzy, agent.learning, rng, _as(FqlTable, method, shared))
    if method == "ql":
        return TabularQLearning(agent.learning, rng, _as(QTable, method, shared))
    if method == "fis":
        return FixedFuzzy(agent.fuzzy)
    if method == "threshold":
        return Threshold(agent.policy.threshold, agent.policy.charge_to)
    if method == "reserve":
        return Reserve(
            agent.policy.reserve_threshold, agent.policy.reserve_safety, agent.battery.capacity
        )
    if method == "oracle":
        return Oracle(agent.battery.capacity)
    if method == "random":
        return RandomChoice(rng)
    raise ValueError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}.")


def make_policies(
    method: str, agent: AgentConfig, rngs: list[np.random.Generator], share: bool
) -> list[Policy]:
    """One ``method`` policy per robot, robot k drawing from ``rngs[k]``.

    With ``share``, the learners all use one new table (parameter sharing); otherwise each has
    its own. Methods without a table ignore ``share``: one independent object per robot.
    """
    return fleet_policies([method] * len(rngs), [agent] * len(rngs), rngs, share)


def fleet_policies(
    methods: list[str], agents: list[AgentConfig], rngs: list[np.random.Generator], share: bool
) -> list[Policy]:
    """Robot k's ``methods[k]`` policy, set up from ``agents[k]`` and drawing from ``rngs[k]``;
    with ``share``, the robots of one learning method use one table, which starts as the
    first of them would start its own (:func:`new_table`, from that robot's config and
    generator: a QL table with ``ql_init`` is the one a single robot of that seed draws)."""
    first = {m: k for k, m in reversed(list(enumerate(methods)))} if share else {}
    tables = {m: new_table(m, agents[k].learning, rngs[k]) for m, k in first.items()}
    return [make_policy(m, agents[k], rngs[k], tables.get(m)) for k, m in enumerate(methods)]


def new_table(method: str, learning: LearningConfig, rng: np.random.Generator) -> Table | None:
    """A new table for ``method`` as ``learning`` starts it (QL's ``ql_init`` values drawn
    from ``rng``, before the robot's first decision); ``None`` if the method has no table."""
    kind = _TABLES.get(method)
    return kind.initial(learning, rng) if kind is not None else None


def _as(kind: type[_T], method: str, shared: Table | None) -> _T | None:
    """``shared`` if it is a ``kind`` table (or ``None``); a ValueError naming it otherwise."""
    if shared is None or isinstance(shared, kind):
        return shared
    raise ValueError(
        f"method {method!r} takes a shared {kind.__name__}, got a {type(shared).__name__}."
    )


def agent_for(method: str, agent: AgentConfig) -> AgentConfig:
    """The robot a method runs on: the oracle knows the map and takes shortest routes."""
    if method == "oracle":
        return agent.model_copy(update={"sensing": "full", "planner": "shortest"})
    return agent
