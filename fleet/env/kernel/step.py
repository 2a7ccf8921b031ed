"""The fleet's step on the core's arrays, every live robot at once: :func:`act` before SimPy's
tick (intents after a station choice, conflicts, moves, standoffs and detours), :func:`observe`
after it (eq 10-12 and the observations). A robot's fleet state is a :data:`FLEET` record
beside its :data:`~arp_agent.core.robots.ROBOT`."""

from __future__ import annotations

import numpy as np

from arp_agent.core.jit import jit
from arp_agent.core.navigation import (
    A1,
    A2,
    ARRIVES,
    BLOCKED,
    MOVE,
    STANDBY,
    advance,
    detour,
    intend,
    route_lengths,
    target_of,
)
from arp_agent.core.planner import grid_size
from arp_agent.core.record import record
from arp_agent.core.reward import step_reward
from arp_agent.core.robots import use_station
from arp_agent.core.routes import Cache
from fleet.env.kernel.conflicts import grant

STANDING = -1
"""A robot at its station choosing a2: it stays (queued, charging or standing by when full)."""
PATIENCE = 2
"""Ticks in a row two robots face each other, each wanting the other's cell, before a robot
plans around the other: swaps are refused, so robots meeting head-on in a corridor would
otherwise wait for each other until the episode ends."""
STATUSES: tuple[str, ...] = ("moving", "queued", "charging", "charged", "done", "depleted")
"""Every robot is in exactly one: on its way (or waiting for a cell), in a station's queue, on
a charger, at the station and full, at D (finished), out of charge (finished)."""

FLEET = record(
    (np.int64, "station"),
    (np.bool_, "heading ordered"),
    (np.int64, "blocked"),
    (np.bool_, "visiting"),
    (np.int64, "status arrivals tasks_done"),
    (np.float64, "waited"),
)
"""A robot's part of the fleet: the index of the station it charges at; whether it picked
that station for its current trip there; whether a dispatcher has sent it to charge (its
action is a2 until it is full); the ticks in a row it has faced a robot wanting its
cell; whether it is at a station (a SimPy visit); its status (of :data:`STATUSES`); and this
episode's arrivals at stations, destinations reached and ticks queued in finished visits."""

STATION = record((np.int64, "cell load"))
"""A station: its cell, and (``least_queued``) its robots charging or queued as a step began."""


@jit
def _choose_station(robot: np.void, me: np.void, stations: tuple, size: int) -> None:
    """The station for this trip: the nearest by route from where the robot stands, or the
    least loaded (ties: the nearest, then the first) when loads are given; it heads there."""
    rows, distance = stations
    here = robot["position"]
    best = 0
    for k in range(1, rows.size):
        fewer = rows[k]["load"] < rows[best]["load"]
        if fewer or (
            rows[k]["load"] == rows[best]["load"] and distance[k, here] < distance[best, here]
        ):
            best = k
    me["station"], me["heading"] = best, True
    use_station(robot, rows[best]["cell"], size)


@jit
def _intents(
    robots: np.ndarray,
    fleet: np.ndarray,
    known: np.ndarray,
    step: np.ndarray,
    world: tuple,
    cache: Cache,
    stations: tuple,
) -> None:
    """Each live robot's intent: a robot at its station choosing a2 stays; choosing a1 it
    leaves if it moves; choosing a2 while not heading for a station, it chooses one. A robot
    a dispatcher sent to charge acts a2, whatever it chose."""
    size = grid_size(world)
    for j in range(step.size):
        row = step[j]
        i, action = row["robot"], row["action"]
        robot, me = robots[i], fleet[i]
        if me["ordered"]:
            action = A2
        row["bumps"], row["cell"], row["leaves"], row["chose"] = 0, -1, False, False
        if me["visiting"]:
            if action != A1:
                row["kind"] = STANDING
                continue
            row["leaves"] = True
        if action == A1:
            me["heading"] = False
        elif not me["heading"]:
            _choose_station(robot, me, stations, size)
            row["chose"] = True
        row["kind"], row["cell"], row["bumps"] = intend(robot, known[i], world, cache, action)
        row["slot"] = target_of(robot, action)[1]


