"""What a robot's learner carries between episodes, as arrays a checkpoint keeps: its table
(shared or its own), its traces, its last Q and its generator's state."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from arp_agent.core.fuzzy import N_RULES
from arp_agent.policies.fql import FqlTable, FuzzyQLearning
from arp_agent.policies.ql import LEVELS, QTable, TabularQLearning
from fleet.experiments.sparse_tables import to_sparse

if TYPE_CHECKING:
    from fleet.experiments.fleet_runs import Training

TABLE_SHAPES: dict[str, tuple[int, ...]] = {"fql": (N_RULES, 2), "ql": (LEVELS,) * 3 + (2,)}
"""The shape of one table of each learner: 27 rules x 2 actions; 101^3 states x 2 actions."""


def written_states(tables: list[Any], shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The written states of ``tables``, table by table."""
    parts = [to_sparse(q_of(t)[None]) for t in tables]
    for i, (positions, _) in enumerate(parts):
        positions[:, 0] = i
    positions = [p for p, _ in parts] or [np.zeros((0, len(shape)), dtype=np.int64)]
    values = [v for _, v in parts] or [np.zeros((0, shape[-1]))]
    return np.concatenate(positions), np.concatenate(values)


def distinct_tables(training: Training) -> tuple[dict[str, list[Any]], list[int]]:
    """Each kind's distinct tables in robot order, and each robot's index into them (-1: none)."""
    tables: dict[str, list[Any]] = {kind: [] for kind in TABLE_SHAPES}
    index = []
    for agent in training.env.possible_agents:
        kind, table = table_of(training.policies[agent])
        if kind is None:
            index.append(-1)
            continue
        if not any(t is table for t in tables[kind]):
            tables[kind].append(table)
        index.append(next(i for i, t in enumerate(tables[kind]) if t is table))
    return tables, index


def table_of(policy: object) -> tuple[str | None, Any]:
    """A learner's kind and table (``("fql", table)``); ``(None, None)`` for a policy without."""
    if isinstance(policy, FuzzyQLearning):
        return "fql", policy.table
    if isinstance(policy, TabularQLearning):
        return "ql", policy.table
    return None, None


def q_of(table: FqlTable | QTable) -> np.ndarray:
    """A table's Q values as one array of :data:`TABLE_SHAPES`' shape."""
    return table.as_array() if isinstance(table, FqlTable) else table.q


def traces_of(policy: object) -> np.ndarray:
    """An FQL robot's eligibility traces; zeros for any other."""
    return policy.traces if isinstance(policy, FuzzyQLearning) else np.zeros((N_RULES, 2))


def last_q_of(policy: object) -> float:
    """An FQL robot's last Q(x, a); 0 for any other."""
    return policy.last_q if isinstance(policy, FuzzyQLearning) else 0.0


def rng_state_of(policy: object) -> dict[str, Any] | None:
    """A policy's generator state (None: it draws nothing)."""
    rng = getattr(policy, "rng", None)
    return rng.bit_generator.state if isinstance(rng, np.random.Generator) else None


COUNTERS: dict[str, str] = {"begins": "i", "episode_steps": "i", "tied": "f"}
"""The :data:`~arp_agent.core.decisions.LEARNER` counters a checkpoint keeps for each robot
(format version 3 on), with their numpy kind: the episodes begun and the current one's steps
(T of eps for ``epsilon_clock`` ``episodes`` and ``episode_steps``), and ``tied``."""


def counters_of(policies: list[object]) -> dict[str, np.ndarray]:
    """Each robot's :data:`COUNTERS`, one array a counter (0 for a policy without a record)."""
    rows = [getattr(p, "learner", None) for p in policies]
    return {
        name: np.array([0 if r is None else r[0][name] for r in rows], dtype=f"{kind}8")
        for name, kind in COUNTERS.items()
    }


def restore_counters(policy: object, arrays: dict[str, np.ndarray], robot: int) -> None:
    """Robot ``robot``'s counters back from a checkpoint's ``arrays``. One before version 3
    has none, and the run they give is still the unbroken one but for ``tied``, which starts
    again at 0: every robot began each of the ``episodes`` (``begins``), and the steps of the
    episode are counted afresh as the next one begins."""
    learner = getattr(policy, "learner", None)
    if learner is None:
        return
    if "begins" not in arrays:
        learner[0]["begins"] = int(arrays["episodes"])
    for name in COUNTERS:
        if name in arrays:
            learner[0][name] = arrays[name][robot]
