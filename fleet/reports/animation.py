"""``fleet run --animate``: a GIF of the reported episode, a frame a tick, each drawn by the
env's own picture (:func:`fleet.env.render.draw_grid`, as ``render('rgb_array')`` draws it)
with its cells scaled up; Pillow adds each robot's number, a count where robots share a cell,
and a panel with the colours' meanings and every robot's status and battery.

A frame's robots come from the report: a robot's cell and battery from its trajectory, its
status from the stations' sessions (queued, charging, then charged while it stays on the
station's cell) and its outcome (``done`` at D, ``depleted`` where it ran out, crossed out),
otherwise ``moving``.
"""

from __future__ import annotations

import functools
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

from arp_agent.world import Cell
from fleet.env.render import COLOURS, ROBOT_MARKS, Robot, draw_grid
from fleet.outputs.atomic import replaced

if TYPE_CHECKING:
    from PIL import Image, ImageDraw, ImageFont

    from fleet.experiments.run_command import RunReport

FPS = 5
GRID_PIXELS = 480
"""The grid's side in a frame, about: cells of ``GRID_PIXELS // size`` pixels, 6 to 32."""
PANEL = 200
"""The side panel's width in pixels."""
ROW = 14
"""A line of the panel, in pixels."""
FRAME_PIXELS = (GRID_PIXELS + PANEL) * GRID_PIXELS
"""A frame's pixels at most (a byte each: frames are palette images until the GIF is written),
unless the panel's list is taller than the grid (a grid under 9 x 9, small anyway)."""
LISTED = 20
"""Robots the panel lists; more are summed up in one line."""
LEGEND = ("moving", "queued", "charging", "charged", "done", "depleted", "station", "destination")

Span = tuple[int, int, str]


