"""The suite's rows for the sweep-scaling benchmark (:mod:`benchmarks.sweep_scaling`): each
case once on 1 and 2 local workers, and the ratio of their runs per second."""

from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarks import sweep_scaling
from benchmarks.report import Row


def sweep_rows(quick: bool) -> tuple[list[Row], str]:
    """Rows of the sweep-scaling figures, and a line to print with them (free cores)."""
    cases = sweep_scaling.QUICK if quick else sweep_scaling.CASES
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as folder:
        figures = [f for case in cases for f in sweep_scaling.measure(case, 1, Path(folder))]
    rate = {(f.case, f.workers): f.per_second for f in figures}
    target = sweep_scaling.TARGET_RATIO
    rows = []
    for case in dict.fromkeys(f.case for f in figures):
        ratio = rate[(case, 2)] / rate[(case, 1)]
        rows.append(
            Row(
                f"sweep_{case}_2v1",
                f"sweep '{case}': 2 workers / 1 worker",
                ratio,
                "x runs/s",
                f">= {target:g}",
                ratio >= target,
                note=f"{rate[(case, 1)]:.1f} vs {rate[(case, 2)]:.1f} runs/s, 1 repeat",
            )
        )
    return rows, "sweep scaling in detail (3 repeats, free cores): python -m benchmarks sweep"
