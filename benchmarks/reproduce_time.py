"""Compute time of ``fleet reproduce``: the paper's 15 scenarios, every method, one seed.

It calls :func:`fleet.reproduce.reproduce_scenarios` in-process, as ``fleet reproduce`` does,
with ``figures=False`` and a temporary output folder: the figure is the time that function
measures itself (every scenario x method run, through :func:`fleet.runner.train`), not
loading the YAML, writing ``results.csv`` or drawing. Loading is timed apart.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from arp_agent.runner import METHODS
from fleet.loader import load_scenarios
from fleet.reproduce import reproduce_scenarios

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
    seconds: float
    """The runs alone, as :class:`~fleet.reproduce.ReproductionReport` times them."""
    load_seconds: float
    """Reading and validating the scenario file."""
    parallel: tuple[int, float] | None = None
    """(workers, wall seconds) of the same runs on that many processes, if measured."""

    @property
    def complete(self) -> bool:
        return self.scenarios == self.of


def measure(
    limit: int | None = None, path: Path = PAPER, workers: int | None = None
) -> ReproduceTime:
    """Reproduce the first ``limit`` scenarios of ``path`` (all if ``None``) with every method
    and seed 0, without figures; with ``workers``, again on that many processes
    (``fleet reproduce --workers``), for its wall time."""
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
        len(chosen), len(scenarios), METHODS, len(report.rows), report.seconds, loaded, parallel
    )
