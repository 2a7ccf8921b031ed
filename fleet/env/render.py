"""Pictures of the fleet: a text grid and an RGB image, with no GUI library."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from fleet.env import FleetEnv

ROBOT_MARKS = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
CELL = 12
"""Pixels per cell side in ``rgb_array`` images."""
COLOURS = {
    "free": (245, 245, 245),
    "obstacle": (60, 60, 60),
    "station": (214, 39, 40),
    "destination": (255, 187, 120),
    "moving": (31, 119, 180),
    "queued": (255, 200, 0),
    "charging": (44, 160, 44),
    "charged": (23, 190, 207),
    "done": (148, 103, 189),
    "depleted": (120, 120, 120),
    "battery": (20, 20, 20),
    "cross": (0, 0, 0),
}
"""The cells' colours, a robot's by its status (of ``STATUSES``); ``battery``: the bar of its
charge, ``cross``: the X on a robot that ran out."""

Cell = tuple[int, int]


class Robot(NamedTuple):
    """What an image shows of a robot: where it is, its status, its battery level (%)."""

    cell: Cell
    status: str
    level: float


def draw_grid(
    size: int,
    obstacles: Iterable[Cell],
    destinations: Iterable[Cell],
    stations: Iterable[Cell],
    robots: Sequence[Robot],
    cell: int = CELL,
) -> np.ndarray:
    """A ``size`` x ``size`` grid as an ``(size * cell, size * cell, 3)`` uint8 image, y = 0 on
    the top row: obstacles, destinations, stations, then each robot as a square in its status's
    colour with a bar along its foot as long as its battery is full, crossed out if it ran out.
    Later robots on a cell are drawn over earlier ones."""
    image = np.empty((size * cell, size * cell, 3), dtype=np.uint8)
    image[:] = COLOURS["free"]

    def box(at: Cell, margin: int) -> tuple[int, int, int]:
        """The top, left and side in pixels of a square ``margin`` inside cell ``at``."""
        return at[1] * cell + margin, at[0] * cell + margin, cell - 2 * margin

    for name, cells in (
        ("obstacle", obstacles),
        ("destination", destinations),
        ("station", stations),
    ):
        for at in cells:
            top, left, side = box(at, 0)
            image[top : top + side, left : left + side] = COLOURS[name]
    margin = max(cell // 6, 1)
    bar = max(cell // 8, 1)
    for robot in robots:
        top, left, side = box(robot.cell, margin)
        image[top : top + side, left : left + side] = COLOURS.get(robot.status, COLOURS["moving"])
        full = round(side * min(max(robot.level, 0.0), 100.0) / 100.0)
        image[top + side - bar : top + side, left : left + full] = COLOURS["battery"]
        if robot.status == "depleted":
            steps = np.arange(side)
            for width in range(max(side // 8, 1)):  # (a line of this many pixels)
                across = np.clip(steps + width, 0, side - 1)
                image[top + steps, left + across] = COLOURS["cross"]
                image[top + steps, left + side - 1 - across] = COLOURS["cross"]
    return image


def render_ansi(env: FleetEnv) -> str:
    """The grid as text, y = 0 on the first line (as scenario maps are written): ``.`` free,
    ``#`` obstacle, ``C`` station, ``D`` a destination, a robot by its number (then letters),
    ``*`` where several robots stand; then one line per live robot."""
    grid = [["." for _ in range(env.size)] for _ in range(env.size)]
    for x, y in env.obstacles:
        grid[y][x] = "#"
    for robot in env.robots.values():
        x, y = robot.destination
        grid[y][x] = "D"
    for x, y in env.station_cells:
        grid[y][x] = "C"
    counts: dict[tuple[int, int], int] = {}
    for i, name in enumerate(env.possible_agents):
        if name not in env.agents:
            continue
        x, y = env.robots[name].position
        counts[(x, y)] = counts.get((x, y), 0) + 1
        grid[y][x] = ROBOT_MARKS[i % len(ROBOT_MARKS)] if counts[(x, y)] == 1 else "*"
    lines = ["".join(row) for row in grid]
    lines.append(f"t={env.cycles}")
    for name in env.agents:
        robot = env.robots[name]
        lines.append(f"{name}: {robot.status} at {robot.position}, BL {robot.level:.1f}")
    return "\n".join(lines)


def render_rgb(env: FleetEnv) -> np.ndarray:
    """The grid as an ``(H, W, 3)`` uint8 image (:func:`draw_grid`, :data:`CELL` pixels a cell):
    every robot where it is or where its episode ended (at D, or crossed out where it ran out)."""
    robots = [Robot(r.position, r.status, r.level) for r in env.robots.values()]
    destinations = [robot.destination for robot in env.robots.values()]
    return draw_grid(env.size, env.obstacles, destinations, env.station_cells, robots)
