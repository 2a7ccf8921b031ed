"""The fleet env's step, compiled, over arrays of every robot (:class:`fleet.fleet_core.FleetCore`
keeps them): each robot's next cell, who may move where, the moves, and what each robot sees.

:func:`intents` is ``Navigator.intend`` for every live robot, its routes from a hash table of
planned routes, or planned here by :func:`arp_agent.compiled_planner.plan` when the table has
not got them, on obstacle maps it numbers itself as robots find obstacles (:func:`_grown`),
and chooses the stations robots head for (:func:`_choose_station`); it stops for Python at
what it cannot do alone (a route the compiled walk leaves to Python, a table with no room
left). :func:`route_lengths` is ``Navigator.route_lengths`` for the infos.
:func:`conflicts` is :func:`fleet.conflicts.grant_moves`, the standoff rule and detours of
``FleetEnv._wait_or_detour`` and ``Navigator._advance`` on cell numbers; :func:`act` runs the
two. :func:`outputs` is eq 10-12 and the observation rows.
Each gives the Python code's answers, robot for robot and bit for bit: the floats are the
same operations in the same order (without ``fastmath``, numba neither reassociates nor fuses
them), and ``math.dist`` of two cells is the correctly rounded square root computed here.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from arp_agent.compiled_loop import paper_reward
from arp_agent.compiled_planner import DEAR_FIELD, NEAR_TIE, UNREACHABLE, plan

Table = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""The hash table's keys and values, the route pool, ``meta``, and the maps' lineage: each
map the kernel numbers, the map it grew from and the obstacle added (one row a map)."""
Plans = tuple[np.ndarray, np.ndarray, np.ndarray, float]
"""The compiled planner's arrays: the neighbours (walk's, search's), distances, repulsion, -xi."""
Stations = tuple[np.ndarray, np.ndarray, np.ndarray]
"""The stations' cells, each station's distance by route from every cell (``inf`` where it
cannot be reached), and each station's load for the choice (its robots charging or queued
with ``least_queued``; zeros for the nearest)."""

# Columns of the robots' table (int64, one row per robot of the fleet).
POS, DEST, STATION, START, STATION_K, HEADING, BLOCKED, SESSION, MAP, MOVES, PLANNER, RULES = range(
    12
)
HELD, AT, END = 12, 14, 16
"""Two columns each, the route to D then the route to the station: whether the robot holds
one (:data:`NOT_HELD`, :data:`NO_ROUTE` for None, :data:`ROUTE`), and where its rest starts
and ends in the robot's row of the route table (``2 * robot + slot``). Routes are a
navigator's by cell: with D on the station cell both actions follow the first slot's."""
COLUMNS = 18
NOT_HELD, NO_ROUTE, ROUTE = 0, 1, 2

# Columns of the robots' floats (float64).
LEVEL, CHARGED, DRAIN, CAPACITY, IDD, IDC, PENALTY, BONUS = range(8)
FLOAT_COLUMNS = 8

# Columns of a step's table (int64, one row per live robot, in the env's order).
ACTION, NEED, KIND, CELL, SLOT, BUMPS, LEAVES, GRANTED, DETOUR, RESULT, ENDING = range(11)
LIVE, ORDER, BUSY, WHERE, AT_STATION, CHOSE = 11, 12, 13, 14, 15, 16
"""The robot's row; the step's order of the requests (a permutation of the step's rows);
whether it has anything to settle after the tick (a visit, or its episode ended); where it
stands after the moves, and whether that is its station; whether it chose a station."""
STEP_COLUMNS = 17

# Bits of a cell's flags.
OBSTACLE, SHARED = 1, 2

# Slots of ``meta`` (int64): the cells used in the route pool, the keys in the hash table,
# the planner's settings (where the kernel plans: one planner for every robot), and the
# obstacle maps numbered (by Python or here).
POOLED, TAKEN, CAN_PLAN, METHOD, FIELD_WORK, SIZE, MAPS = range(7)
META_SLOTS = 7

# What a robot needs of Python in ``NEED`` (0: nothing, its intent is there).
PENDING, DISCOVER, ROUTE_MISSING = -1, 2, 3
# Intents (``KIND``) and results (``RESULT``), as the navigator's kinds.
MOVE, STANDBY, STUCK, BLOCKED_STEP, STANDING = range(5)
"""``STANDING``: at its station choosing a2, no intent (it stays, a standby step)."""
# ``ENDING`` bits.
REACHED, DEPLETED, ARRIVES = 1, 2, 4

