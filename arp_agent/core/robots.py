"""A robot as a record (:data:`ROBOT`): where it is, its task, its battery, what it knows and
the routes it holds; a single robot is one row, a fleet one row a robot. Cells are numbers,
``x * size + y``; a robot's known obstacles are its row of a boolean ``known`` array, which
``map`` numbers for the route cache. Slot 0 holds the route to D, slot 1 the one to the
station (slot 0 too when the station is on D)."""

from __future__ import annotations

import math

import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.core.jit import jit
from arp_agent.core.planner import grid_size
from arp_agent.core.record import record
from arp_agent.core.routes import ALL_KNOWN, NOTHING_KNOWN

NOT_HELD, NO_ROUTE, HELD_ROUTE = 0, 1, 2
"""A route slot: none since the robot last moved off it or learnt an obstacle; planned, and
there is no route; a route."""

ROBOT = record(
    (np.int64, "position destination station start moves map planner rules"),
    (np.int64, "home home_destination home_station"),
    (np.float64, "level charged drain capacity initial_to_destination initial_to_station"),
    (np.float64, "penalty bonus"),
    (np.bool_, "instant_charge full_sensing reward_before reward_weighted"),
    (np.float64, "prior", (3,)),
    (np.int64, "route_state route_map route_origin route_avoid route_step route_length", (2,)),
    (np.int64, "route_offset route_wrap", (2,)),
)
"""One robot. ``start``: where its current task began (eq 10-11 measure from there);
``moves``: moves since its last charge, which left it at ``charged`` (the battery is
``charged - drain * moves``, at least 0); ``initial_to_*``: IDD and IDC of eq 10-11;
``planner`` and ``rules``: its rows of the world's planners and rule bases; ``penalty`` and
``bonus``: what a step adds to eq 12 when the battery runs out or D is reached;
``instant_charge``: full on arriving at its station (the single robot's station; a fleet's
stations charge through SimPy); ``full_sensing``: it knows the map from the start (else it
learns obstacles by bumping into them); ``home*``: where every episode starts, its D and its
station; ``reward_before``: eq 12 on ``prior``, the inputs where its last decision was taken
(else on those after the move); ``reward_weighted``: eq 12 by memberships (else by the
strongest sets)."""


@jit
def distance(cell: int, other: int, size: int) -> float:
    """The straight-line distance between two cells (``math.dist``, correctly rounded)."""
    dx, dy = cell // size - other // size, cell % size - other % size
    return math.sqrt(float(dx * dx + dy * dy))


@jit
def drop_routes(robot: np.void) -> None:
    """Forget both routes (a new obstacle, a new task)."""
    robot["route_state"][0] = robot["route_state"][1] = NOT_HELD


@jit
def begin_task(robot: np.void, destination: int, station: int, size: int) -> None:
    """A task from where the robot stands to ``destination``, charging at ``station``: eq
    10-11 measure from here, and both routes are planned anew."""
    robot["start"], robot["destination"], robot["station"] = robot["position"], destination, station
    robot["initial_to_destination"] = distance(robot["position"], destination, size)
    robot["initial_to_station"] = distance(robot["position"], station, size)
    drop_routes(robot)


@jit
def use_station(robot: np.void, station: int, size: int) -> None:
    """Charge at ``station`` from now on: eq 11 measures from the start of the task, and the
    route there is planned anew (the route to D stays)."""
    if station != robot["station"]:
        robot["station"] = station
        robot["initial_to_station"] = distance(robot["start"], station, size)
        robot["route_state"][1] = NOT_HELD


@jit
def drain(robot: np.void) -> None:
    """One move's energy: BL = charged - drain * moves, at least 0 (recomputed from the move
    count, so it carries no accumulated rounding: after 14 moves from full it is exactly
    ``100 - 14 * 1.8245``)."""
    robot["moves"] += 1
    level = robot["charged"] - robot["drain"] * robot["moves"]
    robot["level"] = 0.0 if level < 0.0 else level


@jit
def charge_to(robot: np.void, level: float) -> None:
    """The battery at ``level``, as a charger left it (the count of moves starts again)."""
    if not 0.0 <= level <= robot["capacity"]:
        raise ValueError("a charge must be between 0 and the battery's capacity")
    robot["moves"] = 0
    robot["charged"] = robot["level"] = level


@jit
def distance_ratio(current: float, initial: float) -> float:
    """Eq 10-11: ``min(100 * current / initial, 100)``; 0 when the initial distance is 0."""
    if initial == 0:
        return 0.0
    ratio = 100.0 * current / initial
    return 100.0 if 100.0 < ratio else ratio


@jit
def inputs(robot: np.void, size: int) -> tuple[float, float, float]:
    """``(BL, DRD, DRC)``: the paper's three inputs (eq 10-11) where the robot stands."""
    here = robot["position"]
    drd = distance_ratio(
        distance(here, robot["destination"], size), robot["initial_to_destination"]
    )
    drc = distance_ratio(distance(here, robot["station"], size), robot["initial_to_station"])
    return robot["level"], drd, drc


@jit
def restart(robot: np.void, known: np.ndarray, obstacles: np.ndarray, size: int) -> None:
    """Back to the start of an episode: home with a full battery, its first task, knowing no
    obstacle, or with full sensing all of them (``obstacles``, the true map's mask)."""
    robot["position"] = robot["home"]
    robot["moves"] = 0
    robot["level"] = robot["charged"] = robot["capacity"]
    if robot["full_sensing"]:
        known[:] = obstacles
        robot["map"] = ALL_KNOWN
    else:
        known[:] = False
        robot["map"] = NOTHING_KNOWN
    begin_task(robot, robot["home_destination"], robot["home_station"], size)


def configure(robot: np.void, agent: AgentConfig, home: tuple[int, int, int]) -> None:
    """Set a robot's fixed fields from its agent config and its home ``(start, D, station)``
    (its planner and rule base rows, and whether it charges on arrival, are the caller's)."""
    battery, reward = agent.battery, agent.reward
    robot["capacity"], robot["drain"] = battery.capacity, battery.drain_per_step
    robot["penalty"], robot["bonus"] = reward.depleted, reward.reached
    robot["full_sensing"] = agent.sensing == "full"
    robot["reward_before"] = reward.state == "before"
    robot["reward_weighted"] = reward.sets == "weighted"
    robot["home"], robot["home_destination"], robot["home_station"] = home


@jit
def restart_all(robots: np.ndarray, known: np.ndarray, world: tuple) -> None:
    """:func:`restart` every robot of ``robots`` on ``world``."""
    obstacles, size = world[0]["obstacle"], grid_size(world)
    for i in range(robots.size):
        restart(robots[i], known[i], obstacles, size)


@jit
def charge_robot(robots: np.ndarray, i: int, level: float) -> None:
    """:func:`charge_to` robot ``i``."""
    charge_to(robots[i], level)


@jit
def charge_robots(robots: np.ndarray, rows: np.ndarray, levels: np.ndarray) -> None:
    """:func:`charge_to` each robot of ``rows`` to its level of ``levels``."""
    for k in range(rows.size):
        charge_to(robots[rows[k]], levels[k])


@jit
def assign_task(robots: np.ndarray, i: int, destination: int, station: int, size: int) -> None:
    """Robot ``i``'s next task, from where it stands to ``destination``, charging at
    ``station`` (a fleet's lifelong mode): the obstacles found so far stay known."""
    begin_task(robots[i], destination, station, size)
