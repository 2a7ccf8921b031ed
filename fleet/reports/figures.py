"""The paper's Figures 3-7 drawn from our runs, as PNG files (seed 0 of every scenario).

Matplotlib is imported inside the functions and figures are drawn on ``matplotlib.figure.Figure``
objects, never through pyplot: no GUI backend is chosen and no global state is left behind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arp_agent.records import EpisodeRecord, RunResult
from fleet.outputs.atomic import replaced

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from fleet.experiments.reproduce import ScenarioRuns

FIGURE_NAMES: dict[str, str] = {
    "fig3": "fig3_epochs.png",
    "fig4": "fig4_battery.png",
    "fig5": "fig5_actions.png",
    "fig6": "fig6_reward.png",
    "fig7": "fig7_trajectories.png",
    "fig7_all": "fig7_overview.png",
}

_DPI = 120


def new_figure(width: float, height: float, layout: str | None = "constrained") -> Figure:
    """A matplotlib Figure made without pyplot (no backend chosen); ``layout=None``: no layout."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout=layout)


def save_figure(fig: Figure, path: Path, dpi: int = _DPI) -> Path:
    """Write ``fig`` as a PNG at ``path``, whole or not at all; return the path."""
    with replaced(path) as temporary:
        fig.savefig(temporary, dpi=dpi, format="png")
    return path


def _run(s: ScenarioRuns, method: str, seed: int) -> RunResult | None:
    runs = s.runs.get(method, [])
    return runs[seed] if seed < len(runs) else None


def fig3_epochs(scenarios: Sequence[ScenarioRuns], path: Path) -> Path:
    """Fig. 3: epochs to five successes per scenario, FQL and QL bars (mean over seeds) on a log
    axis; a bar with runs that did not converge (counted with the episodes they ran, up to the
    cap) is hatched and labelled "n.c." with how many of its seeds did not."""
    fig = new_figure(8, 3.8)
    ax = fig.add_subplot()
    shown = [m for m in ("fql", "ql") if any(m in s.runs for s in scenarios)]
    width = 0.8 / max(len(shown), 1)
    for j, method in enumerate(shown):
        runs = [s.runs.get(method, []) for s in scenarios]
        means = [sum(r.epochs for r in rs) / len(rs) if rs else 0.0 for rs in runs]
        offsets = [i + (j - (len(shown) - 1) / 2) * width for i in range(len(scenarios))]
        failed = [sum(not r.converged for r in rs) for rs in runs]
        bars = ax.bar(offsets, means, width, label=method.upper(), color=f"C{j}")
        for bar, mean, rs, nc in zip(bars, means, runs, failed, strict=True):
            if nc:
                bar.set(hatch="///", edgecolor="white", alpha=0.6)
                xi = bar.get_x() + bar.get_width() / 2
                label = f"n.c.\n{nc}/{len(rs)}"
                ax.annotate(label, (xi, mean), ha="center", va="bottom", fontsize=6)
    title = "Fig. 3: epochs until the 5th successful episode (mean over seeds)"
    _scenario_axis(ax, scenarios, "epochs to 5 successes (log)", title)
    ax.set_yscale("log")
    top = max((b.get_height() for b in ax.patches), default=1.0)
    ax.set_ylim(1, max(top, 1.0) * 3)  # (room for the n.c. labels below the title)
    if shown:
        from matplotlib.patches import Patch

        handles, _ = ax.get_legend_handles_labels()
        nc = Patch(
            facecolor="0.6",
            hatch="///",
            edgecolor="white",
            label="n.c. k/n: k of n seeds ran to the cap",
        )
        ax.legend(handles=[*handles, nc], fontsize=7, loc="upper left", ncols=3)
    return save_figure(fig, path)


def _scenario_axis(ax: Axes, scenarios: Sequence[ScenarioRuns], ylabel: str, title: str) -> None:
    ax.set_xticks(range(len(scenarios)), [s.label for s in scenarios])
    ax.set_xlabel("scenario")
    ax.set_ylabel(ylabel)
    ax.set_title(title)


