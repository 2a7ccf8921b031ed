"""The figures of a scheduling sweep (docs/scheduling.md): metrics against the task rate.

Read from a sweep's ``results.csv`` alone. The task rate (``tasks.rate``) is the x axis; a
panel per fleet size (``robots.count``, columns) and per value of every other varied axis
(rows, such as ``stations.count``); a line per method, the ``policy`` with its ``dispatch``;
the line is the mean over the replicates (``seed`` and any ``...seed`` axis), the band their
range (lowest to highest); each method has its own marker and line style.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from fleet.reports.figures import new_figure
from fleet.reports.sweep_plots import (
    FLEET_SIZE,
    MARKERS,
    SPREAD,
    combinations,
    draw_spread,
    number,
    read_rows,
    save_small,
    select,
    spread,
    values_of,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

TASK_RATE = "tasks.rate"
"""The axis every scheduling figure is drawn against."""

METHOD_AXES = ("policy", "dispatch")
"""The axes a method is made of: one line per combination."""

SCHEDULING_METRICS = ("throughput", "task_wait_p95", "depleted", "idle_share")
"""What the figures show: tasks done per 100 ticks, the wait from release to assignment (p95),
robots that ran out, the share of robot-ticks with nothing to do."""

Row = dict[str, str]


def plot_scheduling(
    results: Path, out: Path, metrics: Sequence[str] = SCHEDULING_METRICS
) -> list[Path]:
    """Draw ``out/scheduling_<metric>.png`` for each metric; the paths written, ``[]`` unless
    the results have a ``tasks.rate`` column and a row."""
    axes, rows = read_rows(results)
    if TASK_RATE not in axes or not rows:
        return []
    methods = [key for key in METHOD_AXES if key in axes]
    replicates = [key for key in axes if key == "seed" or key.endswith(".seed")]
    placed = {TASK_RATE, FLEET_SIZE, *methods, *replicates}
    facets = [key for key in axes if key not in placed and len(values_of(rows, key)) > 1]
    return [
        save_small(metric_figure(rows, methods, facets, metric), out / f"scheduling_{metric}.png")
        for metric in metrics
    ]


def metric_figure(
    rows: Sequence[Row], methods: Sequence[str], facets: Sequence[str], metric: str
) -> Figure:
    """``metric`` against the task rate: a column per fleet size, a row per combination of
    ``facets``, a line (mean) and a band (range over the replicates) per method."""
    sizes = values_of(rows, FLEET_SIZE) if rows and FLEET_SIZE in rows[0] else [""]
    combos = combinations(rows, facets)
    figure = new_figure(2.8 * len(sizes) + 2.6, 2.3 * len(combos) + 0.8)
    panels = figure.subplots(len(combos), len(sizes), squeeze=False, sharex=True, sharey=True)
    labels = combinations(rows, methods)
    for (r, combo), (c, size) in itertools.product(enumerate(combos), enumerate(sizes)):
        panel = panels[r, c]
        where = {**combo, **({FLEET_SIZE: size} if size else {})}
        for i, method in enumerate(labels):
            x, found = _by_rate(select(rows, {**where, **method}), metric)
            name = " + ".join(method.values())
            style = {"marker": MARKERS[i % len(MARKERS)], "ms": 3, "linestyle": _STYLES[i % 3]}
            draw_spread(panel, x, found, f"C{i}", name, **style)
        panel.set_title(f"{size} robots" if r == 0 and size else "", fontsize=9)
        if c == 0:
            row_label = ", ".join(f"{_short(k)} {v}" for k, v in combo.items())
            panel.set_ylabel(f"{row_label}\n{_label(metric)}" if row_label else _label(metric))
        panel.set_xlabel("tasks per tick", fontsize=8)
        panel.tick_params(labelsize=7)
        panel.grid(alpha=0.3)
    figure.suptitle(f"{_label(metric)} against the task rate", fontsize=10)
    handles, names = panels[0, 0].get_legend_handles_labels()
    if handles:
        figure.legend(
            handles,
            names,
            title=f"method (mean;\n{SPREAD})",
            loc="outside right upper",
            fontsize=8,
        )
    return figure


def _by_rate(rows: Sequence[Row], metric: str) -> tuple[list[float], list[tuple[float, ...]]]:
    """The task rates of ``rows`` and the :func:`spread` of ``metric`` at each."""
    by_rate: dict[float, list[float]] = {}
    for row in rows:
        by_rate.setdefault(float(row[TASK_RATE]), []).append(number(row[metric]))
    rates = sorted(by_rate)
    return rates, [spread(by_rate[rate]) for rate in rates]


_STYLES = ("-", "--", ":")


def _short(key: str) -> str:
    return key.rsplit(".", 1)[-1] if not key.endswith(".count") else key.split(".")[0]


LABELS = {"throughput": "tasks done per 100 ticks", "task_wait_p95": "task wait p95 (ticks)"}


def _label(metric: str) -> str:
    return LABELS.get(metric, metric.replace("_", " "))
