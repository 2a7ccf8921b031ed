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

Two options give it the shape of a fleet env's run, still with no rules, to show what the
dict API alone costs there: ``infos="fleet"`` gives every agent an info with the fleet env's
keys, and ``episodes`` makes agents leave step by step as a recorded fleet's robots did
(:func:`benchmarks.throughput.live_robots` records them), instead of all together.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise
from typing import Any, ClassVar, Literal

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

OBSERVATION_HIGH = np.array([100.0, 100.0, 100.0, 1.0, 1.0], dtype=np.float32)
"""The fleet env's observation bounds: BL, DRD, DRC in [0, 100], queue and chargers in [0, 1]."""

VECTORISE_FROM = 32
"""Fleet size from which a step works on whole arrays (below: agent by agent)."""

MOVES = np.array([[1, 0], [0, 1]], dtype=np.int64)
"""The cell each action adds: a0 one step in x, a1 one step in y."""

ONE_ARRAY_FROM = 6
"""Agents a step from which an agent-by-agent step writes their observations as the rows of
one array (as the fleet env does); below, one small array each, cheaper for so few."""

ACTION_MASK = np.ones(2, dtype=np.int8)
ACTION_MASK.flags.writeable = False  # (as the fleet env's: one shared, read-only array)

FLEET_INFO: dict[str, Any] = {
    "position": (0, 0),
    "status": "moving",
    "battery": 100.0,
    "drain_per_step": 1.0,
    "inputs": (100.0, 0.0, 1.0),
    "wait": 0.0,
    "arrivals": 0,
    "tasks_done": 0,
    "station": 0,
    "at_station": False,
    "action_mask": ACTION_MASK,
    "step": "move",
    "bumps": 0,
}
"""An info with ``FleetEnv._info``'s keys and value types, as a fleet robot on its way with a
full battery and no visit shows it: each agent's is a copy with its own cell (a copy of a
dict costs less than writing its thirteen keys out)."""

