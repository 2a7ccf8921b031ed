"""The figures of ``fleet run``: routes, battery, station occupancy, a charging Gantt chart, and
an optional GIF of the robots moving (drawn like :mod:`fleet.reports.figures`, without pyplot).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from fleet.outputs.atomic import replaced
from fleet.reports.figures import grid_axes, new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fleet.experiments.run_command import RunReport

FIGURES = {name: f"{name}.png" for name in ("trajectories", "battery", "stations", "gantt")}

_DPI = 110
_GIF_DPI = 70


def _colour(i: int) -> str:
    return f"C{i % 10}"


def _grid(ax: Axes, report: RunReport) -> None:
    """Obstacles, stations, each robot's start (circle) and destinations (stars)."""
    scenario = report.scenario
    size = scenario.grid.size
    style: dict[str, Any] = {"linestyle": "none", "markersize": 9}
    if obstacles := sorted(scenario.obstacle_cells()):
        ox, oy = zip(*obstacles, strict=True)
        ax.plot(ox, oy, marker="s", color="0.3", label="obstacle", **style)
    sx, sy = zip(*(s.position for s in scenario.stations), strict=True)
    ax.plot(sx, sy, marker="X", color="tab:red", label="station", **style)
    for i, robot in enumerate(scenario.robots):
        ax.plot(*robot.start, marker="o", mfc="none", color=_colour(i), **style)
        for cell in robot.destinations():
            ax.plot(*cell, marker="*", color=_colour(i), **{**style, "markersize": 12})
    grid_axes(ax, size, step=max(size // 10, 1))


def trajectories(report: RunReport, path: Path) -> Path:
    """Every robot's route in the reported episode on the grid (o start, * destination)."""
    fig = new_figure(6, 6.4)
    ax = fig.add_subplot()
    _grid(ax, report)
    n = max(len(report.reported), 1)
    for i, (robot, record) in enumerate(report.reported.items()):
        if record.trajectory:
            # A small offset per robot keeps shared cells' routes apart.
            off = (i - (n - 1) / 2) * 0.08
            tx, ty = zip(*record.trajectory, strict=True)
            xs, ys = [x + off for x in tx], [y + off for y in ty]
            label = f"{robot} ({report.methods[robot]}, {record.outcome})"
            ax.plot(xs, ys, marker="o", markersize=3, color=_colour(i), label=label)
    ax.set_title(f"{report.scenario.name}: routes ({_reported(report)})", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.06), ncols=2)
    return save_figure(fig, path, dpi=_DPI)


def _reported(report: RunReport) -> str:
    return f"episode {report.episodes}, the last"


def battery(report: RunReport, path: Path) -> Path:
    """Battery level against step, one line per robot."""
    fig = new_figure(7, 4)
    ax = fig.add_subplot()
    for i, (robot, record) in enumerate(report.reported.items()):
        ax.plot(range(len(record.battery)), record.battery, color=_colour(i), label=robot)
    ax.set_xlabel("step")
    ax.set_ylabel("battery level (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"{report.scenario.name}: battery ({_reported(report)})", fontsize=9)
    ax.legend(fontsize=7)
    return save_figure(fig, path, dpi=_DPI)


def stations(report: RunReport, path: Path) -> Path:
    """Queue length and chargers in use over time, one panel per station (step functions)."""
    count = max(len(report.occupancy), 1)
    fig = new_figure(7, 2.2 * count + 0.6)
    end = report.result.ticks
    for k, samples in enumerate(report.occupancy):
        ax = fig.add_subplot(count, 1, k + 1)
        ts = [t for t, _, _ in samples] + [max(end, samples[-1][0])]
        queue = [q for _, q, _ in samples]
        in_use = [u for _, _, u in samples]
        ax.stairs(queue, ts, label="queue length", color="tab:orange", linewidth=1.5)
        ax.stairs(in_use, ts, label="chargers in use", color="tab:blue", linewidth=1.5)
        chargers = report.result.chargers[k]
        ax.axhline(chargers, color="0.5", linestyle=":", linewidth=1, label="chargers")
        ax.set_title(f"station {k} at {tuple(report.scenario.stations[k].position)}", fontsize=8)
        ax.set_ylabel("robots")
        ax.set_ylim(bottom=0)
        if k == 0:
            ax.legend(fontsize=7, loc="upper right")
    fig.axes[-1].set_xlabel("tick")
    return save_figure(fig, path, dpi=_DPI)


def gantt(report: RunReport, path: Path) -> Path:
    """Who charged when: per robot, queued spans (light) and charging spans (dark), by station."""
    fig = new_figure(7, 0.5 * max(len(report.reported), 1) + 1.4)
    ax = fig.add_subplot()
    robots = list(report.reported)
    end = report.result.ticks
    for k, records in enumerate(report.sessions):
        colour = _colour(k)
        for r in records:
            y = robots.index(r.robot) if r.robot in robots else 0
            band = (y - 0.3, 0.6)
            stop = r.finished if r.finished is not None else end
            queued_until = r.started if r.started is not None else stop
            if queued_until > r.arrived:
                queued = [(r.arrived, queued_until - r.arrived)]
                ax.broken_barh(queued, band, color=colour, alpha=0.3)
            if r.started is not None and stop > r.started:
                ax.broken_barh([(r.started, stop - r.started)], band, color=colour)
            if r.arrived == stop:
                ax.plot(r.arrived, y, marker="|", color=colour, markersize=10)
    for k in range(len(report.sessions)):
        ax.bar(0, 0, color=_colour(k), label=f"station {k} charging")
    ax.bar(0, 0, color="0.5", alpha=0.3, label="queued")
    ax.set_yticks(range(len(robots)), robots, fontsize=7)
    ax.set_xlim(0, max(end, 1))
    ax.set_xlabel("tick")
    ax.set_title(f"{report.scenario.name}: charging sessions ({_reported(report)})", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return save_figure(fig, path, dpi=_DPI)


def write_run_figures(report: RunReport, out: Path) -> list[Path]:
    """Every figure of :data:`FIGURES` into ``out``; the files written."""
    out.mkdir(parents=True, exist_ok=True)
    return [
        trajectories(report, out / FIGURES["trajectories"]),
        battery(report, out / FIGURES["battery"]),
        stations(report, out / FIGURES["stations"]),
        gantt(report, out / FIGURES["gantt"]),
    ]


def write_animation(report: RunReport, path: Path, fps: int = 5) -> Path:
    """A GIF of the reported episode, one frame per step (needs Pillow)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 4.2))  # fixed margins: a layout would be redone every frame
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.06, top=0.93)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _grid(ax, report)
    paths = [r.trajectory for r in report.reported.values()]
    frames = max((len(p) for p in paths), default=1)
    dots = [
        ax.plot([], [], marker="o", markersize=10, color=_colour(i), linestyle="none")[0]
        for i in range(len(paths))
    ]
    title = ax.set_title("", fontsize=9)

    def draw(frame: int) -> list:
        for dot, cells in zip(dots, paths, strict=True):
            if cells:
                x, y = cells[min(frame, len(cells) - 1)]
                dot.set_data([x], [y])
        title.set_text(f"{report.scenario.name}: step {frame}")
        return [*dots, title]

    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    with replaced(path) as temporary:
        animation.save(temporary, writer=PillowWriter(fps=fps), dpi=_GIF_DPI)
    return path