A1 = 0
PATIENCE = 2
"""As :data:`fleet.env.PATIENCE` (the tests check them equal)."""


EMPTY = -1
"""A free slot of a hash table (keys are >= 0)."""
MISSING = -2
"""What :func:`lookup` gives for a key not in the table."""


@numba.njit(cache=True)
def _slot(keys: np.ndarray, key: int) -> int:
    """Where ``key`` is in ``keys`` (a power of two long), or the free slot it would take."""
    mask = keys.size - 1
    at = (np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(40)
    at = np.int64(at) & mask
    while keys[at] != key and keys[at] != EMPTY:
        at = (at + 1) & mask
    return at


@numba.njit(cache=True)
def lookup(keys: np.ndarray, values: np.ndarray, key: int) -> int:
    """The value of ``key`` in the hash table (``keys``, ``values``), or :data:`MISSING`."""
    at = _slot(keys, key)
    return values[at] if keys[at] == key else MISSING


@numba.njit(cache=True)
def store(keys: np.ndarray, values: np.ndarray, key: int, value: int) -> bool:
    """Set ``key`` to ``value``; whether it was new (the caller grows a table half full:
    :func:`regrown`)."""
    at = _slot(keys, key)
    new = keys[at] == EMPTY
    keys[at], values[at] = key, value
    return new


@numba.njit(cache=True)
def regrown(keys: np.ndarray, values: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The table's entries in a table of ``size`` slots (a power of two)."""
    grown_keys = np.full(size, EMPTY, np.int64)
    grown_values = np.zeros(size, np.int64)
    for k in range(keys.size):
        if keys[k] != EMPTY:
            at = _slot(grown_keys, keys[k])
            grown_keys[at], grown_values[at] = keys[k], values[k]
    return grown_keys, grown_values


@numba.njit(cache=True)
def route_key(robots: np.ndarray, i: int, target: int, planners: int, cells: int) -> int:
    """The hash table's key of robot ``i``'s plan from where it stands to ``target`` on the
    map it knows, with its planner (even)."""
    return plan_key(robots[i], robots[i, POS], target, planners, cells)


@numba.njit(cache=True)
def plan_key(row: np.ndarray, start: int, target: int, planners: int, cells: int) -> int:
    """The hash table's key of the plan from ``start`` to ``target`` on the map the robot of
    ``row`` knows, with its planner (even)."""
    return 2 * ((((row[MAP] * planners + row[PLANNER]) * cells + start) * cells) + target)


@numba.njit(cache=True)
def map_key(known: int, cell: int, cells: int) -> int:
    """The hash table's key of map ``known`` with one more obstacle, ``cell`` (odd: the route
    keys are even)."""
    return 2 * (known * cells + cell) + 1


@numba.njit(cache=True)
def _grown(table: Table, known: int, cell: int, cells: int) -> int:
    """The number of map ``known`` with obstacle ``cell`` added: the hash table's, or a new
    one, numbered here and kept with its lineage (Python makes its set when it needs it);
    :data:`MISSING` where there is no room left (Python makes room, then numbers it). A map
    reached by two ways may have two numbers: the routes planned on them are the same."""
    keys, values, _, meta, lineage = table
    key = map_key(known, cell, cells)
    grown = lookup(keys, values, key)
    if grown != MISSING:
        return grown
    number = meta[MAPS]
    if number >= lineage.shape[0] or 2 * (meta[TAKEN] + 1) > keys.size:
        return MISSING
    lineage[number, 0], lineage[number, 1] = known, cell
    meta[MAPS] = number + 1
    meta[TAKEN] += store(keys, values, key, number)
    return number


@numba.njit(cache=True)
def _planned(
    start: int,
    target: int,
    key: int,
    obstacles: np.ndarray,
    table: Table,
    planner: Plans,
    width: int,
) -> int:
    """The planner's route from ``start`` to ``target`` avoiding ``obstacles``
    (:func:`arp_agent.compiled_planner.plan`), kept in the pool and the hash table under
    ``key``, as the table keeps it; :data:`MISSING` where Python must plan it (several
    planners, a near tie, a dear field, a route wider than ``width``, or no room left)."""
    keys, values, pool, meta, _ = table
    if not meta[CAN_PLAN]:
        return MISSING
    grid, distance, repulsion, minus_xi = planner
    cells = obstacles.size
    out = np.empty(cells, np.int64)
    length = plan(
        start,
        target,
        meta[METHOD],
        meta[SIZE],
        obstacles,
        grid[0],
        grid[1],
        minus_xi,
        distance,
        repulsion,
        np.zeros(0),
        meta[FIELD_WORK],
        out,
    )
    if length == UNREACHABLE:
        found = -1
    elif length == NEAR_TIE or length == DEAR_FIELD or length > width:
        return MISSING
    else:
        at = meta[POOLED]
        if at + length > pool.size or 2 * (meta[TAKEN] + 1) > keys.size:
            return MISSING  # (Python makes room)
        pool[at : at + length] = out[:length]
        meta[POOLED] = at + length
        found = at * (cells + 1) + length
    meta[TAKEN] += store(keys, values, key, found)
    return found


@numba.njit(cache=True)
def _choose_station(row: np.ndarray, real: np.ndarray, stations: Stations, size: int) -> None:
    """``FleetEnv._choose_station``: the station nearest by route from where the robot
    stands, or with loads the least loaded (ties: the nearest, then the first), which it
    heads for; a station other than its own measures eq 11 from the start of the task, and
    its route there is planned anew (``Navigator.use_station``)."""
    cells, distance, loads = stations
    here = row[POS]
    best = 0
    for k in range(1, cells.size):
        if loads[k] < loads[best] or (
            loads[k] == loads[best] and distance[k, here] < distance[best, here]
        ):
            best = k
    row[HEADING], row[STATION_K] = 1, best
    if cells[best] != row[STATION]:
        row[STATION] = cells[best]
        real[IDC] = _dist(row[START], row[STATION], size)
        row[HELD + 1] = NOT_HELD


@numba.njit(cache=True)
def _hold(
    routes: np.ndarray, row: np.ndarray, i: int, slot: int, pool: np.ndarray, found: int, cells: int
) -> None:
    """Robot ``i`` (its ``row``) holds the route the table gives as ``found`` (not None)."""
    at, length = found // (cells + 1), found % (cells + 1)
    routes[2 * i + slot, :length] = pool[at : at + length]
    row[HELD + slot], row[AT + slot], row[END + slot] = ROUTE, 0, length


@numba.njit(cache=True)
def intents(
    robots: np.ndarray,
    routes: np.ndarray,
    flags: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
    floats: np.ndarray,
    stations: Stations,
    step: np.ndarray,
) -> int:
    """Each live robot's intent from its ``ACTION``, for the rows whose ``NEED`` is not 0;
    how many rows now need Python (their ``NEED`` says what, ``CELL`` the cell for
    :data:`DISCOVER`). A robot choosing a1 stops heading for a station, one at its station
    choosing a1 ``LEAVES`` once it moves, one choosing a2 while not heading for a station
    chooses one (:func:`_choose_station`). The hash table (:func:`lookup`) holds routes by
    :func:`route_key` (``at * (cells + 1) + length`` in ``pool``, or -1 for None) and each
    map's number with one more obstacle by :func:`map_key`."""
    meta = table[3]
    cells = flags.size
    needs = 0
    for j in range(step.shape[0]):
        if step[j, NEED] == 0:
            continue
        i = step[j, LIVE]
        row = robots[i]
        action = step[j, ACTION]
        step[j, NEED] = 0
        step[j, CELL] = -1
        if row[SESSION]:
            if action != A1:
                step[j, KIND] = STANDING
                continue
            step[j, LEAVES] = 1
        if action == A1:
            row[HEADING] = 0
            slot, target = 0, row[DEST]
        else:
            if not row[HEADING]:
                _choose_station(row, floats[i], stations, meta[SIZE])
                step[j, CHOSE] = 1
            target = row[STATION]
            slot = 0 if target == row[DEST] else 1  # (D on the station: one route, as a dict)
        step[j, SLOT] = slot
        if row[POS] == target:
            step[j, KIND] = STANDBY
            continue
        while True:
            held = row[HELD + slot]
            if held == NOT_HELD:
                if not _take_route(
                    robots, i, slot, target, routes, known, table, planner, planners
                ):
                    step[j, NEED] = ROUTE_MISSING  # (a route the walk leaves to Python, or no room)
                    needs += 1
                    break
                continue
            if held == NO_ROUTE or row[AT + slot] == row[END + slot]:
                step[j, KIND] = STUCK
                break
            cell = routes[2 * i + slot, row[AT + slot]]
            if flags[cell] & OBSTACLE and not known[i, cell]:  # Algorithm 1: record, plan again
                grown = _grown(table, row[MAP], cell, cells)
                if grown == MISSING:  # (no room left: Python makes it)
                    step[j, NEED] = DISCOVER
                    step[j, CELL] = cell
                    needs += 1
                    break
                row[MAP] = grown
                known[i, cell] = True
                row[HELD], row[HELD + 1] = NOT_HELD, NOT_HELD
                step[j, BUMPS] += 1
                continue
            step[j, KIND] = MOVE
            step[j, CELL] = cell
            break
    return needs


@numba.njit(cache=True)
def conflicts(
    robots: np.ndarray,
    floats: np.ndarray,
    routes: np.ndarray,
    flags: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
    step: np.ndarray,
) -> int:
    """Grant the moves in ``order`` as :func:`fleet.conflicts.grant_moves` does; count each
    refused robot's standoff ticks and mark ``DETOUR`` at :data:`PATIENCE`, as
    ``FleetEnv._wait_or_detour`` does; make the granted moves as ``Navigator._advance``
    does (the route's next cell, one drain); fill ``RESULT``, ``ENDING`` and ``BUSY``. A
    detour whose map or route the hash table has not got is left to Python: how many."""
    m = step.shape[0]
    cells = flags.size
    live = step[:, LIVE]
    occupant = np.full(cells, -1, np.int64)
    for j in range(m):
        here = robots[live[j], POS]
        if not flags[here] & SHARED:
            occupant[here] = j
    waiting = np.empty(m, np.int64)
    count = 0
    for k in range(m):
        j = step[k, ORDER]
        step[j, GRANTED] = 0
        if step[j, KIND] == MOVE:
            waiting[count] = j
            count += 1
    crossings = set()
    crossings.add(np.int64(-1))  # (types the set)
    progress = m > 1  # (a lone robot has nobody to run into: its move is granted)
    if not progress:
        for k in range(count):
            step[waiting[k], GRANTED] = 1
    while progress and count:
        progress = False
        still = 0
        for k in range(count):
            j = waiting[k]
            cell, here = step[j, CELL], robots[live[j], POS]
            into_shared = flags[cell] & SHARED
            if into_shared or occupant[cell] < 0:
                holds = occupant[here] == j
                if not holds and cell * cells + here in crossings:
                    waiting[still] = j
                    still += 1
                    continue
                step[j, GRANTED] = 1
                crossings.add(here * cells + cell)
                progress = True
                if holds:
                    occupant[here] = -1
                if not into_shared:
                    occupant[cell] = j
            else:
                waiting[still] = j
                still += 1
        count = still
    # Who stands where (every live robot, several on a shared cell), for the standoffs.
    first = np.full(cells, -1, np.int64)
    after = np.full(m, -1, np.int64)
    for j in range(m - 1, -1, -1):
        here = robots[live[j], POS]
        after[j] = first[here]
        first[here] = j
    detours = 0
    for j in range(m):
        i = live[j]
        row = robots[i]
        kind = step[j, KIND]
        step[j, DETOUR] = 0
        step[j, ENDING] = 0
        step[j, RESULT] = kind
        if kind == STANDING:
            step[j, RESULT] = STANDBY
        elif kind != MOVE or step[j, GRANTED]:
            row[BLOCKED] = 0
            if kind == MOVE:
                _advance(i, row, floats[i], step[j])
        else:
            step[j, RESULT] = BLOCKED_STEP
            cell, facing = step[j, CELL], False
            k = first[cell]
            while k >= 0:
                if step[k, KIND] == MOVE and step[k, CELL] == row[POS]:
                    facing = True
                    break
                k = after[k]
            row[BLOCKED] = row[BLOCKED] + 1 if facing else 0
            if row[BLOCKED] >= PATIENCE:
                row[BLOCKED] = 0
                if not _detour(robots, i, step[j], routes, known, table, planner, planners):
                    step[j, DETOUR] = 1
                    detours += 1
        step[j, BUSY] = row[SESSION] or step[j, ENDING] & (REACHED | DEPLETED) != 0
        step[j, WHERE], step[j, AT_STATION] = row[POS], row[POS] == row[STATION]
    return detours


@numba.njit(cache=True)
def _detour(
    robots: np.ndarray,
    i: int,
    step: np.ndarray,
    routes: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
) -> bool:
    """``Navigator.detour`` of robot ``i`` around the cell it wants: the route on its map
    with that cell added (numbered here if new: :func:`_grown`), from the hash table or
    planned here; False if there is no room to number that map, or the route is Python's to
    plan."""
    keys, values, pool, _, _ = table
    row = robots[i]
    cells = known.shape[1]
    slot, avoid = step[SLOT], step[CELL]
    target = row[STATION] if slot else row[DEST]
    if avoid == target:
        return True  # (no detour into the cell it goes to)
    around = _grown(table, row[MAP], avoid, cells)
    if around == MISSING:
        return False
    mine = row[MAP]
    row[MAP] = around  # (for the key only: the robot does not learn the cell)
    key = route_key(robots, i, target, planners, cells)
    row[MAP] = mine
    found = lookup(keys, values, key)
    if found == MISSING:
        was = known[i, avoid]
        known[i, avoid] = True
        found = _planned(row[POS], target, key, known[i], table, planner, routes.shape[1])
        known[i, avoid] = was
        if found == MISSING:
            return False
    if found >= 0 and found % (cells + 1):  # (None, or empty: the route stays)
        _hold(routes, row, i, slot, pool, found, cells)
    return True


@numba.njit(cache=True)
def act(
    robots: np.ndarray,
    floats: np.ndarray,
    routes: np.ndarray,
    flags: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
    stations: Stations,
    step: np.ndarray,
    first: bool,
) -> int:
    """:func:`intents`, then, once no robot needs Python, :func:`conflicts`: how many rows
    need Python, for an intent (``NEED``) or, after the moves, a detour (``DETOUR``, as a
    negative count); 0 once all is done. ``first``: the step's first call (its rows start
    afresh). ``table``: the hash table's keys and values, the route pool and ``meta``;
    ``planner``: each cell's neighbours in the walk's order then in the search's, and the
    field's distance table, repulsion and ``-xi`` (``PlannerArrays``')."""
    if first:
        for j in range(step.shape[0]):
            step[j, NEED], step[j, BUMPS], step[j, LEAVES], step[j, CHOSE] = PENDING, 0, 0, 0
    needs = intents(robots, routes, flags, known, table, planner, planners, floats, stations, step)
    if needs:
        return needs
    return -conflicts(robots, floats, routes, flags, known, table, planner, planners, step)


@numba.njit(cache=True)
def route_lengths(
    robots: np.ndarray,
    routes: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
    step: np.ndarray,
    lengths: np.ndarray,
) -> int:
    """``Navigator.route_lengths`` of every live robot into ``lengths`` (to D, to its
    station, from D to the station; -1 for None): the routes to D and to the station are the
    ones it holds, or planned and held as ``Navigator.route`` holds them; the one from D is
    planned and not held. :data:`MISSING` where Python must plan it; how many those are."""
    cells = known.shape[1]
    width = routes.shape[1]
    needs = 0
    for j in range(step.shape[0]):
        i = step[j, LIVE]
        row = robots[i]
        for slot in range(2):
            target = row[STATION] if slot else row[DEST]
            held_slot = 0 if target == row[DEST] else slot  # (D on the station: one route)
            if row[HELD + held_slot] == NOT_HELD and not _take_route(
                robots, i, held_slot, target, routes, known, table, planner, planners
            ):
                lengths[j, slot] = MISSING
                needs += 1
                continue
            if row[HELD + held_slot] == NO_ROUTE:
                lengths[j, slot] = -1
            else:
                lengths[j, slot] = row[END + held_slot] - row[AT + held_slot]
        start, target = row[DEST], row[STATION]
        key = plan_key(row, start, target, planners, cells)
        found = _known_plan(start, target, key, known[i], table, planner, width)
        if found == MISSING:
            needs += 1
        lengths[j, 2] = found if found < 0 else found % (cells + 1)
    return needs


@numba.njit(cache=True)
def _take_route(
    robots: np.ndarray,
    i: int,
    slot: int,
    target: int,
    routes: np.ndarray,
    known: np.ndarray,
    table: Table,
    planner: Plans,
    planners: int,
) -> bool:
    """Robot ``i`` takes its route from where it stands to ``target`` into ``slot``, or None
    (``Navigator.route``): the hash table's, or planned here (:func:`_known_plan`); False
    where Python must plan it."""
    row = robots[i]
    cells = known.shape[1]
    key = route_key(robots, i, target, planners, cells)
    found = _known_plan(row[POS], target, key, known[i], table, planner, routes.shape[1])
    if found == MISSING:
        return False
    if found == -1:
        row[HELD + slot] = NO_ROUTE
    else:
        _hold(routes, row, i, slot, table[2], found, cells)
    return True


@numba.njit(cache=True)
def _known_plan(
    start: int,
    target: int,
    key: int,
    obstacles: np.ndarray,
    table: Table,
    planner: Plans,
    width: int,
) -> int:
    """``Planner.plan`` from ``start`` to ``target`` avoiding ``obstacles``, as the table
    keeps it (:func:`_planned`): None where either end is an obstacle, an empty route where
    they are one cell; :data:`MISSING` where Python must plan it."""
    if obstacles[start] or obstacles[target]:
        return -1
    if start == target:
        return 0
    found = lookup(table[0], table[1], key)
    if found == MISSING:
        found = _planned(start, target, key, obstacles, table, planner, width)
    return found


@numba.njit(cache=True)
def _advance(i: int, row: np.ndarray, real: np.ndarray, step: np.ndarray) -> None:
    """``Navigator._advance`` with a linear battery and no charge on arrival (a fleet's)."""
    slot = step[SLOT]
    row[POS] = step[CELL]
    row[AT + slot] += 1
    row[HELD + 1 - slot] = NOT_HELD  # only the route followed stays
    row[MOVES] += 1
    level = real[CHARGED] - real[DRAIN] * row[MOVES]
    real[LEVEL] = 0.0 if level < 0.0 else level
    if real[LEVEL] <= 0.0:
        step[ENDING] = DEPLETED
        return
    if row[POS] == row[DEST]:
        step[ENDING] |= REACHED
    if row[POS] == row[STATION]:
        step[ENDING] |= ARRIVES


@numba.njit(cache=True)
def _dist(cell: int, other: int, size: int) -> float:
    """``math.dist`` of two cells (by number), correctly rounded as it is."""
    dx, dy = cell // size - other // size, cell % size - other % size
    return math.sqrt(float(dx * dx + dy * dy))


@numba.njit(cache=True)
def _ratio(cell: int, goal: int, initial: float, size: int) -> float:
    """Eq 10-11: ``distance_ratio(math.dist(cell, goal), initial)``."""
    if initial == 0:
        return 0.0
    ratio = 100.0 * _dist(cell, goal, size) / initial
    return 100.0 if 100.0 < ratio else ratio


@numba.njit(cache=True)
def outputs(
    robots: np.ndarray,
    floats: np.ndarray,
    sets: np.ndarray,
    view: np.ndarray,
    size: int,
    step: np.ndarray,
    seen: np.ndarray,
    rows: np.ndarray,
) -> None:
    """Each live robot's (BL, DRD, DRC) and reward (eq 12 and the step's outcome) into
    ``seen``, and its observation into ``rows``: its inputs and its station's ``view``."""
    for j in range(step.shape[0]):
        i = step[j, LIVE]
        row, real = robots[i], floats[i]
        bl = real[LEVEL]
        drd = _ratio(row[POS], row[DEST], real[IDD], size)
        drc = _ratio(row[POS], row[STATION], real[IDC], size)
        rules = sets[row[RULES]]
        reward = paper_reward(bl, drd, drc, rules[0], rules[1])
        ending = step[j, ENDING]
        if ending & DEPLETED:
            reward = reward + real[PENALTY]
        elif ending & REACHED:
            reward = reward + real[BONUS]
        seen[j, 0], seen[j, 1], seen[j, 2], seen[j, 3] = bl, drd, drc, reward
        k = row[STATION_K]
        rows[j, 0], rows[j, 1], rows[j, 2] = bl, drd, drc
        rows[j, 3], rows[j, 4] = view[k, 0], view[k, 1]
