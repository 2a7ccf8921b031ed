"""Where things are: the checks on positions and paths, and the draws of random parts (the
obstacles first, then generated robots). Problems are located relative to the scenario."""

from __future__ import annotations

from collections.abc import Collection, Iterator, Sequence
from itertools import pairwise

import networkx as nx
import numpy as np

from arp_agent.world import Cell
from fleet.scenario.base import Loc, Problem, duplicates, position_problem
from fleet.scenario.draw import ATTEMPTS, all_cells, area, connected, draw_obstacles, draw_tasks
from fleet.scenario.grid import GridSpec
from fleet.scenario.robots import RobotGenerator, RobotSpec
from fleet.scenario.stations import StationSpec

RANDOM_COUNT: Loc = ("grid", "random", "count")
ROBOT_COUNT: Loc = ("robots", "count")


def listed_world(
    grid: GridSpec,
    robots: Sequence[RobotSpec],
    stations: Sequence[StationSpec],
    keep: Collection[Cell] = (),
) -> tuple[GridSpec, list[Problem]]:
    """The grid with its random obstacles drawn (only around valid positions, and off ``keep``),
    and the problems of a list of robots; positions already reported are not checked for paths."""
    placed = list(placement_problems(grid, robots, stations))
    if grid.random is not None:
        if placed:
            return grid, placed
        grid, problems = _draw_around(grid, robots, stations, keep)
        if problems:
            return grid, problems
    bad = {p.loc for p in placed}
    return grid, placed + list(reachability_problems(grid, robots, stations, bad))


def generated_world(
    grid: GridSpec,
    generator: RobotGenerator,
    stations: Sequence[StationSpec],
    keep: Collection[Cell] = (),
    dispatched: bool = False,
) -> tuple[GridSpec, tuple[RobotSpec, ...] | None, list[Problem]]:
    """The grid with random obstacles drawn (off ``keep``), the generated robots (or ``None``;
    with no destination if ``dispatched``: they wait for tasks), the problems."""
    problems = list(placement_problems(grid, (), stations))
    if not problems:
        problems = _room_problems(grid, generator.count, len(stations))
    if not problems and grid.random is not None:
        count = generator.count
        plural = "s" if count != 1 else ""
        keeping = f"keeping every station reachable with room for {count} robot{plural}"
        keeping += " (and every task cell)" if keep else ""
        kept = {*keep, *(s.position for s in stations)}
        grid, problems = draw_grid(grid, kept, 2 * count, keeping)
    if problems:
        return grid, None, problems
    pool, problems = robot_pool(grid, generator.count, stations)
    if problems:
        return grid, None, problems
    rng = np.random.default_rng(generator.seed)
    robots = tuple(
        RobotSpec(
            start=start,
            destination=None if dispatched else goal,
            agent=generator.agent,
            policy=generator.policy,
        )
        for start, goal in draw_tasks(pool, generator.count, rng)
    )
    return grid, robots, []


def task_cells(grid: GridSpec, stations: Sequence[StationSpec]) -> tuple[Cell, ...]:
    """The cells a lifelong task may send a robot to: free, reachable, no station; sorted (the
    cells robots are drawn from)."""
    return tuple(robot_pool(grid, 0, stations)[0])


def _positions(
    robots: Sequence[RobotSpec], stations: Sequence[StationSpec]
) -> Iterator[tuple[Loc, Cell]]:
    for i, robot in enumerate(robots):
        yield ("robots", i, "start"), robot.start
        if robot.destination is not None:
            yield ("robots", i, "destination"), robot.destination
        for j, task in enumerate(robot.tasks):
            yield ("robots", i, "tasks", j), task
    for k, station in enumerate(stations):
        yield ("stations", k, "position"), station.position


def placement_problems(
    grid: GridSpec, robots: Sequence[RobotSpec], stations: Sequence[StationSpec]
) -> Iterator[Problem]:
    """Every position on the grid, off the written obstacles; starts and stations distinct;
    every destination different from the one before it (or the start)."""
    blocked = grid.fixed_cells()
    for loc, cell in _positions(robots, stations):
        if problem := position_problem(cell, grid.size, blocked):
            yield Problem(loc, problem)
    yield from duplicates("robots", "start", [r.start for r in robots])
    yield from duplicates("stations", "position", [s.position for s in stations])
    for i, robot in enumerate(robots):
        if robot.start == robot.destination:
            loc: Loc = ("robots", i, "destination")
            yield Problem(loc, f"{robot.destination} is the start: there is nothing to do")
        for j, (before, task) in enumerate(pairwise(robot.destinations())):
            if task == before:
                message = f"{task} is the previous destination: there is nothing to do"
                yield Problem(("robots", i, "tasks", j), message)


