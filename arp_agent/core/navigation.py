"""Algorithm 1, one decision at a time: a1 follows the route to D, a2 the route to the station.

:func:`intend` finds a decision's next cell: an obstacle found there is recorded, both routes
are replanned and the robot tries again in the same step (a bump is no step and drains
nothing). Nothing moves yet, so a fleet can settle its conflicts; :func:`advance` moves.
"""

from __future__ import annotations

import numpy as np

from arp_agent.core.jit import jit
from arp_agent.core.planner import grid_size
from arp_agent.core.robots import HELD_ROUTE, NO_ROUTE, NOT_HELD, drain, drop_routes, inputs
from arp_agent.core.routes import Cache, grown_map, planned, valid

A1, A2 = 0, 1
"""The two actions: a1 = go to D, a2 = go to the charging station."""
MOVE, STANDBY, STUCK, BLOCKED = 0, 1, 2, 3
"""What a decision does: move to its next cell; stand by (a2 at the station: no move, no
drain); stay stuck (no known route); stay blocked (another robot holds the next cell)."""
STEP_KINDS: tuple[str, ...] = ("move", "standby", "stuck", "blocked")
"""The names of :data:`MOVE` to :data:`BLOCKED`."""
REACHED, DEPLETED, ARRIVES = 1, 2, 4
"""Bits of what a move ended in: at D with charge left; out of charge; at its station with
charge left."""


@jit
def target_of(robot: np.void, action: int) -> tuple[int, int]:
    """The cell a decision heads for (D for a1, the station for a2) and its route slot."""
    if action == A1:
        return robot["destination"], 0
    station = robot["station"]
    return station, 0 if station == robot["destination"] else 1


@jit
def slot_target(robot: np.void, slot: int) -> int:
    """The cell the route in ``slot`` goes to: D (slot 0), or the station (slot 1)."""
    return robot["destination"] if slot == 0 else robot["station"]


@jit
def _hold(robot: np.void, slot: int, plan: tuple, found: tuple) -> None:
    """Robot holds in ``slot`` the route ``found`` = (length, offset, wrap) of ``plan`` =
    (map, origin, avoid)."""
    length, offset, wrap = found
    robot["route_state"][slot] = NO_ROUTE if length < 0 else HELD_ROUTE
    robot["route_map"][slot], robot["route_origin"][slot], robot["route_avoid"][slot] = plan
    robot["route_step"][slot], robot["route_length"][slot] = 0, length
    robot["route_offset"][slot], robot["route_wrap"][slot] = offset, wrap


@jit
def take_route(robot: np.void, known: np.ndarray, world: tuple, cache: Cache, slot: int) -> None:
    """Robot plans the route of ``slot`` from where it stands, on the map it knows, and
    holds it (unless it holds one already)."""
    if robot["route_state"][slot] != NOT_HELD:
        return
    target = slot_target(robot, slot)
    here, known_map = robot["position"], robot["map"]
    found = planned(cache, world, known, (known_map, robot["planner"], here, target), -1)
    _hold(robot, slot, (known_map, here, -1), found)


@jit
def route_cell(robot: np.void, known: np.ndarray, world: tuple, cache: Cache, slot: int) -> int:
    """The next cell of the route robot holds in ``slot`` (planned again, the same route, if
    the cache's ring has overwritten it)."""
    offset, wrap, length = (
        robot["route_offset"][slot],
        robot["route_wrap"][slot],
        robot["route_length"][slot],
    )
    if not valid(cache[3], offset, wrap, length):
        target = slot_target(robot, slot)
        key = (robot["route_map"][slot], robot["planner"], robot["route_origin"][slot], target)
        _, offset, wrap = planned(cache, world, known, key, robot["route_avoid"][slot])
        robot["route_offset"][slot], robot["route_wrap"][slot] = offset, wrap
    return cache[2][offset + robot["route_step"][slot]]


@jit
def discover(robot: np.void, known: np.ndarray, cache: Cache, cell: int) -> None:
    """Algorithm 1: record the obstacle at ``cell`` and replan both routes."""
    known[cell] = True
    robot["map"] = grown_map(cache, robot["map"], cell)
    drop_routes(robot)


@jit
def intend(
    robot: np.void, known: np.ndarray, world: tuple, cache: Cache, action: int
) -> tuple[int, int, int]:
    """Where ``action`` would take the robot: ``(kind, cell, bumps)``, the next cell for a
    :data:`MOVE` (else -1) and the obstacles found on the way (learnt, and costing no step).
    A robot whose reward is on the state before the move keeps its inputs here (``prior``)."""
    if robot["reward_before"]:
        robot["prior"][0], robot["prior"][1], robot["prior"][2] = inputs(robot, grid_size(world))
    target, slot = target_of(robot, action)
    if robot["position"] == target:
        return STANDBY, -1, 0  # a2 at the station (a1 at D cannot be: reaching D ends)
    cells = world[0]  # (the world is cells, planners, repulsion, distance, sets)
    bumps = 0
    while True:
        take_route(robot, known, world, cache, slot)
        state = robot["route_state"][slot]
        if state == NO_ROUTE or robot["route_step"][slot] == robot["route_length"][slot]:
            return STUCK, -1, bumps
        cell = route_cell(robot, known, world, cache, slot)
        if not cells[cell]["obstacle"] or known[cell]:
            return MOVE, cell, bumps
        discover(robot, known, cache, cell)
        bumps += 1


@jit
def advance(robot: np.void, slot: int, cell: int) -> int:
    """Move into ``cell``, the next of the route in ``slot`` (only that route stays held),
    and drain: what the move ended in (:data:`REACHED`, :data:`DEPLETED`, :data:`ARRIVES`)."""
    robot["position"] = cell
    robot["route_step"][slot] += 1
    robot["route_state"][1 - slot] = NOT_HELD
    drain(robot)
    if robot["level"] <= 0.0:
        return DEPLETED
    ending = 0
    if cell == robot["destination"]:
        ending |= REACHED
    if cell == robot["station"]:
        ending |= ARRIVES
    return ending


@jit
def detour(
    robot: np.void, known: np.ndarray, world: tuple, cache: Cache, slot: int, avoid: int
) -> None:
    """Replan the route in ``slot`` around ``avoid`` (a cell another robot holds), as if it
    were an obstacle this once; the robot does not learn it as one. Where no route avoids it
    (or it is the target), the route stays."""
    target = slot_target(robot, slot)
    if avoid == target:
        return
    around = grown_map(cache, robot["map"], avoid)
    here = robot["position"]
    found = planned(cache, world, known, (around, robot["planner"], here, target), avoid)
    if found[0] > 0:
        _hold(robot, slot, (around, here, avoid), found)


@jit
def route_lengths(
    robot: np.void, known: np.ndarray, world: tuple, cache: Cache
) -> tuple[int, int, int]:
    """Moves along the routes the robot would follow now (-1: no route): to D, to its
    station (both held from now, as if followed), and from D on to the station (the reserve
    a robot wants left after its task)."""
    lengths = [0, 0]
    for k in range(2):
        slot = target_of(robot, k)[1]  # (k = 0: a1's route, 1: a2's)
        take_route(robot, known, world, cache, slot)
        if robot["route_state"][slot] == NO_ROUTE:
            lengths[k] = -1
        else:
            lengths[k] = robot["route_length"][slot] - robot["route_step"][slot]
    key = (robot["map"], robot["planner"], robot["destination"], robot["station"])
    return lengths[0], lengths[1], planned(cache, world, known, key, -1)[0]
