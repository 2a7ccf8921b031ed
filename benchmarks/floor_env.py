"""The bare-API floor: a PettingZoo ``ParallelEnv`` that only moves agents on a grid.

It has :class:`~fleet.env.FleetEnv`'s agent names and spaces and returns the same five dicts
per step, but no rules: no obstacles, collisions, stations, SimPy or planning. Each agent moves
one cell by its action (0: +1 in x, 1: +1 in y, wrapping round the edges so every step is a
move) and every agent is truncated after ``max_cycles`` steps. What the fleet env costs beyond
this floor is the price of its rules; the floor itself is what any env pays for the dict API.

It is meant to be the cheapest such env, so that no target is met against a slow floor: a
step goes agent by agent in plain Python for small fleets, where numpy's cost per call would
dominate, and as whole arrays for large ones, where a Python loop would (both give the same
observations).
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

OBSERVATION_HIGH = np.array([100.0, 100.0, 100.0, 1.0, 1.0], dtype=np.float32)
"""The fleet env's observation bounds: BL, DRD, DRC in [0, 100], queue and chargers in [0, 1]."""

VECTORISE_FROM = 32
"""Fleet size from which a step works on whole arrays (below: agent by agent)."""

MOVES = np.array([[1, 0], [0, 1]], dtype=np.int64)
"""The cell each action adds: a0 one step in x, a1 one step in y."""


class FloorEnv(ParallelEnv):
    """Agents moving on an empty grid through the PettingZoo parallel API, nothing else.

    ## Description
    ``robots`` agents start on distinct cells drawn by ``reset(seed)`` and move one cell per
    step, wrapping round the edges of a ``size`` x ``size`` grid; they may share cells.

    ## Action Space
    ``Discrete(2)`` per agent: 0 moves +1 in x, 1 moves +1 in y.

    ## Observation Space
    ``Box(5,)`` float32 as the fleet env's: x and y scaled to [0, 100], then 100, 0 and 1.

    ## Reward
    0 every step.

    ## Episode End
    No agent terminates; all are truncated together after ``max_cycles`` steps.

    ## Arguments
    ``robots``: fleet size (``robot_0`` ..). ``size``: side of the grid. ``max_cycles``: steps
    before truncation. ``vectorise``: step on whole arrays (default: from
    :data:`VECTORISE_FROM` robots on).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "arp_floor_v0",
        "render_modes": [],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        robots: int = 4,
        size: int = 10,
        max_cycles: int = 100,
        vectorise: bool | None = None,
    ) -> None:
        if robots < 1:
            raise ValueError(f'"robots" must be >= 1, got {robots}.')
        if size < 2 or size * size < robots:
            raise ValueError(f'"size" must be >= 2 and hold {robots} robots, got {size}.')
        if max_cycles < 1:
            raise ValueError(f'"max_cycles" must be >= 1, got {max_cycles}.')
        self.size = size
        self.max_cycles = max_cycles
        self.vectorise = robots >= VECTORISE_FROM if vectorise is None else vectorise
        self.render_mode = None
        self.possible_agents = [f"robot_{i}" for i in range(robots)]
        self.agents: list[str] = []
        # Built once, as the fleet env does: the spaces are the same object every call.
        low = np.zeros(5, np.float32)
        self._observation_spaces = {
            a: gymnasium.spaces.Box(low, OBSERVATION_HIGH, dtype=np.float32)
            for a in self.possible_agents
        }
        self._action_spaces = {a: gymnasium.spaces.Discrete(2) for a in self.possible_agents}
        self._rng = np.random.default_rng()
        self._positions = np.zeros((robots, 2), dtype=np.int64)
        """Vectorised: every agent's (x, y)."""
        self._cells: dict[str, tuple[int, int]] = {}
        """Agent by agent: each agent's (x, y)."""
        self._scale = 100.0 / (size - 1)
        self.cycles = 0

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self._action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        n, size = len(self.possible_agents), self.size
        cells = self._rng.choice(size * size, size=n, replace=False)
        self._positions = np.stack([cells // size, cells % size], axis=1)
        xy = map(tuple, self._positions.tolist())  # plain ints for the agent-by-agent steps
        self._cells = dict(zip(self.possible_agents, xy, strict=True))
        self.agents = list(self.possible_agents)
        self.cycles = 0
        observations = dict(zip(self.agents, self._observe_all(), strict=True))
        return observations, {a: {} for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        # Agents leave only all together (truncation), so the live ones are all or none.
        agents = self.agents
        if not agents:
            return {}, {}, {}, {}, {}
        if self.vectorise:
            observations = self._step_arrays(actions)
        else:
            observations = self._step_agents(actions)
        self.cycles += 1
        truncate = self.cycles >= self.max_cycles
        rewards = dict.fromkeys(agents, 0.0)
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, truncate)
        # What the benchmark driver reads (``benchmarks.fleet_step.run`` counts moves).
        infos = {a: {"step": "move"} for a in agents}
        if truncate:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def _step_agents(self, actions: dict[str, int]) -> dict[str, np.ndarray]:
        """Move and observe agent by agent, in plain Python."""
        size, scale, cells = self.size, self._scale, self._cells
        observations = {}
        for agent in self.agents:
            x, y = cells[agent]
            action = actions[agent]
            if action == 0:
                x = (x + 1) % size
            elif action == 1:
                y = (y + 1) % size
            else:
                raise ValueError(f'"action" of {agent} must be 0 or 1, got {action!r}.')
            cells[agent] = (x, y)
            observations[agent] = np.array((x * scale, y * scale, 100.0, 0.0, 1.0), np.float32)
        return observations

    def _step_arrays(self, actions: dict[str, int]) -> dict[str, np.ndarray]:
        """Move every agent with one array operation; each observation a row of one array."""
        n = len(self.agents)
        chosen = np.fromiter(map(actions.__getitem__, self.agents), np.int64, n)
        if chosen.min() < 0 or chosen.max() > 1:
            raise ValueError(f'"actions" must be 0 or 1, got {sorted(set(chosen.tolist()))}.')
        self._positions = (self._positions + MOVES[chosen]) % self.size
        # Rows of a fresh array: no copy per agent, and none shared with a later step.
        return dict(zip(self.agents, self._observe_all(), strict=True))

    def _observe_all(self) -> np.ndarray:
        """Every agent's observation from ``_positions``, one row each."""
        if not self.vectorise:
            self._positions = np.array([self._cells[a] for a in self.possible_agents])
        observations = np.empty((len(self.possible_agents), 5), dtype=np.float32)
        observations[:, :2] = self._positions * self._scale
        observations[:, 2:] = (100.0, 0.0, 1.0)
        return observations

    def close(self) -> None:
        pass


def parallel_env(**kwargs: Any) -> FloorEnv:
    """The floor as a PettingZoo ``ParallelEnv``; arguments as :class:`FloorEnv`."""
    return FloorEnv(**kwargs)