@jit
def _standing(positions: np.ndarray, n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """Who stands where: the first of the step's robots in each cell, and after each the
    next in its cell (-1: none), so that a cell's robots are found without a search."""
    first = np.full(n_cells, -1, np.int64)
    after = np.full(positions.size, -1, np.int64)
    for j in range(positions.size - 1, -1, -1):
        after[j] = first[positions[j]]
        first[positions[j]] = j
    return first, after


@jit
def _facing(step: np.ndarray, j: int, positions: np.ndarray, standing: tuple) -> bool:
    """Whether a robot standing in the cell robot ``j`` wants to enter wants ``j``'s cell."""
    first, after = standing
    k = first[step[j]["cell"]]
    while k >= 0:
        if step[k]["kind"] == MOVE and step[k]["cell"] == positions[j]:
            return True
        k = after[k]
    return False


@jit
def act(
    robots: np.ndarray,
    fleet: np.ndarray,
    known: np.ndarray,
    step: np.ndarray,
    world: tuple,
    cache: Cache,
    stations: tuple,
    events: np.ndarray,
) -> tuple[int, int, int]:
    """Every live robot's decision carried out, up to SimPy: intents, the moves granted in
    ``order`` (a lone robot's always), the moves made, standoffs counted and detours. Into
    ``events`` (``3 m`` long for ``m`` live robots) go the step's rows of the robots leaving
    their station (from 0), arriving at one (from ``m``), and those that may have anything to
    settle after SimPy's tick (from ``2 m``: at a station, or with a status other than moving,
    as the step began; arriving; or at the end of their trip); how many of each."""
    _intents(robots, fleet, known, step, world, cache, stations)
    m = step.size
    positions = np.empty(m, np.int64)
    for j in range(m):
        positions[j] = robots[step[j]["robot"]]["position"]
    cells = world[0]  # (the world is cells, planners, repulsion, distance, sets)
    if m > 1:
        grant(step, positions, cells["shared"], MOVE)
    elif m == 1:
        step[0]["granted"] = step[0]["kind"] == MOVE
    standing = _standing(positions, cells.size)
    leaving = arriving = settling = 0
    for j in range(m):
        row = step[j]
        i, kind = row["robot"], row["kind"]
        robot, me = robots[i], fleet[i]
        row["ending"], row["result"] = 0, kind
        row["leaves"] = row["leaves"] and row["granted"]
        settles = me["visiting"] or me["status"] != 0
        if kind == STANDING:
            row["result"] = STANDBY
        elif kind != MOVE or row["granted"]:
            me["blocked"] = 0
            if kind == MOVE:
                row["ending"] = advance(robot, row["slot"], row["cell"])
                if row["leaves"]:
                    events[leaving] = j
                    leaving += 1
                if row["ending"] & ARRIVES:
                    events[m + arriving] = j
                    arriving += 1
        else:
            row["result"] = BLOCKED
            me["blocked"] = me["blocked"] + 1 if _facing(step, j, positions, standing) else 0
            if me["blocked"] >= PATIENCE:
                detour(robot, known[i], world, cache, row["slot"], row["cell"])
                me["blocked"] = 0
        if settles or row["ending"] != 0:
            events[2 * m + settling] = j
            settling += 1
    return leaving, arriving, settling


COUNTS = "position at_station ended status arrivals tasks_done station visiting result bumps"
VALUES = "bl drd drc reward waited"
SEEN_COUNTS, SEEN_VALUES = record((np.int64, COUNTS)), record((np.float64, VALUES))
"""What a live robot's dicts hold after a step, as two records of one type each (so that
they read as rows of numbers): where it is (and whether at its station), whether its
episode ended, its fleet record and its step's result; its inputs, reward and finished
waits."""


@jit
def observe(
    robots: np.ndarray,
    fleet: np.ndarray,
    step: np.ndarray,
    rules: tuple,
    views: np.ndarray,
    ends: int,
    out: tuple,
) -> None:
    """Each live robot's :data:`SEEN_COUNTS` and :data:`SEEN_VALUES` records and observation into
    ``out`` = ``(counts, values, rows)``, ``rules`` being the world's ``(sets, size)``: its inputs
    (eq 10-11), its reward (eq 12 on the state after the step, plus the outcome's penalty or bonus),
    whether its ``ending`` bits hold one of ``ends``; its observation is its inputs, then its
    station's ``views`` row (queue share, free chargers)."""
    counts, values, rows = out
    sets, size = rules
    for j in range(step.size):
        i = step[j]["robot"]
        robot, me, count, value = robots[i], fleet[i], counts[j], values[j]
        ending = step[j]["ending"]
        bl, drd, drc, reward = step_reward(robot, ending, sets, size)
        count["position"], count["at_station"] = (
            robot["position"],
            robot["position"] == robot["station"],
        )
        count["ended"], count["status"] = ending & ends != 0, me["status"]
        count["arrivals"], count["tasks_done"] = me["arrivals"], me["tasks_done"]
        count["station"], count["visiting"] = me["station"], me["visiting"]
        count["result"], count["bumps"] = step[j]["result"], step[j]["bumps"]
        value["bl"], value["drd"], value["drc"] = bl, drd, drc
        value["reward"], value["waited"] = reward, me["waited"]
        k = me["station"]
        rows[j, 0], rows[j, 1], rows[j, 2] = bl, drd, drc
        rows[j, 3], rows[j, 4] = views[k, 0], views[k, 1]


@jit
def all_route_lengths(
    robots: np.ndarray,
    known: np.ndarray,
    step: np.ndarray,
    world: tuple,
    cache: Cache,
    out: np.ndarray,
) -> None:
    """:func:`~arp_agent.core.navigation.route_lengths` of every live robot into ``out``."""
    for j in range(step.size):
        i = step[j]["robot"]
        out[j, 0], out[j, 1], out[j, 2] = route_lengths(robots[i], known[i], world, cache)