def reachability_problems(
    grid: GridSpec, robots: Sequence[RobotSpec], stations: Sequence[StationSpec], bad_locs: set[Loc]
) -> Iterator[Problem]:
    """Each robot reaches its destinations and every station on the true map."""
    graph = grid.free_graph()
    part = {cell: k for k, cells in enumerate(nx.connected_components(graph)) for cell in cells}
    for i, robot in enumerate(robots):
        if ("robots", i, "start") in bad_locs:
            continue
        home = part[robot.start]
        whose = f"start {robot.start}" + (f" of robots[{i}]" if len(robots) > 1 else "")
        goals: list[tuple[Loc, str, Cell]] = (
            [(("robots", i, "destination"), "destination", robot.destination)]
            if robot.destination is not None
            else []
        )
        goals += [(("robots", i, "tasks", j), "task", t) for j, t in enumerate(robot.tasks)]
        goals += [
            (("stations", k, "position"), "station", s.position) for k, s in enumerate(stations)
        ]
        for loc, what, cell in goals:
            if loc not in bad_locs and part.get(cell) != home:
                yield Problem(loc, f"{what} {cell} is not reachable from {whose}")


def _draw_around(
    grid: GridSpec,
    robots: Sequence[RobotSpec],
    stations: Sequence[StationSpec],
    cells: Collection[Cell],
) -> tuple[GridSpec, list[Problem]]:
    """The grid with random obstacles drawn off every written position (and ``cells``), all
    kept in one area."""
    assert grid.random is not None
    keep = {*cells, *(s.position for s in stations)}
    for robot in robots:
        keep.update((robot.start, *robot.destinations()))
    count, cells = grid.random.count, grid.size * grid.size - len(keep)
    if count > cells:
        return grid, _no_room(count, "the starts, destinations, task cells and stations", cells)
    return draw_grid(grid, keep, 0, "keeping every destination and station reachable")


def _no_room(count: int, off: str, cells: int) -> list[Problem]:
    """The problem of ``count`` random obstacles on a grid of ``cells`` cells off ``off``."""
    message = f"{count} random obstacles need {count} cells off {off}, the grid has {cells}"
    return [Problem(RANDOM_COUNT, message)]


def draw_grid(
    grid: GridSpec,
    keep: Collection[Cell],
    room: int,
    keeping: str,
    rng: np.random.Generator | None = None,
) -> tuple[GridSpec, list[Problem]]:
    """The grid with random obstacles drawn (from ``rng``, else its ``random.seed``) off
    ``keep``, leaving it in one area with ``room`` more free cells; or the problem of giving
    up (``could not place N random obstacles ...``)."""
    assert grid.random is not None
    count, seed = grid.random.count, grid.random.seed
    candidates = [cell for cell in all_cells(grid.size) if cell not in keep]
    source = f"seed {seed}" if rng is None else "a reset's generator"
    rng = np.random.default_rng(seed) if rng is None else rng
    drawn = draw_obstacles(candidates, count, rng, lambda d: connected(grid.size, d, keep, room))
    if drawn is not None:
        return grid.with_drawn(drawn), []
    message = f"could not place {count} random obstacles {keeping} ({ATTEMPTS} draws from {source})"
    return grid, [Problem(RANDOM_COUNT, message)]


def _room_problems(grid: GridSpec, count: int, stations: int) -> list[Problem]:
    """Whether the grid has ``2 * count`` free cells (off obstacles and stations) at all."""
    cells = grid.size * grid.size - stations
    if grid.random is not None and grid.random.count > cells:
        return _no_room(grid.random.count, "the stations", cells)
    obstacles = grid.random.count if grid.random is not None else len(grid.fixed_cells())
    free = cells - obstacles
    if 2 * count > free:
        message = f"{_robots_need(count)} free cells, the grid has {free}"
        return [Problem(ROBOT_COUNT, message)]
    return []


def robot_pool(
    grid: GridSpec, count: int, stations: Sequence[StationSpec]
) -> tuple[list[Cell], list[Problem]]:
    """The cells robots are drawn from (sorted), or why there are not enough of them."""
    first = stations[0].position
    reached = area(grid.size, grid.cells(), first, lambda found: False)
    whence = f"station {first} of stations[0]: generated robots must reach every station"
    problems = [
        Problem(("stations", k, "position"), f"station {s.position} is not reachable from {whence}")
        for k, s in enumerate(stations)
        if s.position not in reached
    ]
    pool = sorted(reached - {s.position for s in stations})
    if not problems and len(pool) < 2 * count:
        there = f"there {'is' if len(pool) == 1 else 'are'} {len(pool)}"
        message = f"{_robots_need(count)} free cells reachable from the stations, {there}"
        problems.append(Problem(ROBOT_COUNT, message))
    return pool, problems


def _robots_need(count: int) -> str:
    """``"3 robots need 6"``: each robot needs a start and a destination of its own."""
    return "1 robot needs 2" if count == 1 else f"{count} robots need {2 * count}"