def cell_pixels(size: int) -> int:
    """Pixels a cell side of a ``size`` grid gets in a frame."""
    return max(6, min(32, GRID_PIXELS // max(size, 1)))


def spans(report: RunReport) -> dict[str, list[Span]]:
    """Each robot's ``(from, until, status)`` frames queued, charging, or charged (full and
    still on the station's cell) at a station. A visit from SimPy time ``a`` shows from frame
    ``a + 1`` (frame ``t``: after the episode's step ``t``, whose arrivals SimPy takes at time
    ``t - 1``); one still going at the end lasts."""
    end = report.result.ticks
    found: dict[str, list[Span]] = {robot: [] for robot in report.reported}
    for k, records in enumerate(report.sessions):
        at = tuple(report.scenario.stations[k].position)
        for r in records:
            robot = str(r.robot)
            stop = (r.finished if r.finished is not None else end) + 1
            charged = (r.started if r.started is not None else stop - 1) + 1
            found.setdefault(robot, []).extend(
                [(r.arrived + 1, charged, "queued"), (charged, stop, "charging")]
            )
            cells = report.reported[robot].trajectory if robot in report.reported else []
            left = stop
            while left < len(cells) and tuple(cells[left]) == at:
                left += 1
            found[robot].append((stop, left, "charged"))
    return found


def robots_at(report: RunReport, visits: dict[str, list[Span]], t: int) -> list[Robot]:
    """Every robot of the report at tick ``t``, in the report's order."""
    lifelong = report.result.tasks is not None
    found = []
    for robot, record in report.reported.items():
        last = len(record.trajectory) - 1
        step = min(t, last)
        status = next((s for a, b, s in visits.get(robot, ()) if a <= t < b), "moving")
        if t >= last and record.outcome == "depleted":
            status = "depleted"
        elif t >= last and record.success and not lifelong:
            status = "done"
        found.append(Robot(record.trajectory[step], status, record.battery[step]))
    return found


Layers = tuple[frozenset[Cell], list[Cell], list[Cell]]
"""What every frame of an episode draws alike: its obstacles, destinations and stations."""


def layers(report: RunReport) -> Layers:
    """The reported episode's :data:`Layers`, the same for each of its ticks."""
    scenario = report.scenario
    destinations = [c for robot in scenario.robots for c in robot.destinations()]
    return scenario.obstacle_cells(), destinations, [s.position for s in scenario.stations]


def episode_robots(report: RunReport) -> list[list[Robot]]:
    """The robots of every tick of the reported episode (of :func:`robots_at`), in order."""
    visits = spans(report)
    ticks = max((len(r.trajectory) for r in report.reported.values()), default=1)
    return [robots_at(report, visits, t) for t in range(ticks)]


def frame(
    report: RunReport, robots: list[Robot], t: int, fixed: Layers | None = None
) -> Image.Image:
    """The picture of tick ``t`` with ``robots`` (of :func:`robots_at`), as a palette image;
    ``fixed``: the episode's :func:`layers`, if made already."""
    from PIL import Image, ImageDraw

    scenario = report.scenario
    size, cell = scenario.grid.size, cell_pixels(scenario.grid.size)
    obstacles, destinations, stations = fixed if fixed is not None else layers(report)
    grid = draw_grid(size, obstacles, destinations, stations, robots, cell)
    rows = 2 + len(LEGEND) + 1 + min(len(robots), LISTED + 1)
    height = max(grid.shape[0], rows * ROW + 8)
    image = Image.new("RGB", (grid.shape[1] + PANEL, height), (255, 255, 255))
    image.paste(Image.fromarray(grid), (0, 0))
    image.paste(_legend(scenario.name, height), (grid.shape[1], 0))
    draw = ImageDraw.Draw(image)
    draw.fontmode = "1"  # (no anti-aliasing: the frame keeps the palette's colours)
    if cell >= 14:
        _marks(draw, robots, cell)
    _robots(draw, report, robots, t, grid.shape[1] + 8)
    return image.quantize(palette=_palette(), dither=Image.Dither.NONE)


def _marks(draw: ImageDraw.ImageDraw, robots: list[Robot], cell: int) -> None:
    """Each robot's number on its square; on a cell several robots share, their count instead,
    white on black."""
    counts = Counter(robot.cell for robot in robots)
    for i, robot in enumerate(robots):
        x, y = robot.cell
        centre = ((x + 0.5) * cell, (y + 0.45) * cell)
        if (count := counts[robot.cell]) > 1:
            r = cell * 0.32
            draw.ellipse([centre[0] - r, centre[1] - r, centre[0] + r, centre[1] + r], (0, 0, 0))
            counts[robot.cell] = 0  # (one badge a cell)
        elif count == 0:
            continue
        text = str(count) if count > 1 else ROBOT_MARKS[i % len(ROBOT_MARKS)]
        draw.text(centre, text, fill=(255, 255, 255), font=_font(cell // 2), anchor="mm")


@functools.cache
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


@functools.lru_cache(maxsize=1)
def _legend(name: str, height: int) -> Image.Image:
    """The panel's part every frame shares: the scenario's name and what the colours mean."""
    from PIL import Image, ImageDraw

    image = Image.new("RGB", (PANEL, height), (255, 255, 255))
    draw = ImageDraw.Draw(image)
    draw.fontmode = "1"
    draw.text((8, 4), name[:24], fill=(0, 0, 0), font=_font(11))
    for k, status in enumerate(LEGEND):
        y = 4 + (2 + k) * ROW + 4
        _swatch(draw, 8, y, status)
        draw.text((24, y), status, fill=(0, 0, 0), font=_font(11))
    return image


def _robots(draw: ImageDraw.ImageDraw, report: RunReport, robots: list[Robot], t: int, x: int):
    """The tick, and each robot's status and battery, from ``x`` on."""
    draw.text((x, 4 + ROW), f"tick {t} of {report.result.ticks}", fill=(0, 0, 0), font=_font(11))
    y = 4 + (2 + len(LEGEND)) * ROW + 8
    names = list(report.reported)
    for i, robot in enumerate(robots[:LISTED]):
        _swatch(draw, x, y, robot.status)
        mark, name = ROBOT_MARKS[i % len(ROBOT_MARKS)], names[i][:12]
        text = f"{mark} {name} {robot.level:5.1f}% {robot.status}"
        draw.text((x + 16, y), text, fill=(0, 0, 0), font=_font(11))
        y += ROW
    if len(robots) > LISTED:
        out = sum(robot.status == "depleted" for robot in robots[LISTED:])
        more = f"+{len(robots) - LISTED} more, {out} of them ran out"
        draw.text((x + 16, y), more, fill=(0, 0, 0), font=_font(11))


def _swatch(draw: ImageDraw.ImageDraw, x: int, y: int, name: str) -> None:
    draw.rectangle([x, y + 1, x + 11, y + 11], fill=COLOURS[name], outline=(0, 0, 0))
    if name == "depleted":  # (crossed out, as on the grid)
        draw.line([x, y + 1, x + 11, y + 11], fill=COLOURS["cross"])
        draw.line([x, y + 11, x + 11, y + 1], fill=COLOURS["cross"])


def _palette() -> Image.Image:
    """A palette image of the frames' colours: :data:`COLOURS`, white and black."""
    from PIL import Image

    colours = [(255, 255, 255), (0, 0, 0), *dict.fromkeys(COLOURS.values())]
    palette = Image.new("P", (1, 1))
    palette.putpalette([v for colour in colours for v in colour])
    return palette


def write_animation(report: RunReport, path: Path, fps: int = FPS) -> Path:
    """A GIF of the reported episode at ``path``, one frame a tick, whole or not at all."""
    fixed = layers(report)
    frames = [frame(report, robots, t, fixed) for t, robots in enumerate(episode_robots(report))]
    with replaced(path) as temporary:
        frames[0].save(
            temporary,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=round(1000 / fps),
            loop=0,
        )
    return path
