"""The decision interface every method implements, and what the methods share.

Each method is a thin object over the compiled decisions of :mod:`arp_agent.core.decisions`:
its settings and memory in a :data:`~arp_agent.core.decisions.LEARNER` record, its table (the
learners') and its uniforms (those that draw), so that the fleet's robots (one object each,
through the PettingZoo API) and the single robot's compiled loop decide with the same rules.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol, Self

import numpy as np

from arp_agent.core import decisions
from arp_agent.core.decisions import LEARNER

if TYPE_CHECKING:
    from arp_agent.config import LearningConfig


@dataclass(frozen=True)
class RouteLengths:
    """Moves along the routes the robot would follow now, on its known map (None: unreachable)."""

    to_destination: int | None
    to_station: int | None
    destination_to_station: int | None
    """From D on to the station: the reserve a robot wants left after its task."""


class Percept(NamedTuple):
    """What a decision policy sees before it acts: the paper's three inputs, and for the
    rule-based baselines that ask for them, route lengths."""

    bl: float
    """Battery level, %."""
    drd: float
    """Eq 10: normalised distance to D."""
    drc: float
    """Eq 11: normalised distance to the station."""
    at_station: bool
    drain_per_step: float
    routes: RouteLengths | None = None
    """Filled only for policies that ask for them (``needs_routes``): planning costs time."""


class Policy(Protocol):
    """Chooses a1 (0) or a2 (1) from a percept and, if it learns, learns from what followed.

    The runner calls ``begin_episode`` once per episode, then for every step ``act`` and,
    after the step, ``learn`` with the reward and the next percept.
    """

    name: str
    learns: bool
    """Whether ``learn`` changes anything (FQL, QL)."""
    stochastic: bool
    """Whether two episodes can differ (exploration, random choice)."""
    needs_routes: bool
    """Whether ``act`` reads ``percept.routes`` (the runner plans them only then)."""

    def begin_episode(self) -> None:
        """Forget per-episode state (eligibility traces)."""

    def act(self, percept: Percept) -> int:
        """The action for this step."""

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        """Update from the transition that the last ``act`` started."""

    @property
    def table_bytes(self) -> int:
        """Memory of the learned table, in bytes (0 without one)."""


class LearnedTable:
    """A learner's table and T, the decisions taken on it since training began by every robot
    that uses it: robots sharing a table (parameter sharing) learn into one ``q``, and a
    shared table's eps = c / (c + T) decays with the fleet's experience, whichever robots
    took the decisions."""

    __slots__ = ("_flat", "_steps", "q")

    def __init__(self, shape: tuple[int, ...]) -> None:
        # np.zeros maps the pages lazily: only the states visited cost memory in practice.
        self.q = np.zeros(shape)
        """The table, all zero at the start of training."""
        self._flat = self.q.reshape(-1)
        self._steps = np.zeros(1, np.int64)

    @classmethod
    def initial(cls, learning: LearningConfig, rng: np.random.Generator) -> Self:
        """A new table as ``learning`` starts it: zeros (a learner that draws its initial
        values overrides this, drawing them from ``rng``)."""
        return cls()  # type: ignore[call-arg]

    @property
    def steps(self) -> int:
        """T: decisions since training began, summed over the robots using the table."""
        return int(self._steps[0])

    @steps.setter
    def steps(self, value: int) -> None:
        self._steps[0] = value

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(q, steps)`` for the compiled decisions, ``q`` flat (action last)."""
        return self._flat, self._steps


NO_TABLE = (np.zeros(0), np.zeros(1, np.int64))
"""The ``(q, steps)`` of a method without a table."""
NO_DRAWS = np.zeros(0)


class Method:
    """One of our methods: a :data:`~arp_agent.core.decisions.LEARNER` record of ``kind``."""

    name = ""
    kind = -1
    learns = False
    stochastic = False
    needs_routes = False
    draws_each = 0
    """Uniforms a decision takes at most."""
    table_bytes = 0

    def __init__(self, **fields: float) -> None:
        self.learner = np.zeros(1, LEARNER)
        """The method's settings and memory (see :data:`~arp_agent.core.decisions.LEARNER`)."""
        self.learner[0]["kind"] = self.kind
        self.learner[0]["last"] = -1
        for name, value in fields.items():
            self.learner[0][name] = value

    @property
    def arrays(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray], np.ndarray]:
        """``(learner, (q, steps), draws)`` for the compiled decisions."""
        return self.learner, NO_TABLE, NO_DRAWS

    @property
    def tied(self) -> float:
        """Decisions (QL) or rule weight (FQL) taken on tied values since the policy was made
        (a checkpoint does not keep it: a resumed training counts from its resume, as its
        ``RunResult``'s episodes do)."""
        return float(self.learner[0]["tied"])

    def begin_episode(self) -> None:
        decisions.begin_episode(self.learner)

    def act(self, percept: Percept) -> int:
        routes = percept.routes or _NO_ROUTES
        to_d, d_to_s = routes.to_destination, routes.destination_to_station
        return decisions.rule_act(
            self.learner,
            (
                percept.bl,
                bool(percept.at_station),
                percept.drain_per_step,
                -1 if to_d is None else to_d,
                -1 if d_to_s is None else d_to_s,
            ),
        )

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        pass


_NO_ROUTES = RouteLengths(None, None, None)


class Drawing(Method):
    """A method that draws uniforms from a generator of its own (see
    :class:`~arp_agent.policies.draws.Draws`), and a learner's table if it has one."""

    stochastic = True
    table: LearnedTable | None = None
    """The learners' q and T, possibly shared with other robots' learners."""

    def __init__(self, rng: np.random.Generator, **fields: float) -> None:
        from arp_agent.policies.draws import Draws

        super().__init__(**fields)
        self.draws = Draws(rng, self.learner)

    @property
    def arrays(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray], np.ndarray]:
        table = NO_TABLE if self.table is None else self.table.arrays
        return self.learner, table, self.draws.block

    @property
    def table_bytes(self) -> int:  # type: ignore[override]
        """The table as the float64 array it is (robots sharing a table each report it:
        count a shared table once); 0 without one."""
        return 0 if self.table is None else self.table.q.nbytes

    @property
    def rng(self) -> np.random.Generator:
        """This robot's generator, as drawing every decision's uniforms on their own would
        have left it. The policy owns it: read or set its state through this property."""
        return self.draws.rng

    @rng.setter
    def rng(self, rng: np.random.Generator) -> None:
        self.draws.rng = rng
