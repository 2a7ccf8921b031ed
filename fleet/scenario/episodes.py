"""Episodes drawn anew at each reset (``episode.redraw``): the robots' starts, destinations and
tasks and a random grid's obstacles, drawn from the env's generator by the draws, and held to
the checks, that a scenario file's own positions pass at load time (:mod:`fleet.scenario.world`).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from typing import TYPE_CHECKING

import numpy as np

from arp_agent.world import Cell
from fleet.scenario.base import Problem
from fleet.scenario.draw import ATTEMPTS, draw_tasks, next_task
from fleet.scenario.grid import GridSpec
from fleet.scenario.robots import RedrawSpec, RobotSpec
from fleet.scenario.tasks import TaskArrivals, stream_cells
from fleet.scenario.world import (
    draw_grid,
    placement_problems,
    reachability_problems,
    robot_pool,
)

if TYPE_CHECKING:
    from fleet.scenario.model import Scenario
    from fleet.scheduling.routes import Routes

REDRAW = ("episode", "redraw")
SEEDS = 1 << 63
"""Redrawn seeds (``task_seed``, a stream's ``seed``) are below this."""


class RedrawError(ValueError):
    """A scenario whose episode could not be drawn (one line: what could not be placed)."""


def redraw_problems(scenario: Scenario, drawable: bool) -> list[Problem]:
    """What ``scenario``'s ``episode.redraw`` asks and cannot be redrawn; then, if there is
    none and the scenario is ``drawable`` (it has no other problem), why one draw fails."""
    spec = scenario.episode.redraw
    if spec is None:
        return []
    problems = []
    if spec.obstacles and scenario.grid.random is None:
        message = "redraws random obstacles: give the grid 'random: {count: N, seed: S}'"
        problems.append(Problem((*REDRAW, "obstacles"), f"{message} (these are written out)"))
    for key in ("destinations", "min_distance"):
        if getattr(spec, key) and scenario.tasks is not None:
            message = "robots wait for the stream's tasks: they have no destinations to redraw"
            problems.append(Problem((*REDRAW, key), message))
    if spec.tasks and scenario.episode.mode != "lifelong":
        message = "only lifelong robots have tasks to redraw: set episode.mode 'lifelong'"
        problems.append(Problem((*REDRAW, "tasks"), message))
    elif spec.tasks and isinstance(scenario.tasks, tuple):
        message = "a listed task stream is written out: give a Poisson stream to redraw it"
        problems.append(Problem((*REDRAW, "tasks"), message))
    if not problems and drawable and spec.redraws_world():
        try:
            redrawn(scenario, np.random.default_rng(0))
        except RedrawError as exc:
            problems.append(Problem(REDRAW, str(exc)))
    return problems


def redrawn(scenario: Scenario, rng: np.random.Generator) -> Scenario:
    """``scenario`` with what its ``episode.redraw`` names drawn anew from ``rng``: obstacles,
    then starts and destinations (until every robot passes the load-time checks and
    ``min_distance``, at most :data:`~fleet.scenario.draw.ATTEMPTS` times), then task lists and
    seeds; a :class:`RedrawError` if it cannot be drawn."""
    spec = scenario.episode.redraw
    assert spec is not None
    grid = _obstacles(scenario, spec, rng) if spec.obstacles else scenario.grid
    pool = robot_pool(grid, 0, scenario.stations)[0]
    cells = tuple(pool) if spec.tasks else ()  # (the task cells: the same free area)
    routes = _routes(grid, scenario) if spec.min_distance else None
    why = ""
    for _ in range(ATTEMPTS):
        if (trips := _trips(scenario.robots, spec, pool, routes, rng)) is None:
            why = f"a redrawn trip found no free cell {spec.min_distance} moves away (min_distance)"
            continue
        robots = _robots(scenario.robots, spec, *trips, cells, rng)
        problems = [
            *placement_problems(grid, robots, scenario.stations),
            *reachability_problems(grid, robots, scenario.stations, set()),
        ]
        if not problems:
            break
        why = problems[0].message
    else:
        raise RedrawError(f"no draw of {ATTEMPTS} placed the robots: {why}")
    update: dict[str, object] = {"grid": grid, "robots": robots}
    if spec.tasks:
        update["episode"] = scenario.episode.model_copy(
            update={"task_seed": int(rng.integers(SEEDS))}
        )
        if isinstance(scenario.tasks, TaskArrivals):
            update["tasks"] = scenario.tasks.model_copy(update={"seed": int(rng.integers(SEEDS))})
    return scenario.model_copy(update=update)


def _obstacles(scenario: Scenario, spec: RedrawSpec, rng: np.random.Generator) -> GridSpec:
    """The grid with its random obstacles drawn from ``rng`` off the stations, the stream's
    cells and every position kept, all in one area with room for the positions redrawn."""
    keep: set[Cell] = {s.position for s in scenario.stations}
    if scenario.tasks is not None:
        keep.update(cell for _, cell in stream_cells(scenario.tasks))
    for robot in scenario.robots:
        keep.update(() if spec.starts else (robot.start,))
        keep.update(() if spec.destinations or robot.destination is None else (robot.destination,))
        keep.update(() if spec.tasks else robot.tasks)
    n = len(scenario.robots)
    room = n * spec.starts + n * spec.destinations + 2 * spec.tasks
    keeping = f"keeping the stations and kept positions reachable with room for {room} cells"
    grid, problems = draw_grid(scenario.grid, keep, room, keeping, rng)
    if problems:
        raise RedrawError(problems[0].message)
    return grid


Trips = tuple[list[Cell | None], list[Cell | None]]
"""Each robot's start, and each one's destination (None: it has none), in robot order."""


def _trips(
    robots: Sequence[RobotSpec],
    spec: RedrawSpec,
    pool: Sequence[Cell],
    routes: Routes | None,
    rng: np.random.Generator,
) -> Trips | None:
    """The robots' starts and destinations, drawn of ``pool`` (the free cells reachable from
    the stations, off them) as ``spec`` says; with ``min_distance``, robot by robot on
    ``routes`` (the true map's), and None if a trip found no cell that far."""
    n = len(robots)
    starts: list[Cell | None] = [r.start for r in robots]
    goals = [r.destination for r in robots]
    if routes is not None:
        return _far(starts, goals, spec, pool, routes, rng)
    if spec.starts and spec.destinations:
        starts, goals = (list(cells) for cells in zip(*draw_tasks(pool, n, rng), strict=True))
    elif spec.starts:
        starts = list(_distinct(pool, goals, n, rng, "starts"))
    elif spec.destinations:
        goals = list(_distinct(pool, starts, n, rng, "destinations"))
    return starts, goals


def _far(
    starts: list[Cell | None],
    goals: list[Cell | None],
    spec: RedrawSpec,
    pool: Sequence[Cell],
    routes: Routes,
    rng: np.random.Generator,
) -> Trips | None:
    """Robot by robot, a start redrawn off the cells taken (away from a destination kept),
    then a destination redrawn at least ``spec.min_distance`` moves from the start on
    ``routes``, each uniformly; None if one finds no cell that far."""
    taken = {*(() if spec.starts else starts), *(() if spec.destinations else goals)}

    def draw(anchor: Cell | None) -> Cell | None:
        moves = None if anchor is None else routes.field(anchor)
        far = [c for c in pool if c not in taken and (moves is None or reach(moves, c) >= least)]
        cell = far[int(rng.integers(len(far)))] if far else None
        taken.add(cell)
        return cell

    def reach(moves: np.ndarray, cell: Cell) -> float:
        """Moves to ``cell``; -1 where it cannot be reached (never far enough)."""
        found = moves[cell[0] * routes.size + cell[1]]
        return -1.0 if found == math.inf else float(found)

    least = spec.min_distance or 0
    for i in range(len(starts)):
        if spec.starts:
            starts[i] = draw(None if spec.destinations else goals[i])
        if spec.destinations and starts[i] is not None:
            goals[i] = draw(starts[i])
        if starts[i] is None or goals[i] is None:
            return None
    return starts, goals


def _robots(
    robots: Sequence[RobotSpec],
    spec: RedrawSpec,
    starts: list[Cell | None],
    goals: list[Cell | None],
    cells: Sequence[Cell],
    rng: np.random.Generator,
) -> tuple[RobotSpec, ...]:
    """The robots with these ``starts`` and ``goals``, and task lists (of the task ``cells``)
    drawn as ``spec`` says."""
    made = []
    for robot, start, goal in zip(robots, starts, goals, strict=True):
        tasks, before = list(robot.tasks), goal
        for j in range(len(tasks) if spec.tasks and before is not None else 0):
            before = tasks[j] = next_task(cells, before, rng)
        update = {"start": start, "destination": goal, "tasks": tuple(tasks)}
        made.append(robot.model_copy(update=update))
    return tuple(made)


def _distinct(
    pool: Sequence[Cell], off: Collection[Cell | None], n: int, rng: np.random.Generator, what: str
) -> list[Cell]:
    """``n`` distinct cells of ``pool`` not in ``off``."""
    taken = set(off)
    choices = [cell for cell in pool if cell not in taken]
    if len(choices) < n:
        there = f"the stations' area has {len(choices)} besides the kept positions"
        raise RedrawError(f"{n} robots need {n} cells for their {what}, {there}")
    return [choices[int(k)] for k in rng.choice(len(choices), size=n, replace=False)]


def _routes(grid: GridSpec, scenario: Scenario) -> Routes:
    """Route lengths on ``grid`` (the true map), the fleet's own measure
    (:class:`~fleet.scheduling.routes.Routes`); imported here, not where scenarios load."""
    from fleet.scheduling.routes import Routes

    return Routes(grid.size, grid.cells(), [s.position for s in scenario.stations])
