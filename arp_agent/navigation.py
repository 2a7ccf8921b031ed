"""The navigation loop of Algorithm 1 for one robot, one decision at a time.

A :class:`Navigator` holds what one robot is: its position, battery, the obstacles it has
discovered and its two routes (to D and to the station). ``step(action)`` carries out one
decision: a1 follows the route to D, a2 the route to the station. A robot that finds an
obstacle in its next cell records it, does not move, replans both routes and tries again in the
same step: bumps are neither steps nor moves and drain nothing (the paper's step counts equal
its action counts). The fleet embeds this object per robot, unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

from arp_agent.battery import make_battery
from arp_agent.config import AgentConfig
from arp_agent.planner import Planner, Route
from arp_agent.world import Cell, World

A1, A2 = 0, 1
"""The two actions: a1 = go to D, a2 = go to the charging station."""

StepKind = Literal["move", "standby", "stuck", "blocked"]


def distance_ratio(current: float, initial: float) -> float:
    """Eq 10-11: ``min(100 * current / initial, 100)``; 0 when the initial distance is 0."""
    if initial == 0:
        return 0.0
    return min(100.0 * current / initial, 100.0)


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
    """Filled only when asked for (``percept(routes=True)``): planning them costs time."""


class Intent(NamedTuple):
    """Where a decision would take the robot, before anything moves (see ``Navigator.intend``)."""

    kind: StepKind
    """``move`` (to ``cell``), ``standby`` (a2 at the station) or ``stuck`` (no known route)."""
    target: Cell
    """D for a1, the station for a2."""
    cell: Cell | None
    """The next cell, for a move."""
    bumps: int
    """Obstacles discovered while finding ``cell`` (they cost no step)."""


class StepResult(NamedTuple):
    """What one decision did."""

    kind: StepKind
    """``move``; ``standby`` (a2 while at the station); ``stuck`` (no known route: stays);
    ``blocked`` (another robot held the next cell: stays)."""
    bumps: int
    """Obstacles discovered during this step."""
    charged: bool
    """Whether the robot arrived at the station and recharged there (with the navigator's own
    instant recharge; a fleet's station charges instead, see ``charge_on_arrival``)."""
    reached: bool
    """Whether the robot is now at D with charge left: a success."""
    depleted: bool
    """Whether the battery ran out during this step: a failure."""

    @property
    def terminated(self) -> bool:
        """Whether the episode is over."""
        return self.reached or self.depleted


# The results of most steps, built once: a fleet makes one per robot every tick.
_PLAIN: dict[StepKind, StepResult] = {
    kind: StepResult(kind, 0, False, False, False)
    for kind in ("move", "standby", "stuck", "blocked")
}


_MOVED, _STANDBY = _PLAIN["move"], _PLAIN["standby"]

# A named tuple's own constructor costs a Python call on top of the tuple; the robots make an
# intent and a percept every step, so they are built as the tuples they are.
_new_tuple = tuple.__new__


def plain_result(kind: StepKind, bumps: int) -> StepResult:
    """A step of ``kind`` with ``bumps`` that neither charged, reached D nor ran out."""
    return _PLAIN[kind] if bumps == 0 else StepResult(kind, bumps, False, False, False)


class Navigator:
    """One robot in a :class:`World`: Algorithm 1 with the decision taken from outside."""

    def __init__(
        self,
        world: World,
        config: AgentConfig,
        planner: Planner | None = None,
        charge_on_arrival: bool = True,
    ) -> None:
        self.home = world
        """The world of every episode's start; ``world`` changes with tasks (``assign``)."""
        self.config = config
        self.planner = planner or Planner(world.size, config.apf, config.planner)
        self.charge_on_arrival = charge_on_arrival
        """Fill up on reaching the station (the paper); a fleet leaves it to its stations."""
        self.battery = make_battery(config.battery)
        self.drain_per_step = config.battery.drain_per_step
        """The charge one move costs, % (read by every percept: a plain float is quicker to
        get than the config's)."""
        self.world = world
        self._ratios: dict[Cell, tuple[float, float]] = {}
        self._set_world(world)
        self.reset()

    def reset(self) -> None:
        """Back to the start, full, knowing no obstacle (or all of them, with full sensing)."""
        if self.world is not self.home:
            self._set_world(self.home)
        self.position: Cell = self.world.start
        self.battery.reset()
        full = self.config.sensing == "full"
        self.known: frozenset[Cell] = self.world.obstacles if full else frozenset()
        self._routes: dict[Cell, Route | None] = {}

    def _set_world(self, world: World) -> None:
        self.world = world
        self.initial_to_destination = math.dist(world.start, world.destination)
        """IDD of eq 10: from where the task began."""
        self.initial_to_station = math.dist(world.start, world.station)
        """IDC of eq 11."""
        self._ratios = {}  # eq 10-11 per cell, for this world's D, station and start
        self._routes = {}

    def assign(self, destination: Cell) -> None:
        """A new task from where the robot stands (a fleet's lifelong mode): D changes, eq 10-11
        measure from here, the obstacles found so far stay known."""
        world = self.world
        self._set_world(
            World(world.size, world.obstacles, self.position, destination, world.station)
        )

    def use_station(self, station: Cell) -> None:
        """Charge at ``station`` from now on (a fleet choosing among several): eq 11 measures
        from the start of the task."""
        world = self.world
        if station != world.station:
            routes = self._routes
            self._set_world(
                World(world.size, world.obstacles, world.start, world.destination, station)
            )
            # The route to D is still good; only the station's is new.
            if world.destination in routes:
                self._routes[world.destination] = routes[world.destination]

    # --- what the robot senses -------------------------------------------------------------

    def ratios(self) -> tuple[float, float]:
        """(DRD, DRC) of eq 10-11 at the current position."""
        return self.ratios_at(self.position)

    def ratios_at(self, cell: Cell) -> tuple[float, float]:
        """(DRD, DRC) of eq 10-11 at ``cell``, for this task."""
        found = self._ratios.get(cell)
        if found is None:
            to_d = math.dist(cell, self.world.destination)
            to_s = math.dist(cell, self.world.station)
            found = (
                distance_ratio(to_d, self.initial_to_destination),
                distance_ratio(to_s, self.initial_to_station),
            )
            self._ratios[cell] = found
        return found

    def inputs(self) -> tuple[float, float, float]:
        """(BL, DRD, DRC): the three inputs of the paper's decision module."""
        drd, drc = self._ratios.get(self.position) or self.ratios()
        return (self.battery.level, drd, drc)

    def percept(self, routes: bool = False) -> Percept:
        """Everything a policy may use for the next decision (route lengths if ``routes``)."""
        drd, drc = self._ratios.get(self.position) or self.ratios()
        return _new_tuple(
            Percept,
            (
                self.battery.level,
                drd,
                drc,
                self.position == self.world.station,
                self.drain_per_step,
                self.route_lengths() if routes else None,
            ),
        )

    def route_lengths(self) -> RouteLengths:
        """Lengths of the routes to D and to the station from here, and from D to the station."""
        to_d = self.route(self.world.destination)
        to_s = self.route(self.world.station)
        d_to_s = self.planner.plan(self.world.destination, self.world.station, self.known)
        return RouteLengths(
            to_destination=None if to_d is None else len(to_d),
            to_station=None if to_s is None else len(to_s),
            destination_to_station=None if d_to_s is None else len(d_to_s),
        )

    def route(self, target: Cell) -> Route | None:
        """The route to ``target`` the robot follows from here (planned when first needed)."""
        if target not in self._routes:
            self._routes[target] = self.planner.plan(self.position, target, self.known)
        return self._routes[target]

    # --- acting ----------------------------------------------------------------------------

    def step(self, action: int) -> StepResult:
        """Carry out one decision: 0 = a1 (go to D), 1 = a2 (go to the station).

        What :meth:`intend` then :meth:`commit` do, without calling them or building the
        intent between them (they share the same three helpers): the single robot's loop
        takes a hundred thousand steps in a reproduction.
        """
        target = self._target(action)
        if self.position == target:
            return _STANDBY
        route, bumps = self._route_ahead(target)
        if not route:
            return plain_result("stuck", bumps)
        return self._advance(target, route, bumps)

    def intend(self, action: int) -> Intent:
        """Find the next cell of a decision, learning the obstacles in the way (Algorithm 1).

        Nothing moves yet: a fleet settles who may enter which cell first, then calls
        :meth:`commit` or :meth:`hold`.
        """
        target = self._target(action)
        if self.position == target:
            # a2 at the station: the Discussion's standby. No move, no drain. (a1 at D cannot
            # happen: reaching D ends the episode, and a start on D is refused by World.)
            return _new_tuple(Intent, ("standby", target, None, 0))
        route, bumps = self._route_ahead(target)
        if not route:
            return _new_tuple(Intent, ("stuck", target, None, bumps))
        return _new_tuple(Intent, ("move", target, route[0], bumps))

    def _target(self, action: int) -> Cell:
        """D for a1, the station for a2."""
        if action == A1:
            return self.world.destination
        if action == A2:
            return self.world.station
        raise ValueError(f'"action" must be 0 (a1) or 1 (a2), got {action!r}.')

    def _route_ahead(self, target: Cell) -> tuple[Route | None, int]:
        """The route to ``target`` whose next cell is free (``None`` or empty when there is no
        known route), learning the obstacles in the way (Algorithm 1: record, replan, try
        again), and how many it found."""
        obstacles = self.world.obstacles
        bumps = 0
        while True:
            route = self._routes.get(target) or self.route(target)
            if not route or route[0] not in obstacles or route[0] in self.known:
                return route, bumps
            self._discover(route[0])
            bumps += 1

    def commit(self, intent: Intent) -> StepResult:
        """Carry out an intent from :meth:`intend` of this step: move, drain, arrive."""
        kind, target, cell, bumps = intent
        if kind != "move":
            return plain_result(kind, bumps)
        route = self._routes.get(target) or self.route(target)
        if not route or route[0] != cell:
            raise RuntimeError(f"stale intent {intent}: the robot is at {self.position}.")
        return self._advance(target, route, bumps)

    def _advance(self, target: Cell, route: Route, bumps: int) -> StepResult:
        """Move to the next cell of ``route`` (towards ``target``), drain, arrive."""
        self.position = position = route.pop(0)
        # Only the route being followed stays valid; the other is replanned from here when chosen.
        self._routes = {target: route}
        battery = self.battery
        battery.drain()
        if battery.depleted:
            return StepResult("move", bumps, charged=False, reached=False, depleted=True)
        world = self.world
        charged = self.charge_on_arrival and position == world.station
        if charged:
            battery.recharge()
        reached = position == world.destination
        if not (charged or reached):
            return _MOVED if bumps == 0 else plain_result("move", bumps)
        return StepResult("move", bumps, charged=charged, reached=reached, depleted=False)

    def hold(self, intent: Intent) -> StepResult:
        """The robot may not enter its next cell this step (another robot): it stays put."""
        return plain_result("blocked", intent.bumps)

    def detour(self, target: Cell, avoid: Cell) -> bool:
        """Replan the route to ``target`` around ``avoid`` (a cell another robot holds), as if
        it were an obstacle this once; the robot does not learn it as one. False, and the
        route unchanged, when no route avoids it."""
        if avoid == target:
            return False
        route = self.planner.plan(self.position, target, self.known | {avoid})
        if not route:
            return False
        self._routes[target] = route
        return True

    def _discover(self, cell: Cell) -> None:
        """Algorithm 1: record the obstacle and update both routes."""
        self.known = self.known | {cell}
        self._routes.clear()
