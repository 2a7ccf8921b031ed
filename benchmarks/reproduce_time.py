"""Compute time of ``fleet reproduce``: the paper's 15 scenarios, every method, one seed.

It calls :func:`fleet.experiments.reproduce.reproduce_scenarios` as ``fleet reproduce`` does, with
``figures=False`` and a temporary output folder, in a fresh interpreter (whatever the suite ran
before): the figure is the time that function measures itself (every scenario x method run)
plus loading the core's machine code (numba's import and first calls), which a
``fleet reproduce`` pays once; not loading the YAML, writing ``results.csv`` or drawing.
Loading is timed apart.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from arp_agent.runner import METHODS
from benchmarks.fleet_step import warm_up
from fleet.experiments.reproduce import reproduce_scenarios
from fleet.scenario.loader import load_scenarios

PAPER = Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"
"""The paper's 15 scenarios."""


@dataclass(frozen=True)
class ReproduceTime:
    """What one reproduction took."""

    scenarios: int
    """Scenarios run (15 for the full figure; fewer in a quick run)."""
    of: int
    """Scenarios in the file."""
    methods: tuple[str, ...]
    runs: int
    run_seconds: float
    """The runs alone, as :class:`~fleet.experiments.reproduce.ReproductionReport` times them."""
    load_seconds: float
    """Reading and validating the scenario file."""
    parallel: tuple[int, float] | None = None
    """(workers, wall seconds) of the same runs on that many processes, if measured."""
    start_seconds: float = 0.0
    """Loading the core's machine code (numba's import and the first calls, from numba's
    cache): once per process. 0 without numba."""

    @property
    def complete(self) -> bool:
        return self.scenarios == self.of

    @property
    def seconds(self) -> float:
        """The figure judged: the runs and the core's start."""
        return self.run_seconds + self.start_seconds


def measure(
    limit: int | None = None, path: Path = PAPER, workers: int | None = None
) -> ReproduceTime:
    """:func:`measure_here` in a fresh interpreter: the core starts as it does in a ``fleet
    reproduce``, whichever sections of the suite ran before."""
    command = [sys.executable, "-m", "benchmarks.reproduce_time", str(path)]
    command += ["--limit", str(limit)] if limit is not None else []
    command += ["--workers", str(workers)] if workers is not None else []
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    fields = json.loads(done.stdout)
    fields["methods"] = tuple(fields["methods"])
    fields["parallel"] = tuple(fields["parallel"]) if fields["parallel"] else None
    return ReproduceTime(**fields)


def measure_here(
    limit: int | None = None, path: Path = PAPER, workers: int | None = None
) -> ReproduceTime:
    """Reproduce the first ``limit`` scenarios of ``path`` (all if ``None``) with every method
    and seed 0, without figures, after loading the core (timed apart); with
    ``workers``, again on that many processes (``fleet reproduce --workers``), for its wall
    time."""
    start = time.perf_counter()
    warm_up()
    started = time.perf_counter() - start
    start = time.perf_counter()
    scenarios = load_scenarios(path)
    loaded = time.perf_counter() - start
    chosen = scenarios[:limit] if limit is not None else scenarios
    with tempfile.TemporaryDirectory(prefix="bench-reproduce-") as out:
        report = reproduce_scenarios(chosen, out, seeds=1, methods=METHODS, figures=False)
        parallel = None
        if workers is not None:
            spread = reproduce_scenarios(
                chosen, out, seeds=1, methods=METHODS, figures=False, workers=workers
            )
            parallel = (workers, spread.seconds)
    return ReproduceTime(
        len(chosen),
        len(scenarios),
        METHODS,
        len(report.rows),
        report.seconds,
        loaded,
        parallel,
        started,
    )


if __name__ == "__main__":  # what measure() runs: the figures as JSON on stdout
    import argparse

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("path", type=Path)
    parser.add_argument("--limit", type=int)
    parser.add_argument("--workers", type=int)
    arguments = parser.parse_args()
    measured = measure_here(arguments.limit, arguments.path, arguments.workers)
    print(json.dumps(asdict(measured)))