def fig4_battery(scenarios: Sequence[ScenarioRuns], path: Path, seed: int = 0) -> Path:
    """Fig. 4: battery level against step in the reported FQL episode, one line per scenario."""
    from matplotlib import colormaps

    fig = new_figure(7, 4)
    ax = fig.add_subplot()
    colours = colormaps["tab20"]  # a colour of its own for each of up to 20 scenarios
    for k, s in enumerate(scenarios):
        run = _run(s, "fql", seed)
        if run is not None and run.reported.battery:
            battery = run.reported.battery
            # No 5th success: its last episode is shown, dashed, and the legend says so.
            style = {"marker": "."} if run.converged else {"linestyle": "--"}
            label = s.label if run.converged else f"{s.label} (n.c.)"
            ax.plot(range(len(battery)), battery, label=label, color=colours(k % 20), **style)
    ax.set_xlabel("step")
    ax.set_ylabel("battery level (%)")
    ax.set_ylim(0, 105)
    ax.set_title("Fig. 4: battery in the 5th successful FQL episode (n.c.: the last, dashed)")
    if ax.lines:
        ax.legend(title="scenario", fontsize=7, ncols=3)
    return save_figure(fig, path)


def fig5_actions(scenarios: Sequence[ScenarioRuns], path: Path, seed: int = 0) -> Path:
    """Fig. 5: a1/a2 counts per scenario in the reported FQL episode, stacked bars."""
    fig = new_figure(8, 3.5)
    ax = fig.add_subplot()
    shown = [_run(s, "fql", seed) for s in scenarios]
    a1 = [r.reported.a1 if r else 0 for r in shown]
    a2 = [r.reported.a2 if r else 0 for r in shown]
    ax.bar(range(len(scenarios)), a1, label="a1 (go to D)")
    ax.bar(range(len(scenarios)), a2, bottom=a1, label="a2 (go to BCS)")
    for xi, r in enumerate(shown):
        if r is not None and not r.converged:  # no 5th success: its last episode is shown
            top = r.reported.a1 + r.reported.a2
            ax.annotate("n.c.", (xi, top), ha="center", va="bottom", rotation=90, fontsize=7)
    title = "Fig. 5: actions in the 5th successful FQL episode (n.c.: the last episode)"
    _scenario_axis(ax, scenarios, "times chosen", title)
    ax.legend()
    return save_figure(fig, path)


def fig6_reward(scenarios: Sequence[ScenarioRuns], path: Path, seed: int = 0) -> Path:
    """Fig. 6: reward accumulated over the whole FQL training run, per scenario."""
    fig = new_figure(8, 3.5)
    ax = fig.add_subplot()
    runs = [_run(s, "fql", seed) for s in scenarios]
    totals = [r.run_reward if r else 0.0 for r in runs]
    ax.bar(range(len(scenarios)), totals, color="tab:green")
    for xi, (r, total) in enumerate(zip(runs, totals, strict=True)):
        if r is not None and not r.converged:  # trained to the episode cap, never converging
            ax.annotate("n.c.", (xi, max(total, 0.0)), ha="center", va="bottom", fontsize=7)
    title = "Fig. 6: reward accumulated over FQL training (n.c.: to the episode cap)"
    _scenario_axis(ax, scenarios, "accumulated reward", title)
    return save_figure(fig, path)


def draw_route(ax: Axes, s: ScenarioRuns, episode: EpisodeRecord | None, title: str) -> None:
    """Fig. 7's elements on ``ax``: obstacles (squares), BCS (cross), D (star), start (o), route."""
    world = s.world
    style: dict[str, Any] = {"linestyle": "none", "markersize": 9}
    if world.obstacles:
        ox, oy = zip(*sorted(world.obstacles), strict=True)
        ax.plot(ox, oy, marker="s", color="0.3", label="obstacle", **style)
    if episode is not None and episode.trajectory:
        tx, ty = zip(*episode.trajectory, strict=True)
        ax.plot(tx, ty, marker="o", markersize=4, color="tab:blue", label="route")
    ax.plot(*world.station, marker="X", color="tab:red", label="BCS", **style)
    star = {**style, "markersize": 13}
    ax.plot(*world.destination, marker="*", color="tab:orange", label="D", **star)
    ax.plot(*world.start, marker="o", mfc="none", color="k", label="start", **style)
    grid_axes(ax, world.size)
    ax.set_title(title, fontsize=9)


