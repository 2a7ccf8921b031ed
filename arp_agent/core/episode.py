"""The single robot's episodes: a fleet of one robot with an instant charger, stepped by the
same rules as the fleet, without what one robot does not need (move conflicts, SimPy): decide,
look ahead and move (learning the obstacles in the way), drain, fill up at the station, and
learn from the step's reward."""

from __future__ import annotations

import numpy as np

from arp_agent.core.decisions import NEEDS_ROUTES, begin_episode, decide, learn
from arp_agent.core.jit import jit
from arp_agent.core.navigation import (
    ARRIVES,
    DEPLETED,
    MOVE,
    REACHED,
    advance,
    intend,
    route_lengths,
    target_of,
)
from arp_agent.core.planner import grid_size
from arp_agent.core.record import record
from arp_agent.core.reward import step_reward
from arp_agent.core.robots import charge_to, inputs, restart
from arp_agent.core.routes import Cache

RUNNING, SUCCESS, DEPLETION, TRUNCATED, AT_STATION = range(5)
"""How an episode stands: under way, D reached, battery at 0, the step cap, ended at the
station (``charger_ends``)."""
OUTCOMES: tuple[str, ...] = ("running", "success", "depleted", "truncated", "at_station")
CHARGER_ENDS: tuple[str, ...] = ("no", "failure", "success")
"""Whether arriving at the station ends the episode, by the episode's ``charger``."""

LOG = record(
    (np.int64, "action cell"),
    (np.float64, "level reward"),
    (np.int64, "bumps"),
    (np.bool_, "charged"),
)
"""One step of an episode (row 0: the start, before any step): the action, the cell and
battery level after it, its reward, the obstacles found and whether the robot charged."""

EPISODE = record(
    (np.int64, "steps max_steps outcome charger"),
    (np.float64, "reward"),
    (np.int64, "bumps charges"),
)
"""Where an episode is: steps taken, the cap, :data:`RUNNING` or how it ended, whether
arriving at the station ends it (by :data:`CHARGER_ENDS`), and its sums so far: rewards
(added step by step), obstacles found, charges."""


@jit
def percept(robot: np.void, known: np.ndarray, world: tuple, cache: Cache, routes: bool) -> tuple:
    """What a method decides on: ``(BL, DRD, DRC, at_station, drain, to_d, d_to_s)``, the
    route lengths -1 unless ``routes`` (planning them costs time)."""
    bl, drd, drc = inputs(robot, grid_size(world))
    to_d = d_to_s = -1
    if routes:
        to_d, _, d_to_s = route_lengths(robot, known, world, cache)
    at_station = robot["position"] == robot["station"]
    return bl, drd, drc, at_station, robot["drain"], to_d, d_to_s


@jit
def step(robot: np.void, known: np.ndarray, world: tuple, cache: Cache, action: int) -> tuple:
    """One decision carried out: ``(kind, ending, bumps, charged)``, the move's ending bits."""
    kind, cell, bumps = intend(robot, known, world, cache, action)
    ending, charged = 0, False
    if kind == MOVE:
        ending = advance(robot, target_of(robot, action)[1], cell)
        if ending & ARRIVES and robot["instant_charge"]:
            charge_to(robot, robot["capacity"])
            charged = True
    return kind, ending, bumps, charged


@jit
def begin(
    robots: np.ndarray,
    known: np.ndarray,
    world: tuple,
    learner: np.ndarray,
    log: np.ndarray,
    episode: np.ndarray,
) -> None:
    """A new episode: the robot back home with a full battery, its learner's memory of the
    last episode gone, the log at its start."""
    robot = robots[0]
    cells = world[0]
    restart(robot, known[0], cells["obstacle"], grid_size(world))
    begin_episode(learner)
    row = log[0]
    row["action"], row["cell"], row["level"] = 0, robot["position"], robot["level"]
    row["reward"], row["bumps"], row["charged"] = 0.0, 0, False
    state = episode[0]
    state["steps"] = state["bumps"] = state["charges"] = 0
    state["outcome"], state["reward"] = RUNNING, 0.0


@jit
def run_steps(
    robots: np.ndarray,
    known: np.ndarray,
    world: tuple,
    cache: Cache,
    policy: tuple,
    log: np.ndarray,
    episode: np.ndarray,
) -> None:
    """Run the episode on from where ``episode`` stands, until it ends, its log is full or
    the policy's uniforms may run short: ``policy`` is ``(learner, table, draws, each)``,
    ``each`` the most uniforms a decision takes. Row ``steps`` of ``log`` is the last step."""
    learner, table, draws, each = policy
    robot, mine = robots[0], known[0]
    state = episode[0]
    routes = learner[0]["kind"] in NEEDS_ROUTES
    sets, size = world[4], grid_size(world)  # (cells, planners, repulsion, distance, sets)
    for _ in range(log.size - 1 - state["steps"]):
        if draws.size - learner[0]["drawn"] < each:
            return
        seen = percept(robot, mine, world, cache, routes)
        action = decide(learner, table, draws, seen)
        _, ending, bumps, charged = step(robot, mine, world, cache, action)
        bl, drd, drc, reward = step_reward(robot, ending, sets, size)
        ended = ending & (REACHED | DEPLETED) != 0
        stops = not ended and state["charger"] != 0 and ending & ARRIVES != 0
        learn(learner, table[0], reward, (bl, drd, drc), ended or stops)
        state["steps"] += 1
        state["reward"] += reward
        state["bumps"] += bumps
        state["charges"] += charged
        row = log[state["steps"]]
        row["action"], row["cell"], row["level"] = action, robot["position"], bl
        row["reward"], row["bumps"], row["charged"] = reward, bumps, charged
        if ended:
            state["outcome"] = SUCCESS if ending & REACHED else DEPLETION
            return
        if stops:  # Algorithm 1's loop ends where the robot was heading
            state["outcome"] = SUCCESS if state["charger"] == 2 else AT_STATION
            return
        if state["steps"] == state["max_steps"]:
            state["outcome"] = TRUNCATED
            return
