"""The suite's hook for the sweep-scaling benchmark, which lives in its own module.

If ``benchmarks.sweep_scaling`` imports and has ``measure(case, repeats, folder)`` returning
figures with ``case``, ``workers`` and ``per_second``, and ``CASES`` / ``QUICK`` to measure,
the suite runs each case once on 1 and 2 workers and reports the ratio of their runs/s.
Anything else (no module, another interface, a failure) gives a line pointing at the module's
own command instead: the hook must never break the suite.
"""

from __future__ import annotations

import importlib
import tempfile
from pathlib import Path

from benchmarks.report import Row

POINTER = "sweep scaling: see python -m benchmarks.sweep_scaling"
TARGET_RATIO = 1.7
"""2 workers' runs/s over 1 worker's, unless the module states its own."""


def sweep_rows(quick: bool) -> tuple[list[Row], str]:
    """Rows of the sweep-scaling figures, or none and the line to print instead."""
    try:
        module = importlib.import_module("benchmarks.sweep_scaling")
    except Exception as error:  # missing, or its own imports missing in this checkout
        return [], f"{POINTER} (not importable here: {type(error).__name__}: {error})"
    measure = getattr(module, "measure", None)
    cases = getattr(module, "QUICK" if quick else "CASES", None)
    if not callable(measure) or not cases:
        return [], f"{POINTER} (no measure() and CASES to call)"
    target = float(getattr(module, "TARGET_RATIO", TARGET_RATIO))
    try:
        with tempfile.TemporaryDirectory(prefix="bench-sweep-") as folder:
            figures = [f for case in cases for f in measure(case, 1, Path(folder))]
        rate = {(f.case, f.workers): f.per_second for f in figures}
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
    except Exception as error:  # the module's interface changed: point at it, go on
        return [], f"{POINTER} (hook failed: {type(error).__name__}: {error})"
    return rows, ""
