"""The figures of ``fleet run``: routes, battery, station occupancy and a charging Gantt chart
(drawn like :mod:`fleet.reports.figures`, without pyplot); its GIF is
:mod:`fleet.reports.animation`'s.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from fleet.reports.figures import grid_axes, new_figure, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from fleet.experiments.run_command import RunReport

FIGURES = {name: f"{name}.png" for name in ("trajectories", "battery", "stations", "gantt")}

_DPI = 110


def _colour(i: int) -> str:
    return f"C{i % 10}"


STATION = "k"
"""The stations' colour: black, which no robot's colour (``C0``-``C9``) is."""


def _grid(ax: Axes, report: RunReport) -> None:
    """Obstacles, stations (plus), each robot's start (circle) and destinations (stars), with legend
    entries for the start and destination markers (each drawn in its robot's colour)."""
    scenario = report.scenario
    size = scenario.grid.size
    style: dict[str, Any] = {"linestyle": "none", "markersize": 9}
    if obstacles := sorted(scenario.obstacle_cells()):
        ox, oy = zip(*obstacles, strict=True)
        ax.plot(ox, oy, marker="s", color="0.3", label="obstacle", **style)
    sx, sy = zip(*(s.position for s in scenario.stations), strict=True)
    ax.plot(sx, sy, marker="P", color=STATION, label="station", zorder=4, **style)  # (over routes)
    star = {**style, "markersize": 12}
    for i, robot in enumerate(scenario.robots):
        ax.plot(*robot.start, marker="o", mfc="none", color=_colour(i), **style)
        for cell in robot.destinations():
            ax.plot(*cell, marker="*", color=_colour(i), **star)
    ax.plot([], [], marker="o", mfc="none", color="0.5", label="start", **style)
    ax.plot([], [], marker="*", color="0.5", label="destination", **star)
    grid_axes(ax, size, step=max(size // 10, 1))


def trajectories(report: RunReport, path: Path) -> Path:
    """Every robot's route in the reported episode on the grid (o start, * destination, X where
    it ran out, in the robot's colour), y = 0 at the top as the scenario's map is written."""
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
            if record.outcome == "depleted":
                ax.plot(xs[-1], ys[-1], marker="X", color=_colour(i), markersize=10)
    if any(r.outcome == "depleted" for r in report.reported.values()):
        ax.plot([], [], marker="X", color="0.5", linestyle="none", label="ran out of charge")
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
    """Who charged when: per robot, queued spans (light, hatched) and charging spans (solid) in
    their station's colour; an X where a robot ran out of charge, a star where it reached D."""
    from matplotlib.patches import Patch

    fig = new_figure(7, 0.5 * max(len(report.reported), 1) + 1.6)
    ax = fig.add_subplot()
    robots = list(report.reported)
    end = report.result.ticks
    queued: dict[str, Any] = {"alpha": 0.35, "hatch": "///", "linewidth": 0}
    for k, records in enumerate(report.sessions):
        colour = _colour(k)
        for r in records:
            y = robots.index(r.robot) if r.robot in robots else 0
            band = (y - 0.3, 0.6)
            stop = r.finished if r.finished is not None else end
            queued_until = r.started if r.started is not None else stop
            if queued_until > r.arrived:
                spans = [(r.arrived, queued_until - r.arrived)]
                ax.broken_barh(spans, band, facecolor=colour, edgecolor=colour, **queued)
            if r.started is not None and stop > r.started:
                ax.broken_barh([(r.started, stop - r.started)], band, color=colour)
            if r.arrived == stop:
                ax.plot(r.arrived, y, marker="|", color=colour, markersize=10)
    handles = [
        Patch(color=_colour(k), label=f"station {k} charging") for k in range(len(report.sessions))
    ]
    handles.append(
        Patch(facecolor="0.5", edgecolor="0.5", label="queued (station's colour)", **queued)
    )
    handles += _ends(ax, report, robots)
    ax.set_yticks(range(len(robots)), robots, fontsize=7)
    ax.set_ylim(len(robots) - 0.5, -0.5)  # (the first robot on top, as the legend reads)
    ax.set_xlim(0, max(end, 1))
    ax.set_xlabel("tick")
    ax.set_title(f"{report.scenario.name}: charging sessions ({_reported(report)})", fontsize=9)
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))
    return save_figure(fig, path, dpi=_DPI)


def _ends(ax: Axes, report: RunReport, robots: list[str]) -> list:
    """Mark the tick each robot ran out of charge (X) or reached D (star, episodic runs); the
    legend handles of the marks drawn."""
    marks = {"depleted": ("X", "k", "ran out of charge")}
    if report.result.tasks is None:  # (a lifelong "success" is lasting to the horizon)
        marks["success"] = ("*", "0.4", "reached D")
    drawn = {}
    for y, robot in enumerate(robots):
        record = report.reported[robot]
        if (mark := marks.get(record.outcome)) is not None:
            marker, colour, label = mark
            style = {"marker": marker, "color": colour, "linestyle": "none", "markersize": 9}
            drawn[label] = ax.plot(record.steps, y, label=label, **style)[0]
    return list(drawn.values())


def write_run_figures(report: RunReport, out: Path) -> list[Path]:
    """Every figure of :data:`FIGURES` into ``out``; the files written."""
    out.mkdir(parents=True, exist_ok=True)
    return [
        trajectories(report, out / FIGURES["trajectories"]),
        battery(report, out / FIGURES["battery"]),
        stations(report, out / FIGURES["stations"]),
        gantt(report, out / FIGURES["gantt"]),
    ]
