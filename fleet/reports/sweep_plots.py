"""The figures of a contention sweep (docs/contention.md): metrics against fleet size.

Read from a sweep's ``results.csv`` alone, so any finished or partial sweep can be drawn again.
The fleet size (``robots.count``) is the x axis, a ``...chargers`` axis gives a line per charger
count, ``policy`` a column per method, every other axis a row per value or combination; ``seed``
is averaged over: a line is the mean over the seeds, its band their range (lowest to highest).
Drawn like :mod:`fleet.reports.figures`, without pyplot.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fleet.outputs.atomic import replaced
from fleet.reports.figures import new_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

FLEET_SIZE = "robots.count"
"""The axis every contention figure is drawn against."""

DEPLETION_RATE = "depletion_rate"
"""``depleted`` / ``robots`` of each row, so that fleets of every size compare."""

CONTENTION_METRICS = ("wait_mean", "wait_p95", DEPLETION_RATE, "completion_rate", "utilisation")
"""What the figures show: :data:`fleet.experiments.metrics.METRICS` and :data:`DEPLETION_RATE`."""

OVERVIEW = "contention.png"
"""Every metric (rows) for every policy (columns) in one figure."""

DPI = 100
"""Small files: the study's figures are kept in the repository."""

PALETTE = 128
"""Colours of a saved figure: enough for its lines and their anti-aliased edges."""

_STYLES = ("-", "--", ":", "-.")
"""Line styles of the overview's row facets; with more combinations than this it averages."""

MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
"""A marker per line of a panel, so that lines lying on each other stay told apart."""

SPREAD = "band: range over seeds"
"""What a line's band shows, as the legends say."""

Row = dict[str, str]


@dataclass(frozen=True)
class Facets:
    """Which column of the results goes where in a figure."""

    lines: str | None
    """One line per value (the charger count), or ``None``: one line."""
    columns: str | None
    """One column of panels per value (``policy``)."""
    rows: tuple[str, ...]
    """One row of panels per combination of these axes' values (a discipline)."""


def read_rows(results: Path) -> tuple[list[str], list[Row]]:
    """The grid's axes (the columns between ``run_id`` and ``run_seed``) and every row."""
    with results.open(encoding="utf-8", newline="") as file:
        reader = csv.DictReader(file)
        rows = list(reader)
        header = list(reader.fieldnames or ())
    axes = header[1 : header.index("run_seed")] if "run_seed" in header else []
    return axes, rows


def facets_of(axes: Sequence[str], rows: Sequence[Row]) -> Facets:
    """The facets for ``axes``: lines by chargers, columns by policy, rows by every other axis
    with more than one value in ``rows`` (one value needs no row of its own)."""
    lines = next((key for key in axes if key.endswith("chargers")), None)
    columns = "policy" if "policy" in axes else None
    placed = {FLEET_SIZE, "seed", lines, columns}
    varied = [key for key in axes if key not in placed and len(values_of(rows, key)) > 1]
    return Facets(lines, columns, tuple(varied))


def plot_contention(
    results: Path, out: Path, metrics: Sequence[str] = CONTENTION_METRICS
) -> list[Path]:
    """Draw ``out/contention.png`` (the overview) and ``out/contention_<metric>.png`` for each
    metric (a panel per policy and row facet); the paths written, ``[]`` unless the results
    have a ``robots.count`` column and a row."""
    axes, rows = read_rows(results)
    if FLEET_SIZE not in axes or not rows:
        return []
    facets = facets_of(axes, rows)
    paths = [save_small(overview_figure(rows, facets, metrics), out / OVERVIEW)]
    for metric in metrics:
        figure = metric_figure(rows, facets, metric)
        paths.append(save_small(figure, out / f"contention_{metric}.png"))
    return paths


def save_small(figure: Figure, path: Path) -> Path:
    """Write ``figure`` at :data:`DPI` as a PNG of :data:`PALETTE` colours; return the path."""
    from PIL import Image  # matplotlib's own dependency

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    with Image.open(buffer) as image, replaced(path) as temporary:
        image.convert("RGB").quantize(colors=PALETTE).save(temporary, "PNG", optimize=True)
    return path