def grid_axes(ax: Axes, size: int, step: int = 1) -> None:
    """Fit ``ax`` to a square grid of ``size`` cells a side, ticks every ``step`` cells, y = 0 at
    the top as scenario maps, ``render('ansi')`` and ``rgb_array`` draw it."""
    ax.set_xlim(-0.5, size - 0.5)
    ax.set_ylim(size - 0.5, -0.5)
    ax.set_xlabel("x", fontsize=7, labelpad=1)
    ax.set_ylabel("y (0 at the top)", fontsize=7, labelpad=1)
    ax.set_xticks(range(0, size, step))
    ax.set_yticks(range(0, size, step))
    ax.tick_params(labelsize=6)
    ax.grid(True, linewidth=0.3)
    ax.set_aspect("equal")


def _route_title(s: ScenarioRuns, method: str | None, episode: EpisodeRecord | None) -> str:
    if method is None or episode is None:
        return f"scenario {s.label}: no run"
    name = "" if method == "fql" else f" ({method})"
    text = f"scenario {s.label}{name}: {episode.steps} steps, BL {episode.final_bl:.1f}"
    # A run without its 5th success reports its last episode: say how that one ended.
    return text if episode.success else f"{text} ({episode.outcome})"


def fig7_routes(
    scenarios: Sequence[ScenarioRuns], path: Path, seed: int = 0, columns: int = 3
) -> Path:
    """Fig. 7: the grid and the reported FQL route of each scenario given, ``columns`` per row
    (another method's route where FQL was not run)."""
    rows = max(math.ceil(len(scenarios) / columns), 1)
    fig = _panel_grid(columns, rows)
    for i, s in enumerate(scenarios):
        ax = fig.add_subplot(rows, columns, i + 1)
        method = "fql" if "fql" in s.runs else next(iter(s.runs), None)  # FQL's, like the paper
        run = _run(s, method, seed) if method else None
        episode = run.reported if run else None
        draw_route(ax, s, episode, _route_title(s, method, episode))
    if scenarios:
        handles, names = fig.axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="lower center", ncols=len(names), fontsize=8)
    return save_figure(fig, path)


def _panel_grid(columns: int, rows: int, width: float = 3.2, height: float = 3.4) -> Figure:
    """A figure for ``columns`` x ``rows`` map panels of ``width`` x ``height`` inches, with
    fixed margins in inches for a title above each panel, tick labels and the legend below."""
    legend, title, ticks, side = 0.45, 0.3, 0.3, 0.1  # inches
    fig_width, fig_height = width * columns, height * rows + legend
    fig = new_figure(fig_width, fig_height, layout=None)
    fig.subplots_adjust(
        left=ticks / fig_width,
        right=1 - side / fig_width,
        bottom=(legend + ticks) / fig_height,
        top=1 - title / fig_height,
        wspace=(ticks + side) / (width - ticks - side),
        hspace=(title + ticks) / (height - title - ticks),
    )
    return fig


def write_figures(
    scenarios: Sequence[ScenarioRuns], out_dir: Path, seed: int = 0, showcase: int = 3
) -> list[Path]:
    """Write Figures 3-7 into ``out_dir``; Fig. 7 shows the first ``showcase`` scenarios like the
    paper, and its overview all of them. Returns the files written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        fig3_epochs(scenarios, out_dir / FIGURE_NAMES["fig3"]),
        fig4_battery(scenarios, out_dir / FIGURE_NAMES["fig4"], seed),
        fig5_actions(scenarios, out_dir / FIGURE_NAMES["fig5"], seed),
        fig6_reward(scenarios, out_dir / FIGURE_NAMES["fig6"], seed),
        fig7_routes(scenarios[:showcase], out_dir / FIGURE_NAMES["fig7"], seed),
        fig7_routes(scenarios, out_dir / FIGURE_NAMES["fig7_all"], seed, columns=5),
    ]
