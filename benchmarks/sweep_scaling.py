"""Sweep runs per second on 1 and 2 local workers: how far a sweep scales across cores.

Two sweeps, each run whole through :func:`fleet.experiments.sweep.run_sweep` into a fresh folder, so
the wall time holds everything a ``fleet sweep`` spends after reading its file: starting the pool,
sending the runs, writing and flushing every row, the manifest, the final sort. Short: 1,000 runs of
about 4 ms (the threshold rule on a three-robot corridor, one episode). Long: 40 runs of about 0.2 s
(FQL training 20 episodes on the smoke sweep's four-robot map). The workers alternate from one
repeat to the next so that a change in the machine's load does not favour one; the median of the
repeats is shown, and the rows of every repeat must equal one worker's (only the wall times may
differ). Each case is bracketed by :func:`free_cores`, so a row measured while something else held a
core says so.
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing
import os
import shlex
import statistics
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml

from benchmarks.fleet_step import machine
from fleet.experiments.executors import start_method
from fleet.experiments.sweep import run_sweep
from fleet.experiments.sweep_results import RESULTS
from fleet.experiments.sweep_spec import Sweep, load_sweep

WORKERS = (1, 2)
TARGET_RATIO = 1.7
"""Runs per second that 2 workers should give over 1 on 2 free cores (issue 4)."""

CORRIDOR = {
    "name": "bench-corridor",
    "grid": {"size": 10, "ascii": "\n".join(["." * 10] + ["#" * 10] * 9)},
    "robots": [{"start": [x, 0], "destination": [5, 0]} for x in (0, 1, 2)],
    "stations": [{"position": [4, 0], "charge_model": {"model": "linear", "rate": 10.0}}],
    "agent": {
        "battery": {"drain_per_step": 10.0},
        "policy": {"threshold": 100.0},
        "sensing": "full",
        "planner": "shortest",
    },
}
"""Three robots in a one-row corridor: a run of a few milliseconds."""

SMOKE_MAP = {
    "name": "bench-smoke-map",
    "grid": {"size": 10, "obstacles": [[3, 3], [6, 2], [2, 6], [7, 7]]},
    "robots": [
        {"start": [0, 0], "destination": [9, 9]},
        {"start": [1, 0], "destination": [9, 8]},
        {"start": [0, 1], "destination": [8, 9]},
        {"start": [2, 0], "destination": [9, 7]},
    ],
    "stations": [{"position": [5, 5], "charge_model": {"model": "linear", "rate": 10.0}}],
    "agent": {"battery": {"drain_per_step": 6.0}},
    "training": {"max_steps": 80, "max_episodes": 20},
}
"""The smoke sweep's four robots; FQL trains its 20 episodes (it never gets 5 successes)."""


@dataclass(frozen=True)
class Case:
    """One benchmarked sweep."""

    name: str
    scenario: dict[str, Any]
    policy: str
    runs: int


CASES = (Case("short", CORRIDOR, "threshold", 1000), Case("long", SMOKE_MAP, "fql", 40))
QUICK = (Case("short", CORRIDOR, "threshold", 200), Case("long", SMOKE_MAP, "fql", 8))


@dataclass(frozen=True)
class Figure:
    """One case on one worker count, over the repeats."""

    case: str
    runs: int
    workers: int
    seconds: list[float]
    """Wall time of each repeat."""
    free_cores: tuple[float, float]
    """:func:`free_cores` before and after the case: near 2 when nothing else ran."""

    @property
    def median(self) -> float:
        return statistics.median(self.seconds)

    @property
    def per_second(self) -> float:
        return self.runs / self.median


def spin(seconds: float) -> int:
    """Count for ``seconds`` of wall time: the work a free core does in that time."""
    count, end = 0, time.perf_counter() + seconds
    while time.perf_counter() < end:
        count += 1
    return count


def free_cores(seconds: float = 0.5) -> float:
    """How many cores' worth of work two busy processes get done beside one alone: about 2 on
    a free two-core machine, about 1 when something else holds a core. Printed with the
    figures, so a reader can tell a slow pool from a busy machine."""
    alone = spin(seconds)
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(spin, [0.05, 0.05])  # the workers start before the measurement
        together = sum(pool.map(spin, [seconds, seconds]))
    return together / alone


