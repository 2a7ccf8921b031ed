"""Episodes drawn anew at each reset (``episode.redraw``): the robots' starts, destinations and
tasks and a random grid's obstacles, drawn from the env's generator by the draws, and held to
the checks, that a scenario file's own positions pass at load time (:mod:`fleet.scenario.world`).
"""

from __future__ import annotations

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
    task_cells,
)

if TYPE_CHECKING:
    from fleet.scenario.model import Scenario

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
    if spec.destinations and scenario.tasks is not None:
        message = "robots wait for the stream's tasks: they have no destinations to redraw"
        problems.append(Problem((*REDRAW, "destinations"), message))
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
    then starts and destinations (until every robot passes the load-time checks, at most
    :data:`~fleet.scenario.draw.ATTEMPTS` times), then task lists and seeds; a
    :class:`RedrawError` if it cannot be drawn."""
    spec = scenario.episode.redraw
    assert spec is not None
    grid = _obstacles(scenario, spec, rng) if spec.obstacles else scenario.grid
    pool = robot_pool(grid, 0, scenario.stations)[0]
    cells = task_cells(grid, scenario.stations) if spec.tasks else ()
    for _ in range(ATTEMPTS):
        robots = _robots(scenario.robots, spec, pool, cells, rng)
        problems = [
            *placement_problems(grid, robots, scenario.stations),
            *reachability_problems(grid, robots, scenario.stations, set()),
        ]
        if not problems:
            break
    else:
        raise RedrawError(f"no draw of {ATTEMPTS} placed the robots: {problems[0].message}")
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


def _robots(
    robots: Sequence[RobotSpec],
    spec: RedrawSpec,
    pool: Sequence[Cell],
    cells: Sequence[Cell],
    rng: np.random.Generator,
) -> tuple[RobotSpec, ...]:
    """The robots with their starts, destinations (of ``pool``, the free cells reachable from
    the stations, off them) and task lists (of the task ``cells``) drawn as ``spec`` says."""
    n = len(robots)
    starts, goals = [r.start for r in robots], [r.destination for r in robots]
    if spec.starts and spec.destinations:
        starts, goals = (list(cells) for cells in zip(*draw_tasks(pool, n, rng), strict=True))
    elif spec.starts:
        starts = _distinct(pool, goals, n, rng, "starts")
    elif spec.destinations:
        goals = _distinct(pool, starts, n, rng, "destinations")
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
