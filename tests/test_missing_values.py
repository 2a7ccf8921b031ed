"""One encoding of a missing (undefined) number in every CSV: an empty field, which pandas and
polars read as missing; the figures read it back as NaN; every column documented with its unit."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

from fleet.experiments.sweep_results import number_text
from fleet.reports.scheduling_plots import plot_scheduling
from fleet.reports.sweep_plots import number, plot_contention

ROOT = Path(__file__).resolve().parents[1]


def test_numbers_are_written_one_way() -> None:
    assert [number_text(v) for v in (3.0, 0.5, 12, math.nan)] == ["3", "0.5", "12", ""]
    assert number("") != number("")  # NaN
    assert number("0.25") == 0.25


def test_the_studies_results_hold_no_nan_text() -> None:
    for study in ("contention", "scheduling"):
        with (ROOT / "docs" / "figures" / study / "results.csv").open(newline="") as file:
            fields = [value for row in csv.reader(file) for value in row]
        assert "nan" not in fields
        assert study == "scheduling" or "" in fields  # (undefined waits in the contention study)


def test_the_figures_read_empty_fields(tmp_path: Path) -> None:
    rows = [
        "run_id,robots.count,tasks.rate,policy,seed,run_seed,throughput,task_wait_p95,"
        "depleted,idle_share,robots,wait_mean,wait_p95,completion_rate,utilisation",
        "a,4,0.1,fis,0,1,2.5,,0,0.5,4,,,1.0,0.2",
        "b,4,0.2,fis,0,1,3.5,7,1,0.4,4,1.0,2,0.75,",
    ]
    results = tmp_path / "results.csv"
    results.write_text("\n".join(rows) + "\n")
    assert len(plot_scheduling(results, tmp_path)) == 4
    assert len(plot_contention(results, tmp_path)) == 6


def test_the_column_docs_name_every_metric() -> None:
    from fleet.experiments.metrics import METRICS
    from fleet.scheduling.board import TASK_METRICS

    doc = (ROOT / "docs" / "fleet.md").read_text()
    table = doc[doc.index("## Result columns") :].split("\n## ")[0]
    named = {
        name
        for line in table.splitlines()
        if line.startswith("| `")
        for name in re.findall(r"`(\w+)`", line.split("|")[1])
    }
    assert named == set(METRICS) | set(TASK_METRICS)