def metric_figure(rows: Sequence[Row], facets: Facets, metric: str) -> Figure:
    """``metric`` against fleet size: a column per policy, a row per combination of the row
    facets, a line per charger count; means over seeds."""
    columns = values_of(rows, facets.columns)
    combos = combinations(rows, facets.rows)
    figure = new_figure(3.0 * len(columns) + 0.6, 2.3 * len(combos) + 0.6)
    panels = figure.subplots(len(combos), len(columns), squeeze=False, sharex=True, sharey=True)
    for (r, combo), (c, column) in itertools.product(enumerate(combos), enumerate(columns)):
        where = {**_pair(facets.columns, column), **combo}
        for i, (label, x, found) in enumerate(_lines(select(rows, where), facets.lines, metric)):
            style = {"marker": MARKERS[i % len(MARKERS)], "linestyle": _STYLES[i % len(_STYLES)]}
            draw_spread(panels[r, c], x, found, f"C{i}", label, **style)
        row_label = ", ".join(combo.values())
        ylabel = f"{row_label}\n{_label(metric)}" if row_label else _label(metric)
        _style_panel(panels[r, c], column if r == 0 else "", ylabel if c == 0 else None)
    _from_zero(panels.flat)
    figure.suptitle(f"{_label(metric)} against fleet size (mean over seeds, {SPREAD})", fontsize=11)
    _legend(figure, panels[0, 0], facets.lines and _short(facets.lines))
    return figure


def overview_figure(rows: Sequence[Row], facets: Facets, metrics: Sequence[str]) -> Figure:
    """Every metric (a row each) against fleet size, a column per policy, a colour per charger
    count and a line style per combination of the row facets (averaged if more than four)."""
    columns = values_of(rows, facets.columns)
    combos = combinations(rows, facets.rows)
    if len(combos) > len(_STYLES):
        combos = [{}]
    figure = new_figure(3.0 * len(columns) + 0.6, 2.0 * len(metrics) + 0.8)
    panels = figure.subplots(len(metrics), len(columns), squeeze=False, sharex=True, sharey="row")
    for (r, metric), (c, column) in itertools.product(enumerate(metrics), enumerate(columns)):
        panel = panels[r, c]
        for combo, style in zip(combos, _STYLES, strict=False):
            mine = select(rows, {**combo, **_pair(facets.columns, column)})
            for i, (label, x, found) in enumerate(_lines(mine, facets.lines, metric)):
                name = ", ".join([label, *combo.values()]) if combo else label
                marker = MARKERS[i % len(MARKERS)]
                draw_spread(panel, x, found, f"C{i}", name, marker=marker, ms=3, linestyle=style)
        _style_panel(panel, column if r == 0 else "", _label(metric) if c == 0 else None)
    for row in panels:
        _from_zero(row)
    figure.suptitle(f"Contention against fleet size (mean over seeds, {SPREAD})", fontsize=11)
    parts = [_short(facets.lines)] if facets.lines else []
    title = " / ".join([*parts, *map(_short, facets.rows)])
    _legend(figure, panels[0, 0], title or None)
    return figure


def _lines(
    rows: Sequence[Row], group: str | None, metric: str
) -> list[tuple[str, list[float], list[tuple[float, float, float]]]]:
    """``(label, fleet sizes, spread of metric)`` for each value of the ``group`` column."""
    found = []
    for label in values_of(rows, group) or [""]:
        by_size: dict[float, list[float]] = {}
        for row in select(rows, _pair(group, label)):
            by_size.setdefault(float(row[FLEET_SIZE]), []).append(_value(row, metric))
        sizes = sorted(by_size)
        found.append((label, sizes, [spread(by_size[size]) for size in sizes]))
    return found


