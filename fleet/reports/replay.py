"""``fleet run --animate``'s ``animation.svg``: the GIF's episode as an SVG that any browser
plays (SMIL animation), as POGEMA offers: the grid drawn by :func:`fleet.env.render.draw_grid`
without robots (an embedded PNG), then each robot a square whose cell, status colour and
battery bar change every tick, with its number, and a cross from the tick it ran out."""

from __future__ import annotations

import base64
import io
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape

from fleet.env.render import COLOURS, ROBOT_MARKS, Robot, draw_grid
from fleet.outputs.atomic import write_text
from fleet.reports.animation import FPS, cell_pixels, episode_robots, layers

if TYPE_CHECKING:
    from fleet.experiments.run_command import RunReport


def _rgb(name: str) -> str:
    return "rgb({},{},{})".format(*COLOURS.get(name, COLOURS["moving"]))


def replay_svg(report: RunReport, fps: int = FPS) -> str:
    """The SVG text of the reported episode, a tick every ``1 / fps`` seconds, looping."""
    from PIL import Image

    scenario = report.scenario
    size, cell = scenario.grid.size, cell_pixels(scenario.grid.size)
    frames = episode_robots(report)
    ticks = len(frames)
    grid = draw_grid(size, *layers(report), [], cell)
    png = io.BytesIO()
    Image.fromarray(grid).save(png, "PNG")
    side, margin, bar = size * cell, max(cell // 6, 1), max(cell // 8, 1)
    inner = cell - 2 * margin

    def animate(attribute: str, values: list) -> str:
        joined = ";".join(map(str, values))
        return (
            f'<animate attributeName="{attribute}" values="{joined}" dur="{ticks / fps:g}s" '
            'calcMode="discrete" repeatCount="indefinite"/>'
        )

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{side}" height="{side}">',
        f"<title>{escape(scenario.name)}: {ticks - 1} ticks</title>",
        f'<image width="{side}" height="{side}" '
        f'href="data:image/png;base64,{base64.b64encode(png.getvalue()).decode()}"/>',
    ]
    for i in range(len(frames[0]) if frames else 0):
        track: list[Robot] = [robots[i] for robots in frames]
        xs = [r.cell[0] * cell + margin for r in track]
        ys = [r.cell[1] * cell + margin for r in track]
        full = [round(inner * min(max(r.level, 0.0), 100.0) / 100.0) for r in track]
        out = [int(r.status == "depleted") for r in track]
        x, y = track[-1].cell[0] * cell + margin, track[-1].cell[1] * cell + margin
        at = f'x="{xs[0]}" y="{ys[0]}"'  # (where a viewer without SMIL shows it)
        parts += [
            f'<rect {at} width="{inner}" height="{inner}">{animate("x", xs)}{animate("y", ys)}'
            f"{animate('fill', [_rgb(r.status) for r in track])}</rect>",
            f'<rect {at} height="{bar}" fill="{_rgb("battery")}">{animate("x", xs)}'
            f"{animate('y', [v + inner - bar for v in ys])}{animate('width', full)}</rect>",
            f'<text x="{xs[0] + inner // 2}" y="{ys[0] + inner // 2}" font-size="{cell // 2}" '
            'fill="white" text-anchor="middle" '
            f'dominant-baseline="central">{ROBOT_MARKS[i % len(ROBOT_MARKS)]}'
            f"{animate('x', [v + inner // 2 for v in xs])}"
            f"{animate('y', [v + inner // 2 for v in ys])}</text>",
            f'<path d="M{x},{y}l{inner},{inner}M{x + inner},{y}l{-inner},{inner}" opacity="0" '
            f'stroke="black" stroke-width="{max(inner // 8, 1)}">{animate("opacity", out)}</path>',
        ]
    return "\n".join([*parts, "</svg>\n"])


def write_replay(report: RunReport, path: Path, fps: int = FPS) -> Path:
    """:func:`replay_svg` at ``path``, whole or not at all."""
    return write_text(path, replay_svg(report, fps))
