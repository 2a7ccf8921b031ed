"""One robot in a :class:`~arp_agent.world.World`, with the paper's instant recharge at its
station: a fleet of one on the core's arrays. :meth:`SingleRobot.run_episode` runs a whole
episode of one of our methods compiled; :meth:`SingleRobot.step` carries out one decision from
Python. Both step the robot by the same rules as a fleet's robots."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.core import episode as core
from arp_agent.core.episode import CHARGER_ENDS, EPISODE, LOG, OUTCOMES, RUNNING
from arp_agent.core.navigation import A1, A2, DEPLETED, REACHED, STEP_KINDS, route_lengths
from arp_agent.core.robots import ROBOT, begin_task, configure, inputs, restart, use_station
from arp_agent.core.routes import new_cache
from arp_agent.core.world_arrays import world_arrays
from arp_agent.policies.base import Method, Percept, RouteLengths
from arp_agent.records import EpisodeRecord
from arp_agent.world import Cell, World

LOG_STEPS = 1024
"""Steps an episode's log starts with room for (it doubles when full)."""


class StepResult(NamedTuple):
    """What one decision did: its ``kind`` (``move``; ``standby``, a2 at the station;
    ``stuck``, no known route), the obstacles found on the way (costing no step), and whether
    the robot ``charged`` at the station, ``reached`` D with charge left (a success) or ran out
    (``depleted``, a failure)."""

    kind: str
    bumps: int
    charged: bool
    reached: bool
    depleted: bool

    @property
    def terminated(self) -> bool:
        """Whether the episode is over."""
        return self.reached or self.depleted


class SingleRobot:
    """One robot in a :class:`World`: its record, what it knows, its route cache."""

    def __init__(self, world: World, agent: AgentConfig) -> None:
        size = world.size
        self.world = world
        self.config = agent
        self.arrays = world_arrays(
            size, world.obstacles, [(agent.apf, agent.planner)], [agent.fuzzy]
        )
        self.robots = np.zeros(1, ROBOT)
        home = (self.number(world.start), self.number(world.destination))
        configure(self.robots[0], agent, (*home, self.number(world.station)))
        self.robots[0]["instant_charge"] = True
        self.known_mask = np.zeros((1, size * size), np.bool_)
        """The obstacles the robot knows of, one column a cell."""
        self.cache = new_cache(size * size)
        self._cells = [(x, y) for x in range(size) for y in range(size)]
        self._log = np.zeros(1 + LOG_STEPS, LOG)
        self._episode = np.zeros(1, EPISODE)
        self.reset()

    def number(self, cell: Cell) -> int:
        """A cell's number."""
        return cell[0] * self.world.size + cell[1]

    # --- one decision at a time ------------------------------------------------------------

    def reset(self) -> None:
        """Back to the start, full, knowing no obstacle (or all of them, with full sensing)."""
        restart(self.robots[0], self.known_mask[0], self.arrays[0]["obstacle"], self.world.size)

    def step(self, action: int) -> StepResult:
        """Carry out one decision: 0 = a1 (go to D), 1 = a2 (go to the station)."""
        if action not in (A1, A2):
            raise ValueError(f'"action" must be 0 (a1) or 1 (a2), got {action!r}.')
        kind, ending, bumps, charged = core.step(
            self.robots[0], self.known_mask[0], self.arrays, self.cache, int(action)
        )
        reached, depleted = bool(ending & REACHED), bool(ending & DEPLETED)
        return StepResult(STEP_KINDS[kind], int(bumps), bool(charged), reached, depleted)

    @property
    def position(self) -> Cell:
        """The cell the robot stands on."""
        return self._cells[int(self.robots[0]["position"])]

    @property
    def level(self) -> float:
        """The battery level, %."""
        return float(self.robots[0]["level"])

    @property
    def known(self) -> frozenset[Cell]:
        """The obstacles the robot knows of."""
        return frozenset(self._cells[c] for c in np.flatnonzero(self.known_mask[0]).tolist())

    @property
    def destination(self) -> Cell:
        """D of the current task."""
        return self._cells[int(self.robots[0]["destination"])]

    @property
    def station(self) -> Cell:
        """The station the robot charges at."""
        return self._cells[int(self.robots[0]["station"])]

    def inputs(self) -> tuple[float, float, float]:
        """(BL, DRD, DRC): the three inputs of the paper's decision module (eq 10-11)."""
        bl, drd, drc = inputs(self.robots[0], self.world.size)
        return float(bl), float(drd), float(drc)

    def route_lengths(self) -> RouteLengths:
        """Moves along the routes to D and to the station from here (planned, and held from
        now), and from D on to the station, on the known map (None: unreachable)."""
        found = route_lengths(self.robots[0], self.known_mask[0], self.arrays, self.cache)
        return RouteLengths(*(None if k < 0 else int(k) for k in found))

    def percept(self, routes: bool = False) -> Percept:
        """Everything a policy may use for the next decision (route lengths if ``routes``)."""
        robot = self.robots[0]
        at_station = bool(robot["position"] == robot["station"])
        lengths = self.route_lengths() if routes else None
        return Percept(*self.inputs(), at_station, float(robot["drain"]), lengths)

    def assign(self, destination: Cell) -> None:
        """A new task from where the robot stands (a fleet's lifelong mode): D changes, eq 10-11
        measure from here, the obstacles found so far stay known."""
        if destination == self.position:
            raise ValueError(f'"destination" {destination} is the start: nothing to do.')
        robot = self.robots[0]
        begin_task(robot, self.number(destination), int(robot["station"]), self.world.size)

    def use_station(self, station: Cell) -> None:
        """Charge at ``station`` from now on (eq 11 measures from the start of the task)."""
        use_station(self.robots[0], self.number(station), self.world.size)

    # --- whole episodes ------------------------------------------------------------------

    def run_episode(self, policy: Method, max_steps: int, index: int) -> EpisodeRecord:
        """Episode ``index`` of ``policy``: from the start with a full battery, until D,
        depletion or ``max_steps``."""
        learner, table, _ = policy.arrays
        episode = self._episode
        episode[0]["max_steps"] = max_steps
        episode[0]["charger"] = CHARGER_ENDS.index(self.config.charger_ends)
        core.begin(self.robots, self.known_mask, self.arrays, learner, self._log, episode)
        while episode[0]["outcome"] == RUNNING:
            if episode[0]["steps"] == len(self._log) - 1:
                self._log = np.concatenate((self._log, np.zeros(len(self._log), LOG)))
            each = policy.draws_each
            if each:  # the loop takes uniforms until fewer than a decision's are left
                policy.draws.ensure(each)  # type: ignore[attr-defined]
                policy.draws.taken_elsewhere()  # type: ignore[attr-defined]
            state = (learner, table, policy.arrays[2], each)
            core.run_steps(
                self.robots, self.known_mask, self.arrays, self.cache, state, self._log, episode
            )
        return self._record(episode[0], index)

    def _record(self, episode: np.void, index: int) -> EpisodeRecord:
        steps = int(episode["steps"])
        rows = self._log[: steps + 1]
        actions = rows["action"][1:].tolist()
        return EpisodeRecord(
            episode=index,
            outcome=OUTCOMES[int(episode["outcome"])],  # type: ignore[arg-type]
            steps=steps,
            final_bl=float(rows["level"][-1]),
            a1=actions.count(0),
            a2=actions.count(1),
            total_reward=float(episode["reward"]),
            bumps=int(episode["bumps"]),
            charges=int(episode["charges"]),
            trajectory=[self._cells[c] for c in rows["cell"].tolist()],
            battery=rows["level"].tolist(),
            actions=actions,
        )