def spread(values: Sequence[float]) -> tuple[float, float, float]:
    """``(mean, lowest, highest)`` of the defined (finite) ``values``; NaN if none is."""
    found = np.array(values, dtype=float)
    found = found[np.isfinite(found)]
    if not found.size:
        return math.nan, math.nan, math.nan
    return float(found.mean()), float(found.min()), float(found.max())


def draw_spread(
    panel: Axes,
    x: Sequence[float],
    found: Sequence[tuple[float, float, float]],
    colour: str,
    label: str,
    **style: Any,
) -> None:
    """A line through the means of ``found`` (of :func:`spread`) and a band over their range."""
    mean, low, high = zip(*found, strict=True) if found else ((), (), ())
    panel.plot(x, mean, color=colour, label=label, **style)
    panel.fill_between(x, low, high, color=colour, alpha=0.15, linewidth=0)


def _style_panel(panel: Axes, title: str, ylabel: str | None) -> None:
    panel.set_title(title, fontsize=9)
    if ylabel is not None:
        panel.set_ylabel(ylabel, fontsize=9)
    panel.set_xscale("log", base=2)
    if sizes := sorted({x for line in panel.get_lines() for x in line.get_xdata()}):
        panel.set_xticks(sizes, [f"{s:g}" for s in sizes])
    panel.set_xlabel("robots", fontsize=8)
    panel.tick_params(labelsize=7)
    panel.grid(alpha=0.3)


def _from_zero(panels: Iterable[Axes]) -> None:
    """One y range from 0 for panels sharing their y axis, over all their lines and bands (a
    limit set panel by panel would freeze the shared top at the first panel's data)."""
    panels = list(panels)
    values = [y for panel in panels for line in panel.get_lines() for y in line.get_ydata()]
    bands = (path.vertices[:, 1] for p in panels for c in p.collections for path in c.get_paths())
    values += [y for band in bands for y in band]
    top = max((float(y) for y in values if np.isfinite(y)), default=0.0)
    for panel in panels:
        panel.set_ylim(0, top * 1.05 if top > 0 else 1.0)


def _legend(figure: Figure, panel: Axes, title: str | None) -> None:
    handles, labels = panel.get_legend_handles_labels()
    if handles and (len(handles) > 1 or labels[0]):
        figure.legend(handles, labels, title=title, loc="outside right upper", fontsize=8)


def values_of(rows: Sequence[Row], key: str | None) -> list[str]:
    """The distinct values of column ``key`` in ``rows``, numbers in numeric order."""
    if key is None:
        return [""]
    values = list(dict.fromkeys(row[key] for row in rows))
    try:
        return sorted(values, key=float)
    except ValueError:
        return values  # names keep the sweep's order


def combinations(rows: Sequence[Row], keys: Sequence[str]) -> list[dict[str, str]]:
    """Each combination of the ``keys`` columns' values found in ``rows`` (``[{}]``: none)."""
    found = dict.fromkeys(tuple(row[key] for key in keys) for row in rows)
    return [dict(zip(keys, values, strict=True)) for values in found] or [{}]


def select(rows: Sequence[Row], where: dict[str, str]) -> list[Row]:
    return [row for row in rows if all(row[key] == value for key, value in where.items())]


def _pair(key: str | None, value: str) -> dict[str, str]:
    return {key: value} if key is not None else {}


def number(text: str) -> float:
    """A metric read back from a results CSV: an empty field (undefined) is NaN."""
    return float(text) if text else math.nan


def _value(row: Row, metric: str) -> float:
    """``metric`` of one row, :data:`DEPLETION_RATE` worked out from its two columns."""
    if metric == DEPLETION_RATE:
        robots = float(row["robots"])
        return float(row["depleted"]) / robots if robots > 0 else math.nan
    return number(row[metric])


def _short(key: str) -> str:
    """``stations[0].discipline`` -> ``discipline``: the last step names the field."""
    return key.rsplit(".", 1)[-1]


def _label(metric: str) -> str:
    return metric.replace("_", " ")