InfoKind = Literal["step", "fleet"]
"""What an agent's info holds: ``"step"`` only what the benchmark driver reads; ``"fleet"``
every key of :class:`~fleet.env.FleetEnv`'s infos, with values of the same types."""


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
    No agent terminates; all are truncated together after ``max_cycles`` steps. With
    ``episodes``, agents leave as a recorded fleet's robots did instead: episode ``e`` (taken
    in turn, round again after the last) has ``len(episodes[e])`` steps, and step ``t`` of it
    the first ``episodes[e][t]`` agents (all of them at its first); those not in the next
    step terminate, and the last step's truncate.

    ## Arguments
    ``robots``: fleet size (``robot_0`` ..). ``size``: side of the grid. ``max_cycles``: steps
    before truncation (without ``episodes``). ``vectorise``: step on whole arrays (default: from
    :data:`VECTORISE_FROM` robots on). ``infos``: ``"step"`` (default) gives each agent
    ``{"step": "move"}``, what the benchmark driver reads; ``"fleet"`` gives it the fleet env's
    thirteen keys (its cell, and constants of the fleet env's types for the rest), so that the
    floor pays for the same dicts as the fleet env, still with no rules. ``episodes``: the
    live agents of each step, by episode (non-increasing from ``robots``; they step agent by
    agent), or None.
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
        infos: InfoKind = "step",
        episodes: Sequence[Sequence[int]] | None = None,
    ) -> None:
        if robots < 1:
            raise ValueError(f'"robots" must be >= 1, got {robots}.')
        if size < 2 or size * size < robots:
            raise ValueError(f'"size" must be >= 2 and hold {robots} robots, got {size}.')
        if max_cycles < 1:
            raise ValueError(f'"max_cycles" must be >= 1, got {max_cycles}.')
        if infos not in ("step", "fleet"):
            raise ValueError(f'"infos" must be "step" or "fleet", got {infos!r}.')
        self.infos: InfoKind = infos
        if episodes is not None:
            episodes = [list(e) for e in episodes]
            if not episodes or not all(_leaving_only(e, robots) for e in episodes):
                raise ValueError(
                    '"episodes" must be non-empty lists of live agents a step, each '
                    f"non-increasing from {robots} down to at least 1."
                )
            if vectorise:
                raise ValueError('"episodes" steps agent by agent: "vectorise" must not be set.')
            vectorise = False
        self.episodes: list[list[int]] | None = episodes
        self._episode: list[int] = []
        """The live agents of each step of this episode (with ``episodes``)."""
        self._episodes_begun = 0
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
            self._episodes_begun = 0  # (one seed, one run: the recorded episodes from the first)
        n, size = len(self.possible_agents), self.size
        # Distinct cells: a permutation's head costs a third of choice(replace=False) here.
        cells = self._rng.permutation(size * size)[:n]
        self._positions = np.stack([cells // size, cells % size], axis=1)
        xy = map(tuple, self._positions.tolist())  # plain ints for the agent-by-agent steps
        self._cells = dict(zip(self.possible_agents, xy, strict=True))
        self.agents = list(self.possible_agents)
        self.cycles = 0
        rows = self._observe_all()
        if self.episodes is not None:  # (every agent is live at the first step)
            self._episode = self.episodes[self._episodes_begun % len(self.episodes)]
            self._episodes_begun += 1
        observations = dict(zip(self.agents, rows, strict=False))
        if self.infos == "fleet":
            return observations, self._fleet_infos("reset")
        return observations, {a: {} for a in self.agents}

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        # Agents leave all together (truncation), so the live ones are all or none; or as
        # ``episodes`` says, the first of them live.
        agents = self.agents
        if not agents:
            return {}, {}, {}, {}, {}
        if self.vectorise:
            observations = self._step_arrays(actions)
            if self.infos == "fleet":
                infos = self._fleet_infos()
            else:  # what the benchmark driver reads (``fleet_step.run`` counts moves)
                infos = {a: {"step": "move"} for a in agents}
        else:
            observations, infos = self._step_agents(actions)
        self.cycles += 1
        if self.episodes is None:
            truncate, stay = self.cycles >= self.max_cycles, len(agents)
        else:
            truncate = self.cycles >= len(self._episode)
            stay = len(agents) if truncate else self._episode[self.cycles]
        rewards = dict.fromkeys(agents, 0.0)
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, truncate)
        if truncate:
            self.agents = []
        elif stay < len(agents):
            for agent in agents[stay:]:
                terminations[agent] = True
            self.agents = agents[:stay]
        return observations, rewards, terminations, truncations, infos

    def _fleet_infos(self, step: str = "move") -> dict[str, dict[str, Any]]:
        """Each live agent's :data:`FLEET_INFO` with its cell and ``step``."""
        if self.vectorise:
            cells = dict(zip(self.agents, map(tuple, self._positions.tolist()), strict=False))
        else:
            cells = self._cells
        infos = {}
        for agent in self.agents:
            infos[agent] = info = FLEET_INFO.copy()
            info["position"], info["step"] = cells[agent], step
        return infos

    def _step_agents(
        self, actions: dict[str, int]
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Move, observe and write the infos agent by agent, in plain Python, in one loop."""
        size, scale, cells, agents = self.size, self._scale, self._cells, self.agents
        fleet = self.infos == "fleet"
        one_array = len(agents) >= ONE_ARRAY_FROM
        flat: list[float] = []
        observations: dict[str, np.ndarray] = {}
        infos: dict[str, dict[str, Any]] = {}
        for agent in agents:
            x, y = cells[agent]
            action = actions[agent]
            if action == 0:
                x = (x + 1) % size
            elif action == 1:
                y = (y + 1) % size
            else:
                raise ValueError(f'"action" of {agent} must be 0 or 1, got {action!r}.')
            cells[agent] = cell = (x, y)
            if one_array:
                flat += (x * scale, y * scale, 100.0, 0.0, 1.0)
            else:
                observations[agent] = np.array((x * scale, y * scale, 100.0, 0.0, 1.0), np.float32)
            if fleet:
                infos[agent] = info = FLEET_INFO.copy()
                info["position"] = cell
            else:
                infos[agent] = {"step": "move"}
        if one_array:  # (not strict: that asks the rows for one more, which numpy raises for)
            rows = np.array(flat, np.float32).reshape(-1, 5)
            observations = dict(zip(agents, rows, strict=False))
        return observations, infos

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


def _leaving_only(episode: list[int], robots: int) -> bool:
    """Whether ``episode``'s live agents a step only fall, from ``robots`` to 1 at least."""
    return (
        bool(episode)
        and episode[0] == robots
        and all(
            isinstance(m, int) and not isinstance(m, bool) and 1 <= m <= robots for m in episode
        )
        and all(a >= b for a, b in pairwise(episode))
    )


def parallel_env(**kwargs: Any) -> FloorEnv:
    """The floor as a PettingZoo ``ParallelEnv``; arguments as :class:`FloorEnv`."""
    return FloorEnv(**kwargs)
