"""The decision interface every method implements, and the fuzzy action aggregation they share."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from arp_agent.config import LearningConfig
from arp_agent.navigation import Percept
from arp_agent.policies.uniforms import DrawsUniforms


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


def aggregate(strengths: np.ndarray, local_actions: np.ndarray) -> int:
    """Eq 5 read as a vote: each action scores the strengths of the rules that chose it.

    The action with the larger sum wins; a tie goes to a1 (0).
    """
    for_a2 = float(strengths[local_actions == 1].sum())
    for_a1 = float(strengths[local_actions == 0].sum())
    return 1 if for_a2 > for_a1 else 0


class NoLearning:
    """Mixin for the fixed baselines: nothing to learn, no table."""

    learns = False
    needs_routes = False
    table_bytes = 0

    def begin_episode(self) -> None:
        pass

    def learn(self, reward: float, next_percept: Percept, terminal: bool) -> None:
        pass


class TableLearner(DrawsUniforms):
    """What FQL and QL share: a table (``table.steps`` is T, possibly counted over several
    robots), the exploration schedule eps = c / (c + T) of ``learning.epsilon_scale``, and a
    generator of their own that they draw uniforms from (``rng``, see
    :class:`~arp_agent.policies.uniforms.DrawsUniforms`)."""

    table: Any

    @property
    def learning(self) -> LearningConfig:
        """alpha, gamma, lambda and the exploration scale c."""
        return self._learning

    @learning.setter
    def learning(self, learning: LearningConfig) -> None:
        self._learning = learning
        # Plain floats for the hot path: a pydantic model's attributes are slower to read.
        self._alpha, self._gamma = learning.alpha, learning.gamma
        self._decay = learning.gamma * learning.lam
        self._scale = learning.epsilon_scale

    @property
    def steps(self) -> int:
        """T of the table: decisions since training began, by every robot sharing it."""
        return self.table.steps

    @steps.setter
    def steps(self, value: int) -> None:
        self.table.steps = value

    @property
    def epsilon(self) -> float:
        """Exploration probability eps = c / (c + T) for the next decision."""
        c = self._scale
        return c / (c + self.table.steps)
