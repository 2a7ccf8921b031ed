"""The suite's reproduction rows: the target judged on compute, the workers' wall time beside it."""

from __future__ import annotations

from benchmarks import reproduce_time
from benchmarks.reproduce_time import ReproduceTime
from benchmarks.suite import FULL, Results
from benchmarks.suite_rows import reproduce_rows


def rows_for(seconds: float, parallel: tuple[int, float] | None, start: float = 0.0) -> list:
    results = Results(seed=0, budget=FULL)
    results.reproduce = ReproduceTime(15, 15, ("fql",), 15, seconds, 0.1, parallel, start)
    return reproduce_rows(results)


def test_the_target_is_compute_and_the_workers_row_judges_nothing() -> None:
    compute, wall = rows_for(1.6, (2, 0.9))
    assert (compute.value, compute.met) == (1.6, False)
    assert (wall.value, wall.unit, wall.target, wall.met) == (0.9, "s wall", "", None)
    assert "--workers 2" in wall.figure
    # Fast enough on two processes does not meet a target of compute.
    assert rows_for(1.6, (2, 0.5))[0].met is False
    assert rows_for(0.8, None)[0].met is True and len(rows_for(0.8, None)) == 1


def test_the_cores_start_counts_in_the_figure() -> None:
    """Loading the core's machine code (numba's import and first calls) is paid once by every
    fleet reproduce: it counts."""
    (row,) = rows_for(0.6, None, start=0.5)
    assert (row.value, row.met) == (1.1, False)
    assert "0.60 s" in row.note and "0.50 s" in row.note


def test_measure_times_the_runs_on_one_process_and_on_workers() -> None:
    measured = reproduce_time.measure(limit=1, workers=2)
    assert (measured.scenarios, measured.of, measured.runs) == (1, 15, 7)
    assert measured.run_seconds > 0 and measured.parallel is not None
    assert measured.start_seconds > 0  # a fresh process loads the core (fleet_step.warm_up)
    workers, wall = measured.parallel
    assert workers == 2 and wall > 0