def write_sweep(case: Case, folder: Path) -> Sweep:
    """The case as a sweep file in ``folder``, loaded: one run per seed replicate."""
    spec = {
        "name": f"bench-{case.name}",
        "scenario": case.scenario,
        "grid": {"policy": [case.policy], "seed": list(range(case.runs))},
    }
    path = folder / f"{case.name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return load_sweep(path)


def timed_sweep(sweep: Sweep, out: Path, workers: int) -> tuple[float, list[list[str]]]:
    """Seconds ``run_sweep`` took into ``out``, and its rows without the wall-time column."""
    start = time.perf_counter()
    report = run_sweep(sweep, out, workers=workers)
    seconds = time.perf_counter() - start
    if report.status != "complete":
        raise RuntimeError(f"{sweep.name} on {workers} workers: {report.status}")
    with (out / RESULTS).open(encoding="utf-8", newline="") as file:
        return seconds, [row[:-1] for row in csv.reader(file)]


def measure(case: Case, repeats: int, folder: Path) -> list[Figure]:
    """Every worker count on ``case``, ``repeats`` times, alternating which goes first."""
    sweep = write_sweep(case, folder)
    before = free_cores()
    seconds: dict[int, list[float]] = {w: [] for w in WORKERS}
    reference: list[list[str]] | None = None
    for repeat in range(repeats):
        order = WORKERS if repeat % 2 == 0 else tuple(reversed(WORKERS))
        for workers in order:
            out = folder / f"{case.name}-{workers}-{repeat}"
            took, rows = timed_sweep(sweep, out, workers)
            if reference is None:
                reference = rows
            elif rows != reference:
                raise RuntimeError(f"{case.name}: {workers} workers wrote other rows")
            seconds[workers].append(took)
            print(f"  {case.name} x{case.runs}, {workers} worker(s): {took:.2f} s", file=sys.stderr)
    cores = (before, free_cores())
    return [Figure(case.name, case.runs, w, seconds[w], cores) for w in WORKERS]


def table(figures: list[Figure]) -> str:
    """The figures as a fixed-width table, each worker count against one worker."""
    one = {f.case: f.per_second for f in figures if f.workers == 1}
    lines = [
        f"{'sweep':>6} {'runs':>5} {'workers':>7} {'median s':>9} {'runs/s':>8} {'vs 1':>6} "
        f"{'free cores':>11}"
    ]
    for f in figures:
        cores = f"{f.free_cores[0]:.2f}-{f.free_cores[1]:.2f}"
        lines.append(
            f"{f.case:>6} {f.runs:>5} {f.workers:>7} {f.median:>9.2f} {f.per_second:>8.1f} "
            f"{f.per_second / one[f.case]:>6.2f} {cores:>11}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Measure both sweeps on 1 and 2 workers; print the table, the command and the machine."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks sweep", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a short smoke run (1 repeat)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats per case (3)")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else max(1, args.repeats)
    command = shlex.join(["python", *sys.orig_argv[1:]])  # as typed, whichever entry point
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    method = start_method()
    figures: list[Figure] = []
    with tempfile.TemporaryDirectory(prefix="sweep-scaling-") as folder:
        for case in QUICK if args.quick else CASES:
            figures += measure(case, repeats, Path(folder))
    info = machine()
    print(table(figures))
    print(f"\ncommand: {command}")
    print(f"local workers start by {method}; median of {repeats} repeat(s), rows identical")
    print(f"target: 2 workers >= {TARGET_RATIO}x the runs/s of 1 worker")
    print(
        f"free cores: two busy processes' work over one's, before and after each case (about 2 "
        f"when nothing else ran); load average before: {load:.2f}"
    )
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    if args.json:
        payload = {
            "command": command,
            "machine": info,
            "start_method": method,
            "load_before": load,
            "figures": [{**asdict(f), "per_second": f.per_second} for f in figures],
        }
        Path(args.json).write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
