"""A sweep's results file: one CSV row per run, keyed by the run's id, written line by line.

The header is the run id, the axes (and ``seed``), the run's seed, the metrics and the wall time.
No field holds a line break, so a line without its newline is a row cut short by a stop.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from fleet.experiments.metrics import METRICS
from fleet.experiments.sweep_keys import canonical_json
from fleet.experiments.sweep_spec import Run, Sweep, SweepError
from fleet.outputs.atomic import write_text
from fleet.scheduling.board import TASK_METRICS

RESULTS = "results.csv"


def metric_columns(sweep: Sweep) -> tuple[str, ...]:
    """The metrics of a row: :data:`METRICS`, then with a task stream in any run the task
    stream's (:data:`~fleet.scheduling.board.TASK_METRICS`)."""
    streams = any(run.scenario.tasks is not None for run in sweep.runs)
    return METRICS + TASK_METRICS if streams else METRICS


def columns(sweep: Sweep) -> list[str]:
    """The CSV header: run id, the axes (and ``seed``), the run's seed, metrics, wall time."""
    params = [*sweep.axes, *(["seed"] if "seed" not in sweep.axes else [])]
    return ["run_id", *params, "run_seed", *metric_columns(sweep), "wall_time"]


def result_row(
    header: list[str], run: Run, metrics: dict[str, float], wall_time: float
) -> list[str]:
    """One CSV row under ``header`` (the sweep's :func:`columns`, made once): the cell's values,
    the metrics, the wall time; no field has a newline."""
    seed_at = header.index("run_seed")
    params = [cell_text(run.cell[key]) for key in header[1:seed_at]]
    values = [number_text(metrics.get(key, math.nan)) for key in header[seed_at + 1 : -1]]
    return [run.run_id, *params, str(run.seed), *values, f"{wall_time:.4f}"]


def read_results(path: Path, header: list[str]) -> dict[str, list[str]]:
    """The rows already in ``path``, by run id; a last line without its newline (cut short by a
    stop) is cut off the file, so appending goes on from a whole line. Raises ``SweepError`` if
    the header is not this sweep's, or a whole line has the wrong fields."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    try:  # before anything is cut: a file that is not ours stays as it is
        lines = data[:end].decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        where = f"{exc.reason} at byte {exc.start}"
        raise SweepError([f"{path}: not UTF-8 text ({where}): not a sweep's results"]) from None
    try:
        rows = _rows(path, header, lines) if lines else {}
    except csv.Error as exc:
        raise SweepError([f"{path}: not a sweep's results: {exc}"]) from None
    if end < len(data):
        with path.open("r+b") as file:
            file.truncate(end)
    return rows


def _rows(path: Path, header: list[str], lines: list[str]) -> dict[str, list[str]]:
    if next(csv.reader(lines[:1])) != header:
        why = "the columns are not this sweep's; choose another --out or remove it"
        raise SweepError([f"{path}:1: {why}"])
    rows: dict[str, list[str]] = {}
    for number, row in enumerate(csv.reader(lines[1:]), start=2):
        if len(row) != len(header):
            raise SweepError([f"{path}:{number}: {len(row)} fields, expected {len(header)}"])
        rows.setdefault(row[0], row)
    return rows


def sort_results(results: Path, header: list[str], order: list[str]) -> None:
    """Rewrite the results in run order (rows of runs no longer in the sweep last)."""
    rows = read_results(results, header)
    rank = {rid: i for i, rid in enumerate(order)}
    ordered = sorted(rows.values(), key=lambda row: rank.get(row[0], len(rank)))
    write_text(results, "".join(map(csv_line, [header, *ordered])))


def cell_text(value: Any) -> str:
    """A cell value in the CSV: strings as they are, anything else (or a string with a line
    break) as JSON, so no field holds a newline."""
    if isinstance(value, str) and "\n" not in value and "\r" not in value:
        return value
    return canonical_json(value)


def csv_line(row: list[str]) -> str:
    """``row`` as one CSV line, with its newline."""
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(row)
    return buffer.getvalue()


def number_text(value: float) -> str:
    """A metric in a CSV: a whole number without its ``.0``, an undefined one (NaN) as an empty
    field, as every CSV here writes it (pandas and polars read it as missing)."""
    value = float(value)
    if math.isnan(value):
        return ""
    return str(int(value)) if value.is_integer() else repr(value)
