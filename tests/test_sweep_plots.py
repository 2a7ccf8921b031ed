"""The contention figures: a panel per policy and discipline, a line per charger count, the
mean over seeds; files written only for a sweep with a fleet-size axis."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import matplotlib.image
import pytest
from matplotlib.collections import PolyCollection

from fleet.experiments.metrics import METRICS
from fleet.reports.sweep_plots import (
    CONTENTION_METRICS,
    DEPLETION_RATE,
    DPI,
    facets_of,
    metric_figure,
    overview_figure,
    plot_contention,
    read_rows,
)

AXES = ["robots.count", "stations[0].chargers", "stations[0].discipline", "policy", "seed"]
SIZES = [1, 2, 4]
CHARGERS = [1, 2]
DISCIPLINES = ["fifo", "preemptive"]
POLICIES = ["fis", "threshold"]
SEEDS = [0, 1]


def depleted(n: int, k: int, discipline: str, policy: str, seed: int) -> float:
    """A made-up metric that tells every panel, line and point apart."""
    return n / k + (discipline == "preemptive") * 10 + (policy == "fis") * 100 + seed


def write_results(path: Path) -> Path:
    header = ["run_id", *AXES, "run_seed", *METRICS, "wall_time"]
    with path.open("w", encoding="utf-8", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(header)
        cells = itertools.product(SIZES, CHARGERS, DISCIPLINES, POLICIES, SEEDS)
        for i, cell in enumerate(cells):
            metrics = dict.fromkeys(METRICS, 0.5) | {"robots": cell[0], "depleted": depleted(*cell)}
            writer.writerow([f"r{i}", *cell, 7, *(metrics[key] for key in METRICS), 0.01])
    return path


def test_facets_put_disciplines_in_rows(tmp_path: Path) -> None:
    axes, rows = read_rows(write_results(tmp_path / "results.csv"))
    assert axes == AXES
    facets = facets_of(axes, rows)
    assert facets.lines == "stations[0].chargers" and facets.columns == "policy"
    assert facets.rows == ("stations[0].discipline",)


def test_metric_figure_has_a_panel_per_policy_and_discipline(tmp_path: Path) -> None:
    axes, rows = read_rows(write_results(tmp_path / "results.csv"))
    figure = metric_figure(rows, facets_of(axes, rows), "depleted")
    panels = figure.axes
    assert len(panels) == len(DISCIPLINES) * len(POLICIES)  # rows x columns, in that order
    assert [panel.get_title() for panel in panels] == [*POLICIES, *[""] * len(POLICIES)]
    assert [panels[r * len(POLICIES)].get_ylabel() for r in range(len(DISCIPLINES))] == [
        f"{discipline}\ndepleted" for discipline in DISCIPLINES
    ]
    # The preemptive row, fis column: a line per charger count, the mean over the two seeds.
    lines = panels[len(POLICIES) + POLICIES.index("fis")].get_lines()
    assert [line.get_label() for line in lines] == ["1", "2"]
    assert list(lines[1].get_xdata()) == SIZES
    expected = [depleted(n, 2, "preemptive", "fis", 0) + 0.5 for n in SIZES]
    assert list(lines[1].get_ydata()) == pytest.approx(expected)
    # Every panel shows the largest value of all of them, the top of a band (the y axis is
    # shared): fis, preemptive, the largest fleet, 1 charger, seed 1.
    top = depleted(SIZES[-1], 1, "preemptive", "fis", 1)
    assert all(panel.get_ylim() == (0, pytest.approx(top * 1.05)) for panel in panels)


def test_a_band_spans_the_seeds_and_lines_differ_in_marker_and_style(tmp_path: Path) -> None:
    axes, rows = read_rows(write_results(tmp_path / "results.csv"))
    figure = metric_figure(rows, facets_of(axes, rows), "depleted")
    panel = figure.axes[POLICIES.index("threshold")]  # fifo row
    bands = [c for c in panel.collections if isinstance(c, PolyCollection)]
    assert len(bands) == len(CHARGERS)
    low_high = {
        (n, depleted(n, 2, "fifo", "threshold", 0), depleted(n, 2, "fifo", "threshold", 1))
        for n in SIZES
    }
    vertices = bands[1].get_paths()[0].vertices
    for n, low, high in low_high:
        ys = {round(float(y), 9) for x, y in vertices if x == n}
        assert {round(low, 9), round(high, 9)} <= ys
    lines = panel.get_lines()
    assert (
        len({line.get_marker() for line in lines})
        == len({line.get_linestyle() for line in lines})
        == 2
    )
    assert "band: range over seeds" in figure.get_suptitle()


def test_depletion_rate_is_per_robot(tmp_path: Path) -> None:
    axes, rows = read_rows(write_results(tmp_path / "results.csv"))
    figure = metric_figure(rows, facets_of(axes, rows), DEPLETION_RATE)
    line = figure.axes[POLICIES.index("threshold")].get_lines()[0]  # fifo row, 1 charger
    expected = [(depleted(n, 1, "fifo", "threshold", 0) + 0.5) / n for n in SIZES]
    assert list(line.get_ydata()) == pytest.approx(expected)


def test_overview_has_a_row_per_metric_and_a_style_per_discipline(tmp_path: Path) -> None:
    axes, rows = read_rows(write_results(tmp_path / "results.csv"))
    figure = overview_figure(rows, facets_of(axes, rows), CONTENTION_METRICS)
    assert len(figure.axes) == len(CONTENTION_METRICS) * len(POLICIES)
    styles = {line.get_linestyle() for line in figure.axes[0].get_lines()}
    assert len(figure.axes[0].get_lines()) == len(CHARGERS) * len(DISCIPLINES)
    assert len(styles) == len(DISCIPLINES)


def test_plot_contention_writes_every_figure(tmp_path: Path) -> None:
    paths = plot_contention(write_results(tmp_path / "results.csv"), tmp_path)
    names = [path.name for path in paths]
    assert names == ["contention.png", *(f"contention_{m}.png" for m in CONTENTION_METRICS)]
    image = matplotlib.image.imread(tmp_path / f"contention_{DEPLETION_RATE}.png")
    height, width = image.shape[:2]
    # 2 policy columns of 3 inches and 2 discipline rows of 2.3 (plus margins) at DPI.
    assert (width, height) == (round((3.0 * 2 + 0.6) * DPI), round((2.3 * 2 + 0.6) * DPI))
