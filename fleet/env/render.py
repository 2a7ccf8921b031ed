"""Pictures of the fleet: a text grid and an RGB image, with no GUI library."""

from __future__ import annotations

from typing import TYPE_CHECKING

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
}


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
    """The grid as an ``(H, W, 3)`` uint8 image: robots as squares coloured by status."""
    image = np.empty((env.size * CELL, env.size * CELL, 3), dtype=np.uint8)
    image[:] = COLOURS["free"]

    def fill(cell: tuple[int, int], colour: tuple[int, int, int], margin: int = 0) -> None:
        x, y = cell
        top, left = y * CELL + margin, x * CELL + margin
        image[top : top + CELL - 2 * margin, left : left + CELL - 2 * margin] = colour

    for cell in env.obstacles:
        fill(cell, COLOURS["obstacle"])
    for robot in env.robots.values():
        fill(robot.destination, COLOURS["destination"])
    for cell in env.station_cells:
        fill(cell, COLOURS["station"])
    for name in env.agents:
        robot = env.robots[name]
        fill(robot.position, COLOURS.get(robot.status, COLOURS["moving"]), margin=2)
    return image
